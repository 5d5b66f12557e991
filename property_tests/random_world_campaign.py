"""Random-world episode campaign: the same worlds for each planner mode, judged by the ground truth.

    python property_tests/random_world_campaign.py --seed 3000 --episodes 100 --modes sound,paper \\
        --start-clearance 1.5 --workers 2 --out campaign-out

Each episode: a 20 x 20 m world with 3-11 random boxes (0.2-4 m sides) and discs (radius 0.3-1.5 m),
so the sound mode's sensor assumption S(20 deg, 5 cm) holds; a start whose nearest obstacle is at
least ``--start-clearance`` away (0 = only collision-free), a free goal at least 6 m away, at most
``--max-steps`` steps.  A path exists where OMPL's Informed RRT* (extra ``experiments``; 2000
iterations, the path re-checked every 1 cm in ground truth) finds one, or where some mode reached the
goal; the visibility-graph lower bound (the body's inscribed disc) to the goal point is recorded too.
Every collision is written as a scenario file that ``rawsafe run FILE`` replays; the summary (per
mode: statuses, goals reached among the worlds with a known path, collisions, whether every
certificate was valid, path lengths, the time to the first collision) goes to ``OUT/summary.json``,
the episodes to ``OUT/episodes.jsonl``.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections import Counter
from pathlib import Path

import numpy as np

from rawsafe import Circle, Footprint, PlannerConfig, Polygon, Pose, World, run_episode, verify_certificate
from rawsafe.experiments.visibility import VisibilityGraph
from rawsafe.modes import Mode
from rawsafe.parallel import run_tasks
from rawsafe.planning.policy import GOAL_REACHED_M
from rawsafe.world import obstacle_distance, world_to_dict


def random_world(rng: np.random.Generator) -> World:
    obstacles = []
    for _ in range(int(rng.integers(3, 12))):
        if rng.random() < 0.5:
            c = rng.uniform(2, 18, 2)
            obstacles.append(Circle(c, rng.uniform(0.3, 1.5)))
        else:
            c = rng.uniform(2, 18, 2)
            w, h = rng.uniform(0.2, 4, 2)
            a = rng.uniform(0, math.pi)
            R = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
            obstacles.append(Polygon((np.array([[-w, -h], [w, -h], [w, h], [-w, h]]) / 2) @ R.T + c))
    return World((0, 0, 20, 20), tuple(obstacles))


def episode_setup(seed: int, start_clearance: float):
    rng = np.random.default_rng(seed)
    world = random_world(rng)
    fp = Footprint.square()
    for _ in range(200):
        start = Pose(*rng.uniform(1, 19, 2), rng.uniform(-math.pi, math.pi))
        goal = rng.uniform(1, 19, 2)
        if (not world.collides(fp, start) and world.point_is_free(goal) and math.hypot(*(goal - start.position)) > 6
                and obstacle_distance(world, start.position[None])[0] >= start_clearance):
            return world, start, goal
    return None


def run_one(seed: int, modes: tuple[str, ...], policy: str, start_clearance: float, max_steps: int,
            ompl: bool) -> dict | None:
    setup = episode_setup(seed, start_clearance)
    if setup is None:
        return None
    world, start, goal = setup
    fp = Footprint.square()
    lower = VisibilityGraph(world, fp.inradius).shortest(start.position, goal)
    row = {"seed": seed, "world": world_to_dict(world), "start": [start.x, start.y, math.degrees(start.theta)],
           "goal": goal.tolist(), "optimum_lower": max(0.0, lower - GOAL_REACHED_M), "policy": policy}
    if ompl:
        from rawsafe.experiments.baselines import optimum_upper_bound, set_seed

        set_seed(seed)
        upper = optimum_upper_bound(world, fp, start, goal)
        row["optimum_upper"] = upper.length if upper.solved else math.inf
    for mode in modes:
        t0 = time.perf_counter()
        res = run_episode(world, start, goal, PlannerConfig(mode=mode, policy=policy, max_steps=max_steps,
                                                            oscillation_window=15))
        row[mode] = {"status": res.status, "reason": res.reason, "length": res.path_length, "steps": len(res.steps),
                     "seconds": time.perf_counter() - t0,
                     "certificates_valid": all(verify_certificate(c).valid for s in res.steps for c in s.certificates)}
    return row


def main() -> None:
    from tqdm import tqdm

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=3000)
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--modes", default="sound,paper", help="comma-separated: sound, paper (or raw), awgs")
    ap.add_argument("--policy", default="memory", choices=["memory", "paper"])
    ap.add_argument("--start-clearance", type=float, default=1.5)
    ap.add_argument("--max-steps", type=int, default=40)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="campaign-out")
    ap.add_argument("--no-ompl", action="store_true", help="skip the OMPL path that shows a path exists")
    args = ap.parse_args()
    ompl = not args.no_ompl
    if ompl:
        from rawsafe._extras import require

        require("experiments")
    modes = tuple(dict.fromkeys(Mode.parse(m, "modes").value for m in args.modes.split(",")))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    first_collision: dict[str, float] = {}
    rows = []
    tasks = [(args.seed + k, modes, args.policy, args.start_clearance, args.max_steps, ompl)
             for k in range(args.episodes)]
    fresh = {"max_tasks_per_child": 1} if ompl else {}    # OMPL's seed can be set once per process
    for row in tqdm(run_tasks(run_one, tasks, workers=args.workers, **fresh), total=len(tasks), unit="world"):
        if row is None:
            continue
        rows.append(row)
        for mode in modes:
            if row[mode]["status"] == "collided":
                first_collision.setdefault(mode, time.perf_counter() - t_start)
                doc = {"name": f"campaign seed {row['seed']} ({mode} collided)", "world": row["world"],
                       "start": row["start"], "goal": row["goal"],
                       "params": {"max_steps": args.max_steps, "mode": mode, "policy": args.policy}}
                (out / f"collided_{mode}_{row['seed']}.json").write_text(json.dumps(doc, indent=1))
                tqdm.write(f"seed {row['seed']}: {mode} collided after {row[mode]['steps']} steps; "
                           f"all certificates valid: {row[mode]['certificates_valid']}")
    rows.sort(key=lambda r: r["seed"])
    possible = [r for r in rows if math.isfinite(r.get("optimum_upper", math.inf))
                or any(r[m]["status"] == "reached" for m in modes)]
    both = [r for r in rows if all(r[m]["status"] == "reached" for m in modes)]
    summary = {
        "episodes": len(rows), "with_a_known_path": len(possible),
        "with_finite_lower_bound": sum(math.isfinite(r["optimum_lower"]) for r in rows),
        "seconds": time.perf_counter() - t_start,
        "start_clearance": args.start_clearance, "max_steps": args.max_steps, "policy": args.policy,
        "modes": {m: {"statuses": dict(Counter(r[m]["status"] for r in rows)),
                      "reached_where_a_path_is_known": sum(r[m]["status"] == "reached" for r in possible),
                      "collided_with_valid_certificates": sum(r[m]["status"] == "collided"
                                                              and r[m]["certificates_valid"] for r in rows),
                      "seconds_to_first_collision": first_collision.get(m),
                      "median_length_over_lower_bound": float(np.median(
                          [r[m]["length"] / r["optimum_lower"] for r in rows
                           if r[m]["status"] == "reached" and r["optimum_lower"] > 0] or [math.nan])),
                      "mean_length_where_all_reached": float(np.mean([r[m]["length"] for r in both]))
                      if both else None,
                      "seconds_per_step": sum(r[m]["seconds"] for r in rows) / max(1, sum(r[m]["steps"] for r in rows))}
                  for m in modes},
        "episodes_all_reached": len(both)}
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    (out / "episodes.jsonl").write_text("".join(json.dumps({k: v for k, v in r.items() if k != "world"}) + "\n"
                                                for r in rows))
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
