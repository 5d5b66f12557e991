"""Honest episode logs must verify: the paper experiments' pairs in sound mode, each log verified.

    python3 property_tests/honest_log_campaign.py --workers 2 [--turtlebot3]

The contradiction check (a recorded return inside the start region or near a known-free cell) and every
other check of ``rawsafe verify`` run on logs nobody forged: any verdict but CERTIFIED is a false alarm.
Prints per suite the episodes, how they ended, the returns checked and the false alarms; exit 1 on any.
``--turtlebot3``: the same pairs with a TurtleBot3 Waffle's body (Nav2 footprint), differential drive (turns
on the spot) and its LDS lidar's geometry (360 rays from 0 rad every 1.0023 deg, 0.12-3.5 m, 6.4 cm behind
the reference point), the waypoints where that lidar sees.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter
from concurrent.futures import as_completed

SUITES = ("convex", "arbitrary", "corridors", "circles")


TURTLEBOT3 = {"footprint": "[[-0.205, -0.155], [-0.205, 0.155], [0.077, 0.155], [0.077, -0.155]]",
              "kinematics": "diff-drive",
              "lidar": {"angle_min": 0.0, "angle_increment": 0.017493396, "count": 360, "range_min": 0.12,
                        "range_max": 3.5, "offset": [-0.064, 0.0, 0.0]}}


def run(suite: str, pair: int, turtlebot3: bool = False) -> dict:
    from rawsafe.core.episode import verify_episode
    from rawsafe.io import load_suite
    from rawsafe.io.scenario import with_params
    from rawsafe.planning import PlannerConfig, run_episode

    sc = load_suite(f"examples/paper_{suite}.json").scenario(pair)
    if turtlebot3:
        sc = with_params(sc, **TURTLEBOT3)
    lines: list[bytes] = []
    res = run_episode(sc.world, sc.start, sc.goal, PlannerConfig.from_scenario(sc, "sound", "memory"),
                      log=lines.append)
    v = verify_episode(lines)
    import json

    returns = sum(sum(1 for r in json.loads(line).get("ranges", []) if r) for line in lines[1:-1])
    return {"suite": suite, "status": str(res.status), "verdict": v.verdict, "returns": returns,
            "problems": list(v.problems[:2]), "length": res.path_length, "steps": len(res.steps)}


def main(argv: list[str] | None = None) -> int:
    from tqdm import tqdm

    from rawsafe.io import load_suite
    from rawsafe.parallel import process_pool

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--turtlebot3", action="store_true", help="a TurtleBot3 Waffle: its body, diff-drive, its lidar")
    args = ap.parse_args(argv)
    tasks = [(s, k) for s in SUITES for k in range(len(load_suite(f"examples/paper_{s}.json").pairs))]
    tally: dict[str, Counter] = {s: Counter() for s in SUITES}
    alarms = []
    t0 = time.time()
    with process_pool(args.workers) as pool, tqdm(total=len(tasks), unit="episode") as bar:
        for fut in as_completed([pool.submit(run, *t, args.turtlebot3) for t in tasks]):
            r = fut.result()
            c = tally[r["suite"]]
            c["episodes"] += 1
            c[r["status"]] += 1
            c["returns checked"] += r["returns"]
            c["path m"] += round(r["length"], 1) if r["status"] == "reached" else 0
            if r["verdict"] != "certified":
                c["false alarms"] += 1
                alarms.append(r)
            bar.update()
    for s, c in tally.items():
        print(f"{s:10s} " + ", ".join(f"{k} {v}" for k, v in sorted(c.items())))
    for r in alarms:
        print("FALSE ALARM", r)
    print(f"{sum(c['episodes'] for c in tally.values())} episodes, "
          f"{sum(c['returns checked'] for c in tally.values())} returns, {len(alarms)} false alarms, "
          f"{time.time() - t0:.0f} s")
    return 1 if alarms else 0


if __name__ == "__main__":
    sys.exit(main())
