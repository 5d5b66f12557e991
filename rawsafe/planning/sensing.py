"""The limited-FOV range sensor (paper §III-B): ray casting with occlusion, in the robot frame.

Decision: the sensor sits at the robot's reference point (the body centre) and
looks along the heading.  Each ray returns its first hit within the FOV radius,
so a point behind a nearer obstacle is never seen.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.footprint import Pose
from ..core.validate import as_scalar
from ..filter.grid import FieldOfView
from ..world.model import World

#: A ray and a wall this close to parallel (|cross product| of unit ray and edge) do not meet.
_PARALLEL = 1e-15


@dataclass(frozen=True)
class RangeSensor:
    """Rays every ``resolution`` radians across the FOV sector, up to ``fov.radius`` metres."""

    fov: FieldOfView = FieldOfView()
    resolution: float = math.radians(0.5)

    def __post_init__(self) -> None:
        as_scalar(self.resolution, "sensor.resolution", low=0.0, low_open=True, high=math.pi)

    @property
    def ray_angles(self) -> np.ndarray:
        """Bearings of the rays (rad, robot frame), increasing; a full circle leaves out +pi (= -pi)."""
        full = self.fov.full_circle
        n = max(2, int(round(2 * self.fov.half_angle / self.resolution)) + (0 if full else 1))
        return np.linspace(-self.fov.half_angle, self.fov.half_angle, n, endpoint=not full)

    def scan(self, world: World, pose: Pose) -> np.ndarray:
        """Visible obstacle points O_t, shape (m, 2), in the robot frame (metres)."""
        return self.points(pose, self.ranges(world, pose))

    def points(self, pose: Pose, t: np.ndarray) -> np.ndarray:
        """The hit points of per-ray ranges ``t`` (from ``ranges``), robot frame, without duplicates."""
        hit = np.isfinite(t)
        angles = pose.theta + self.ray_angles[hit]
        world_pts = pose.position + t[hit, None] * np.stack([np.cos(angles), np.sin(angles)], axis=1)
        return np.unique(pose.to_local(world_pts), axis=0)

    def ranges(self, world: World, pose: Pose) -> np.ndarray:
        """Distance (m) to the first hit along each ray of ``ray_angles``; inf when none within the radius."""
        angles = pose.theta + self.ray_angles
        d = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        p = pose.position
        t = np.full(len(angles), np.inf)
        seg = world.wall_segments()
        if len(seg):
            q, s = seg[:, 0, :], seg[:, 1, :] - seg[:, 0, :]
            denom = d[:, None, 0] * s[None, :, 1] - d[:, None, 1] * s[None, :, 0]
            qp = q[None, :, :] - p
            with np.errstate(divide="ignore", invalid="ignore"):
                tt = (qp[..., 0] * s[None, :, 1] - qp[..., 1] * s[None, :, 0]) / denom
                uu = (qp[..., 0] * d[:, None, 1] - qp[..., 1] * d[:, None, 0]) / denom
            ok = (np.abs(denom) > _PARALLEL) & (tt >= 0) & (uu >= 0) & (uu <= 1)
            t = np.minimum(t, np.where(ok, tt, np.inf).min(axis=1))
        for c in world.circles():
            pc = p - c.centre
            b = d @ pc
            disc = b * b - (pc @ pc - c.radius**2)
            root = -b - np.sqrt(np.maximum(disc, 0.0))
            t = np.minimum(t, np.where((disc >= 0) & (root >= 0), root, np.inf))
        return np.where(t <= self.fov.radius, t, np.inf)
