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
    """Raise InvalidArgument when the start pose collides or the goal is not free space."""
    if world.collides(footprint, start):
        raise InvalidArgument("start", f"{start.as_tuple()} puts the body in collision or outside the bounds")
    if not world.point_is_free(goal):
        raise InvalidArgument("goal", f"{np.asarray(goal).tolist()} lies inside an obstacle or outside the bounds")
