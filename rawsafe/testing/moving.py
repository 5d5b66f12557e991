"""Shielded episodes among people and other robots (``rawsafe fuzz --property moving``).

A go-to-goal controller (turn toward the goal, drive when facing it) proposes commands, the
:class:`~rawsafe.Shield` filters them, and the simulation moves the robot by what the shield let through and
the :class:`~rawsafe.world.walkers.Walker` discs along their paths.  The ground truth samples every cycle in
time: a body meeting a walker while the shield's command moves it is a collision **while moving** (what passive
safety rules out); one that meets a robot standing still is a walker running into it (reported, not a
violation).  The simulated robot stops within the cycle the shield says stop (its certified braking is part of
every command, not simulated).  Untrusted glue.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..core.bounds import ErrorBounds
from ..core.episode import verify_episode
from ..core.footprint import Footprint, Pose
from ..planning.sensing import Lidar, RangeSensor
from ..shield import Shield
from ..world.model import World
from ..world.walkers import Walker, walker_collision, world_at

#: the robot of the campaign: a 0.4 x 0.3 m body, a 360 deg / 0.5 deg lidar to 4 m
BODY = Footprint.rectangle(0.4, 0.3, 0.2)
LIDAR = Lidar(angle_min=-math.pi, angle_increment=math.radians(0.5), count=720, range_max=4.0)


@dataclass
class MovingOutcome:
    """How a shielded episode among walkers ended: ``status`` ("reached", "step-limit", "stopped-safe" or
    "collided"), ``moving_collision`` / ``rest_collision`` (time s and pose of the first contact while the robot
    moved / stood still, or None), ``steps``, ``time`` (s), the log's verdict, and the shield's decisions by kind."""

    status: str
    moving_collision: tuple[float, Pose] | None
    rest_collision: tuple[float, Pose] | None
    steps: int
    time: float
    verdict: str
    actions: dict = field(default_factory=dict)
    lines: list = field(default_factory=list, repr=False)


def go_to_goal(pose: Pose, goal: np.ndarray, v_max: float, w_max: float = 1.5) -> tuple[float, float]:
    """(v m/s, w rad/s) toward ``goal``: turn by twice the bearing error (clipped), drive v_max cos(error)."""
    err = math.remainder(math.atan2(goal[1] - pose.y, goal[0] - pose.x) - pose.theta, 2 * math.pi)
    return v_max * max(math.cos(err), 0.0), max(-w_max, min(w_max, 2.0 * err))


def shield_episode(world: World, walkers: Sequence[Walker], start: Pose, goal: Sequence[float],
                   bounds: ErrorBounds, *, footprint: Footprint = BODY, lidar: Lidar = LIDAR, dt: float = 0.1,
                   v_max: float = 0.5, max_time: float = 60.0, goal_tolerance: float = 0.3,
                   on_change: str = "stop", stop_on_contact: bool = True) -> MovingOutcome:
    """One shielded episode (module docstring); the shield's log verified at the end."""
    goal = np.asarray(goal, dtype=float)
    lines: list[bytes] = []
    shield = Shield(footprint, lidar, start, no_return="free", bounds=bounds, goal=list(goal),
                    goal_tolerance=goal_tolerance, log=lines.append, on_change=on_change,
                    extent=(world.bounds[0] - 1, world.bounds[1] - 1, world.bounds[2] + 1, world.bounds[3] + 1))
    sensor = RangeSensor(lidar=lidar)
    pose, t, status, moving, resting, actions = start, 0.0, "step-limit", None, None, {}
    steps = 0
    while t < max_time - 1e-9:
        if math.hypot(goal[0] - pose.x, goal[1] - pose.y) <= goal_tolerance:
            status = "reached"
            break
        shield.add_scan(sensor.ranges(world_at(world, walkers, t), pose), pose)
        d = shield.filter(*go_to_goal(pose, goal, v_max), dt, pose)
        actions[d.action] = actions.get(d.action, 0) + 1
        hit = walker_collision(world, walkers, footprint, list(d.motions), t, t + dt, pose)
        if hit is not None:
            if d.motions and moving is None:
                moving = hit
            elif not d.motions and resting is None:
                resting = hit
            if stop_on_contact:
                status = "collided"
                if d.motions:
                    end = d.motions[-1].end
                    pose = Pose(end.x, end.y, end.theta)
                steps += 1
                t += dt
                break
        if d.motions:
            end = d.motions[-1].end
            pose = Pose(end.x, end.y, math.remainder(end.theta, 2 * math.pi))
        steps += 1
        t += dt
        if shield.status.world_changed or shield.status.lost:
            status = "stopped-safe"
            break
    # a contact while moving contradicts the certificate; a walker running into a robot at rest does not
    shield.close("collided" if moving is not None else ("reached" if status == "reached" else "stopped-safe"))
    verdict = verify_episode(lines).verdict
    return MovingOutcome(status, moving, resting, steps, t, verdict, actions, lines)
