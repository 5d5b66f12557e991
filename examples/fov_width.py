"""What a wider field of view buys: the sound mode on the paper's four worlds at several FOV half-angles.

    python3 examples/fov_width.py --half-angles 60,120,180 --workers 2 --out fov-width

Every start–goal pair of ``examples/paper_*.json`` runs once per half-angle (sound mode, memory policy,
the paper's 5 m radius, everything else at its default).  Lengths are compared with the optimum's
upper bound (Informed RRT* or the shortest verified RRT path) stored by ``rawsafe reproduce`` in
``docs/results/results.jsonl``.  Prints one table row per world and half-angle and writes
``OUT/episodes.jsonl``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from collections import Counter
from pathlib import Path

import numpy as np

from rawsafe.experiments.reproduce import load
from rawsafe.experiments.suites import SUITES, build_suite
from rawsafe.filter.grid import FieldOfView
from rawsafe.parallel import run_tasks
from rawsafe.planning import PlannerConfig, run_episode

RESULTS = Path(__file__).resolve().parent.parent / "docs" / "results" / "results.jsonl"


def one(suite_name: str, pair: int, half_angle_deg: float) -> dict:
    suite = build_suite(suite_name)
    start, goal = suite.pairs[pair]
    cfg = dataclasses.replace(PlannerConfig(), fov=FieldOfView.from_degrees(half_angle_deg=half_angle_deg))
    res = run_episode(suite.world, start, goal, cfg)
    return {"suite": suite_name, "pair": pair, "half_angle_deg": half_angle_deg, "status": str(res.status),
            "reason": res.reason, "length": res.path_length, "steps": len(res.steps)}


def upper_bounds() -> dict:
    bounds = {}
    for r in load(RESULTS):
        if r["task"] == "ompl":
            lengths = [x["length"] for x in r["rrt"] if x["solved"]]
            lengths += [r["upper"]["length"]] if r["upper"]["solved"] else []
            bounds[r["suite"], r["pair"]] = min(lengths, default=np.nan)
    return bounds


def main() -> None:
    from tqdm import tqdm

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--half-angles", default="60,120,180", help="comma-separated half-angles in degrees")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="fov-width")
    args = ap.parse_args()
    angles = [float(a) for a in args.half_angles.split(",")]
    tasks = [(name, k, a) for a in angles for name in SUITES for k in range(len(build_suite(name).pairs))]
    rows = list(tqdm(run_tasks(one, tasks, workers=args.workers), total=len(tasks), unit="episode"))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "episodes.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    upper = upper_bounds()
    print("| world | half-angle | reached | collided | how the others ended | length / upper bound, median (max) |")
    print("|---|---:|---:|---:|---|---|")
    for name in SUITES:
        for a in angles:
            mine = [r for r in rows if r["suite"] == name and r["half_angle_deg"] == a]
            ratios = [r["length"] / upper[name, r["pair"]] for r in mine
                      if r["status"] == "reached" and np.isfinite(upper.get((name, r["pair"]), np.nan))]
            others = Counter(r["status"] for r in mine if r["status"] != "reached")
            ratio = f"{np.median(ratios):.3f} ({max(ratios):.3f})" if ratios else "–"
            print(f"| {name} | {a:g}° | {len(mine) - sum(others.values())}/{len(mine)} | {others['collided']} | "
                  f"{', '.join(f'{n} {s}' for s, n in others.items()) or '–'} | {ratio} |")


if __name__ == "__main__":
    main()
