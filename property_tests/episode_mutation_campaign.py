"""The episode-log mutation campaign: real logs, mutated at random places, counted per kind.

    python3 property_tests/episode_mutation_campaign.py --per-kind 700 --seed 0 --out docs/campaigns

For every kind of ``episode_mutations.KINDS`` (raw: the chain as written), ``HARMFUL`` (resealed:
every hash recomputed) and ``BYTE_KINDS`` (the bytes of a resealed log), ``--per-kind`` mutated logs
drawn from the logs of prop_episode_mutations.py;
a mutation that does not apply to a log, or changes nothing, is drawn again.  Prints and writes
(``OUT/episode-mutation-campaign.json``) how many were rejected (exit 1), malformed (exit 2), flagged
(certified only up to the step whose scan, the verdict says, contradicts the map: a blanked scan after which
nothing was driven) or accepted, and whether the honest re-encodings (``HONEST_ENCODINGS``) still verify;
exit 1 when any mutation was accepted or an honest encoding was not.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import episode_mutations as em  # noqa: E402
from prop_episode_mutations import logs  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    from tqdm import tqdm

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--per-kind", type=int, default=700)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="rawsafe-out")
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    names = ["sound-a", "paper-a", "sound-stops"]
    plan = [(k, False) for k in em.KINDS] + [(k, True) for k in em.HARMFUL] + [(k, "bytes") for k in em.BYTE_KINDS] \
        + [(k, "file") for k in em.FILE_KINDS] + [(k, "drift") for k in em.DRIFT_HARMFUL]
    tally: dict[str, Counter] = {}
    t0 = time.time()
    with tqdm(total=len(plan) * args.per_kind, unit="log", desc="mutations") as bar:
        for kind, sealed in plan:
            label = kind + {False: "", True: " (resealed)", "bytes": " (bytes)", "file": " (file)",
                            "drift": " (odometry log, resealed)"}[sealed]
            count = tally.setdefault(label, Counter())
            tries = 0
            while sum(count.values()) < args.per_kind and tries < 50 * args.per_kind:
                tries += 1
                name = "sound-drift" if sealed == "drift" else names[rng.integers(len(names))]
                log = logs()[name]
                other = logs()["sound-b" if name.startswith("sound") else "paper-b"]
                pick = int(rng.integers(10**6))
                if sealed == "file":
                    count[em.file_outcome(em.file_mutation(em.as_lines(log), kind))] += 1
                    bar.update()
                    continue
                if sealed == "bytes":
                    data = em.byte_mutation(em.as_lines(log), kind, pick)
                    if data is None:
                        continue
                    count[em.outcome(data)] += 1
                    bar.update()
                    continue
                mutated = em.mutate(log, other, kind, pick, float(rng.choice([1e-15, 1e-9, 1e-6, 1e-3, 1.0, -1e-6])))
                if mutated is None or em.is_noop(mutated, log):
                    continue
                count[em.outcome(em.reseal(mutated) if sealed in (True, "drift") else mutated)] += 1
                bar.update()
    total = Counter()
    for c in tally.values():
        total.update(c)
    honest = {f"{kind} ({name})": em.outcome(em.honest_encoding(em.as_lines(logs()[name]), kind))
              for kind in em.HONEST_ENCODINGS for name in names}
    summary = {"command": " ".join(["python3 property_tests/episode_mutation_campaign.py", *(argv or sys.argv[1:])]),
               "seconds": round(time.time() - t0, 1), "total": dict(total),
               "per_kind": {k: dict(v) for k, v in tally.items()}, "honest_encodings": honest}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "episode-mutation-campaign.json").write_text(json.dumps(summary, indent=1) + "\n")
    print("| mutation | logs | rejected (exit 1) | malformed (exit 2) | flagged (world change named) | accepted |\n"
          "|---|---:|---:|---:|---:|---:|")
    for k, c in tally.items():
        print(f"| {k} | {sum(c.values())} | {c['rejected']} | {c['malformed']} | {c['flagged']} | "
              f"{c['accepted'] + c['crashed']} |")
    print(f"{sum(total.values())} mutated logs in {summary['seconds']:.0f} s; accepted {total['accepted']}, "
          f"crashed {total['crashed']}")
    print("honest re-encodings: " + ", ".join(f"{k} {v}" for k, v in honest.items()))
    bad_honest = any(v != "accepted" for v in honest.values())
    return 1 if total["accepted"] or total["crashed"] or bad_honest else 0


if __name__ == "__main__":
    sys.exit(main())
