"""The structured back-end against the reference on the agreement corpus or the degenerate-scene corpus.

    python3 examples/agreement_corpus.py [--scenes 500] [--workers 2]
    python3 examples/agreement_corpus.py --degenerate [--scenes 560] [--seed 2]

The first prints what tests/test_structured.py asserts on, as numbers (about 2.5 minutes on 2 cores);
the second a table per degenerate family (1-3 points, collinear, at the grid's edge, far outside,
hugging one side, repeated points, near a grid point): solver failures, fallbacks, times.
"""

import argparse

from rawsafe.experiments.agreement import agreement_corpus, compare_many, degenerate_summary, summary
from rawsafe.testing.degenerate import DEGENERATE_FAMILIES, degenerate_corpus

if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=500)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--degenerate", action="store_true", help="the degenerate-scene corpus instead")
    ap.add_argument("--seed", type=int, default=2, help="seed of the degenerate corpus")
    args = ap.parse_args()
    if args.degenerate:
        results = compare_many(degenerate_corpus(args.seed, args.scenes), workers=args.workers)
        print(degenerate_summary(results, DEGENERATE_FAMILIES))
    else:
        print(summary(compare_many(agreement_corpus(args.scenes), workers=args.workers)))
