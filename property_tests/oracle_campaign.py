"""The oracle campaign: the cases of prop_oracle.py in large numbers, counted.

    python3 property_tests/oracle_campaign.py --examples 20000 --workers 2 --seed 0 --out docs/campaigns

Each worker runs hypothesis over the six case strategies (step, transition, motion, chain, sweep, edge) with
its own seed; the tallies are summed and printed (checks, point/matrix flags, motion checks,
safe_duration calls, certificates verified and mutated, swept-region and clear_duration checks, and
every kind of violation) and written to
``OUT/oracle-campaign.json``.  Exit 1 when any violation was counted.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter
from concurrent.futures import as_completed
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

VIOLATIONS = ("false safe", "false unsafe", "accepted unsafe certificate", "honest certificate misjudged",
              "safe_duration above the first crossing", "safe_duration short of the first crossing",
              "continuity misjudged", "arc cover short", "crashed", "safe_duration past t_max or the certified length",
              "inexact literal accepted", "untyped refusal", "from_axes below I")


def run(kind: str, examples: int, seed: int) -> dict:
    """``examples`` hypothesis examples of one case kind; the summed tally."""
    import prop_oracle as p
    from hypothesis import HealthCheck, Phase, given, settings
    from hypothesis import seed as hseed

    strategy, body = {"step": (p.step_cases(), p.run_step_case),
                      "transition": (p.transition_cases(), p.run_transition_case),
                      "motion": (p.motion_cases(), p.run_motion_case),
                      "chain": (p.chain_cases(), p.run_chain_case),
                      "sweep": (p.sweep_cases(), p.run_sweep_case),
                      "edge": (p.edge_cases(), p.run_edge_case)}[kind]
    tally: Counter = Counter()

    @settings(max_examples=examples, database=None, deadline=None, phases=[Phase.generate],
              suppress_health_check=list(HealthCheck))
    @hseed(seed)
    @given(strategy)
    def prop(case):
        try:
            tally.update(body(case))
        except Exception as exc:   # a crash is a finding: counted with its type
            tally["crashed"] += 1
            tally[f"crashed: {type(exc).__name__}: {str(exc)[:80]}"] += 1

    prop()
    return dict(tally)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--examples", type=int, default=2000, help="examples per case kind and worker")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default="rawsafe-out")
    args = ap.parse_args(argv)
    from tqdm import tqdm

    from rawsafe.parallel import process_pool

    kinds = ("step", "transition", "motion", "chain", "sweep", "edge")
    # motions cost ~40 x a step case
    shares = {"step": 4, "transition": 2, "motion": 1, "chain": 1, "sweep": 1, "edge": 2}
    tasks = [(k, max(1, args.examples * shares[k] // 2), args.seed + 1000 * i + w)
             for i, k in enumerate(kinds) for w in range(args.workers)]
    t0 = time.time()
    total: Counter = Counter()
    with process_pool(args.workers) as pool, tqdm(total=len(tasks), desc="oracle campaign", unit="task") as bar:
        for fut in as_completed([pool.submit(run, *t) for t in tasks]):
            total.update(fut.result())
            bar.update()
    seconds = time.time() - t0
    total["all checks"] = total["point and matrix flags"] + total["motion checks"] + \
        total["safe_duration calls"] + total["certificates verified"] + total["mutated certificates"] + \
        total["swept-region checks"] + total["clear_duration calls"] + total["inexact literals"] + \
        total["edge cases"]
    summary = {"command": " ".join(["python3 property_tests/oracle_campaign.py", *(argv or sys.argv[1:])]),
               "seconds": round(seconds, 1), "tally": dict(sorted(total.items()))}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "oracle-campaign.json").write_text(json.dumps(summary, indent=1) + "\n")
    width = max(len(k) for k in total)
    for k, v in sorted(total.items()):
        print(f"{k:<{width}}  {v}")
    print(f"{seconds:.0f} s; summary in {out / 'oracle-campaign.json'}")
    return 1 if any(total[v] for v in VIOLATIONS) else 0


if __name__ == "__main__":
    sys.exit(main())
