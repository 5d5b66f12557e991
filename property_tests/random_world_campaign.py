"""Random-world episode campaign for the paper-faithful planner: how often does it collide in ground truth
while every certificate is valid?  (A precursor of a full fuzzing runner.)

    python property_tests/random_world_campaign.py --seed 1000 --episodes 86 --out campaign-out

Each episode: a 20 x 20 m world with 3-11 random boxes and discs, a collision-free start and a free goal
at least 6 m away, at most 40 steps.  Collisions are written as scenario files that `rawsafe run` replays.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from rawsafe import Circle, Footprint, PlannerConfig, Polygon, Pose, World, run_episode, verify_certificate
from rawsafe.world import world_to_dict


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


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=1000)
    ap.add_argument("--episodes", type=int, default=86)
    ap.add_argument("--out", default="campaign-out")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    fp = Footprint.square()
    ran = collided = valid = 0
    for k in range(args.episodes):
        rng = np.random.default_rng(args.seed + k)
        world = random_world(rng)
        for _ in range(50):
            start = Pose(*rng.uniform(1, 19, 2), rng.uniform(-math.pi, math.pi))
            goal = rng.uniform(1, 19, 2)
            if not world.collides(fp, start) and world.point_is_free(goal) and math.hypot(*(goal - start.position)) > 6:
                break
        else:
            continue
        ran += 1
        res = run_episode(world, start, goal, PlannerConfig(max_steps=40, oscillation_window=15))
        if res.status == "collided":
            collided += 1
            ok = all(verify_certificate(c).valid for s in res.steps for c in s.certificates)
            valid += ok
            doc = {"name": f"campaign seed {args.seed + k}", "world": world_to_dict(world),
                   "start": [start.x, start.y, math.degrees(start.theta)], "goal": goal.tolist(),
                   "params": {"max_steps": 40}}
            (out / f"collided_{args.seed + k}.json").write_text(json.dumps(doc, indent=1))
            print(f"episode {k}: collided after {len(res.steps)} steps; all certificates valid: {ok}", flush=True)
    print(f"{ran} episodes, {collided} collided in ground truth, {valid} of them with every certificate valid")


if __name__ == "__main__":
    main()
