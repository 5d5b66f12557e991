"""Errors inside and beyond the stated bounds: the paper experiments' pairs in sound mode with the typical
bounds (5 cm / 1 deg of pose, 3 cm of range, 2 cm of path tracking) stated, the simulated robot erring.

    python3 property_tests/error_campaign.py --workers 2 [--every 1] [--scales 0 1 1w 3w]

Each pair runs once per error setting: ``exact`` (no bounds, no error: the baseline), ``0`` (bounds stated, no
error: what the bounds cost), ``1`` (random errors up to the bounds), ``1w`` (worst-case-seeking errors at the
bounds), ``3w`` (worst-case errors three times the bounds, bounds unchanged), ``unbounded1w`` (worst-case
errors of the typical size with no bounds stated: the exact argument on an erring robot); ``drift0``, ``drift1``,
``drift1w``, ``drift3w``: the same with odometry drift stated (1 cm + 2 % of travel, 0.5 deg + 1 deg/m: the
certificate rests on odometry, the typical pose error is the localiser's) and the simulated odometry drifting.
Prints per setting the episodes, how they ended, collisions (ground truth at the true pose), logs certified and the mean
path length of the reached episodes.  Inside the bounds a collision or an uncertified log is a failure (exit
1); beyond them collisions are counted, not failures -- they show what the bounds are for.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections import Counter, defaultdict
from concurrent.futures import as_completed

SUITES = ("convex", "arbitrary", "corridors", "circles")
TYPICAL = {"pose_m": 0.05, "pose_deg": 1.0, "range_m": 0.03, "tracking_m": 0.02}
#: the odometry drift the ``drift`` settings state: 1 cm + 2 % of travel, 0.5 deg + 1 deg/m
DRIFT = [0.01, 0.02, 0.5, 1.0]


def run(suite: str, pair: int, setting: str, decel: float = 0.0) -> dict:
    from rawsafe.core.episode import verify_episode
    from rawsafe.io import load_suite
    from rawsafe.io.scenario import with_params
    from rawsafe.planning import PlannerConfig, run_episode
    from rawsafe.planning.simulated_error import SimulatedError

    sc = load_suite(f"examples/paper_{suite}.json").scenario(pair)
    error = None
    drift = setting.startswith("drift")
    if setting != "exact":
        if not setting.startswith("unbounded"):
            sc = with_params(sc, bounds={**TYPICAL, "decel": decel, **({"odometry": DRIFT} if drift else {})})
        scale = float(setting.removeprefix("unbounded").removeprefix("drift").rstrip("w"))
        worst = setting.endswith("w")
        if scale > 0:
            a, b, c, d = (scale * v for v in DRIFT) if drift else (0.0,) * 4
            error = SimulatedError(scale * TYPICAL["pose_m"], scale * math.radians(TYPICAL["pose_deg"]),
                                   scale * TYPICAL["range_m"], scale * TYPICAL["tracking_m"], seed=1000 * pair + 7,
                                   worst=worst, drift_m=a, drift_per_m=b, drift_rad=math.radians(c),
                                   drift_rad_per_m=math.radians(d))
    lines: list[bytes] = []
    res = run_episode(sc.world, sc.start, sc.goal, PlannerConfig.from_scenario(sc, "sound", "memory"),
                      log=lines.append, error=error)
    return {"setting": setting, "suite": suite, "pair": pair, "status": str(res.status),
            "verdict": verify_episode(lines).verdict, "length": res.path_length}


def main(argv: list[str] | None = None) -> int:
    from tqdm import tqdm

    from rawsafe.io import load_suite
    from rawsafe.parallel import process_pool

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--every", type=int, default=1, help="every k-th pair of each suite")
    ap.add_argument("--scales", nargs="+", default=["exact", "0", "1", "1w", "3w", "unbounded1w"])
    ap.add_argument("--decel", type=float, default=0.0, help="braking stated with the bounds (m/s^2; 0: none)")
    args = ap.parse_args(argv)
    tasks = [(s, k, g, args.decel) for s in SUITES
             for k in range(0, len(load_suite(f"examples/paper_{s}.json").pairs), args.every) for g in args.scales]
    tally: dict[str, Counter] = defaultdict(Counter)
    lengths: dict[str, list[float]] = defaultdict(list)
    t0 = time.time()
    with process_pool(args.workers) as pool, tqdm(total=len(tasks), unit="episode") as bar:
        for fut in as_completed([pool.submit(run, *t) for t in tasks]):
            r = fut.result()
            t = tally[r["setting"]]
            t["episodes"] += 1
            t[r["status"]] += 1
            t["certified"] += r["verdict"] == "certified"
            if r["status"] == "reached":
                lengths[r["setting"]].append(r["length"])
            bar.update()
    failed = False
    for g in args.scales:
        t = tally[g]
        inside = g != "exact" and not g.startswith("unbounded") and float(g.removeprefix("drift").rstrip("w")) <= 1
        failed |= inside and (t["collided"] > 0 or t["certified"] < t["episodes"])
        mean = sum(lengths[g]) / len(lengths[g]) if lengths[g] else float("nan")
        print(f"{g:>5}: {t['episodes']} episodes, reached {t['reached']}, collided {t['collided']}, certified "
              f"{t['certified']}, " + ", ".join(f"{k} {v}" for k, v in sorted(t.items()) if k not in
                                                  ("episodes", "reached", "collided", "certified"))
              + f"; mean reached path {mean:.2f} m")
    print(f"{time.time() - t0:.0f} s")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
