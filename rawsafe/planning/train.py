"""Train the linear waypoint policy by fitted Q iteration in one training world (paper §III-B), reproducibly.

``rawsafe train --seed 0 --out rawsafe/data/policy_weights.json`` regenerates the shipped weights.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.footprint import Footprint, Pose
from ..filter.grid import FieldOfView
from ..world.model import Polygon, World
from .policy import FEATURES, GOAL_REACHED_M, LinearPolicy, features, fitted_q_iteration, reward
from .reeds_shepp import shortest_path
from .sensing import RangeSensor

GAMMA = 0.5
EPISODES = 8
STEPS_PER_EPISODE = 30
EPSILON = 0.2
ACTIONS_PER_STATE = 12
NEXT_STATE_STRIDE = 7


def training_world() -> World:
    """30 x 30 m with five convex obstacles: the one world the policy is trained in."""
    boxes = [((8, 6), (11, 10)), ((15, 14), (18, 19)), ((6, 18), (9, 21)), ((20, 5), (23, 9)), ((12, 23), (16, 25))]
    return World((0, 0, 30, 30), tuple(Polygon([[a, b], [c, b], [c, d], [a, d]]) for (a, b), (c, d) in boxes))


def _free_pose(world: World, fp: Footprint, rng: np.random.Generator) -> Pose:
    while True:
        p = Pose(rng.uniform(2, 28), rng.uniform(2, 28), rng.uniform(-math.pi, math.pi))
        if not world.collides(fp, p):
            return p


def train(seed: int = 0, iterations: int = 200) -> LinearPolicy:
    """Fitted Q iteration on samples from epsilon-greedy episodes; deterministic for a given seed."""
    rng = np.random.default_rng(seed)
    world, fp, fov = training_world(), Footprint.square(1.0), FieldOfView.from_degrees(5.0, 0.5, 60.0, 4.0)
    sensor, grid = RangeSensor(fov, math.radians(1.0)), fov.grid()
    w = np.array([-1.0, 1.0, 0.5, -1.0, 0.0])
    samples: list[tuple[np.ndarray, float, np.ndarray | None]] = []

    def drive(pose: Pose, j: int) -> Pose | None:
        wp = pose.to_world(grid[j][None])[0]
        path = shortest_path(pose, Pose(wp[0], wp[1], pose.theta + math.atan2(grid[j][1], grid[j][0])))
        m = path.pose_at(min(1.0, path.length))
        return None if path.length == 0 else Pose(m.x, m.y, math.remainder(m.theta, 2 * math.pi))

    def observe(pose: Pose, goal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        goal_local = pose.to_local(goal)[0]
        phi_all = features(grid, sensor.scan(world, pose), goal_local, fov.radius)
        return phi_all, np.hypot(*(grid - goal_local).T) <= GOAL_REACHED_M

    for _ in range(EPISODES):
        pose = _free_pose(world, fp, rng)
        goal = _free_pose(world, fp, rng).position
        while math.hypot(*(goal - pose.position)) > 15.0:
            goal = _free_pose(world, fp, rng).position
        for _ in range(STEPS_PER_EPISODE):
            phi_all, at_goal = observe(pose, goal)
            greedy = int(np.argmax(phi_all @ w))
            tried = [greedy, *rng.choice(len(grid), ACTIONS_PER_STATE, replace=False).tolist()]
            for j in tried:  # AWGS-style training: motions are not stopped by collisions
                r = float(reward(phi_all[j:j + 1], at_goal[j:j + 1])[0])
                nxt = None if at_goal[j] else drive(pose, j)
                samples.append((phi_all[j], r, None if nxt is None else observe(nxt, goal)[0][::NEXT_STATE_STRIDE]))
            j = int(rng.integers(len(grid))) if rng.random() < EPSILON else greedy
            nxt = None if at_goal[j] else drive(pose, j)
            if nxt is None:
                break
            pose = nxt
    w = fitted_q_iteration(samples, w, GAMMA, iterations)
    provenance = {"method": "fitted Q iteration, linear features " + ", ".join(FEATURES), "seed": seed,
                  "training_world": "rawsafe.train.training_world()", "episodes": EPISODES,
                  "steps_per_episode": STEPS_PER_EPISODE, "actions_per_state": ACTIONS_PER_STATE + 1,
                  "epsilon": EPSILON, "gamma": GAMMA,
                  "samples": len(samples), "fov": fov.to_dict(),
                  "command": f"rawsafe train --seed {seed} --out rawsafe/data/policy_weights.json"}
    return LinearPolicy(w, provenance)
