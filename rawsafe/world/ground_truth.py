"""The ground truth that judges every experiment: the robot's real body against the real world.

Independent of anything the robot sensed or believed; a planner never reads it (except where a
test or an experiment asks it to, e.g. to refuse a start pose that is already in collision).
"""

from __future__ import annotations

import math

import numpy as np

from ..core.footprint import Footprint, Pose
from ..core.motion import Motion
from ..errors import InvalidArgument
from .model import World

#: Spacing in metres of the poses at which a driven motion is checked against the world.
GROUND_TRUTH_STEP_M = 0.01


def motion_collides(world: World, footprint: Footprint, motions: list[Motion], step: float = GROUND_TRUTH_STEP_M
                    ) -> Pose | None:
    """First pose along ``motions`` (checked every ``step`` metres and at each end) that collides, or None."""
    for m in motions:
        n = max(1, math.ceil(m.length / step))
        for k in range(n + 1):
            pose = m.pose_at(m.length * k / n)
            if world.collides(footprint, pose):
                return pose
    return None



def validate_start_goal(world: World, start: Pose, goal: np.ndarray, footprint: Footprint) -> None:
    """Raise InvalidArgument when the start pose collides or the goal is not free space, saying which: outside
    the world's bounds (and what they are) or in which obstacle."""
    x0, y0, x1, y1 = world.bounds
    walls = f"the world's bounds x {x0:g}..{x1:g}, y {y0:g}..{y1:g} m"
    if world.collides(footprint, start):
        body = footprint.at(start)
        where = f"outside {walls}" if not world.inside_bounds(body).all() else \
            f"in collision with {_touched(world, body)}"
        raise InvalidArgument("start", f"{start.as_tuple()} puts the body {where}")
    if not world.point_is_free(goal):
        p = np.asarray(goal, dtype=float).reshape(2)
        where = f"outside {walls}" if not world.inside_bounds(p[None])[0] else \
            f"inside {_touched(world, p[None])}"
        raise InvalidArgument("goal", f"{p.tolist()} lies {where}")


def _touched(world: World, points: np.ndarray) -> str:
    """The obstacles near the points' box, named by index (a few)."""
    near = world.near(points.min(axis=0), points.max(axis=0))
    return ", ".join(f"obstacles[{i}]" for i in near[:3]) + (" ..." if len(near) > 3 else "") or "an obstacle"
