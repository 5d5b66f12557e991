"""The structured back-end against the reference on the 500-scene agreement corpus (0-5000 points).

    python3 examples/agreement_corpus.py [--scenes 500] [--workers 2]

Prints what tests/test_structured.py asserts on, as numbers (about 2.5 minutes on 2 cores).
"""

import argparse

from rawsafe.experiments.agreement import agreement_corpus, compare_many, summary

if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=500)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    print(summary(compare_many(agreement_corpus(args.scenes), workers=args.workers)))
