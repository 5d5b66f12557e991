"""The FOV grid of candidate waypoints (paper §III-B)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.validate import as_scalar
from ..errors import InvalidArgument

#: A step divides its range when range / step is within this of an integer.
_DIVIDES_TOL = 1e-6


@dataclass(frozen=True)
class FieldOfView:
    """Sector r in (0, radius], |theta| <= half_angle around the heading (+x in the robot frame);
    half_angle = pi (180 deg) is the full circle of a 360 deg lidar.

    Discretised in steps ``dr`` (m) and ``dtheta`` (rad): N = (2 half_angle / dtheta + 1) * radius / dr
    grid points (the paper: 5 m, 0.2 m, 60 deg, 1 deg -> N = 121 * 25 = 3025); the full circle has
    2 pi / dtheta angles (+-pi is one direction).
    """

    radius: float = 5.0
    dr: float = 0.2
    half_angle: float = math.radians(60.0)
    dtheta: float = math.radians(1.0)

    def __post_init__(self) -> None:
        R = as_scalar(self.radius, "fov.radius", low=0.0, low_open=True, high=1e3)
        dr = as_scalar(self.dr, "fov.dr", low=0.0, low_open=True, high=R)
        th = as_scalar(self.half_angle, "fov.half_angle", low=0.0, high=math.pi)
        dth = as_scalar(self.dtheta, "fov.dtheta", low=0.0, low_open=True, high=max(2 * th, 1e-300))
        for name, ratio in (("fov.dr", R / dr), ("fov.dtheta", 2 * th / dth if th > 0 else 0.0)):
            if abs(ratio - round(ratio)) > _DIVIDES_TOL:
                raise InvalidArgument(name, f"must divide its range evenly; range/step = {ratio!r}")
        object.__setattr__(self, "radius", R)
        object.__setattr__(self, "dr", dr)
        object.__setattr__(self, "half_angle", th)
        object.__setattr__(self, "dtheta", dth)

    @classmethod
    def from_degrees(cls, radius: float = 5.0, dr: float = 0.2, half_angle_deg: float = 60.0,
                     dtheta_deg: float = 1.0) -> FieldOfView:
        for name, v in (("fov.half_angle_deg", half_angle_deg), ("fov.dtheta_deg", dtheta_deg)):
            as_scalar(v, name)
        if not 0 <= half_angle_deg <= 180:
            raise InvalidArgument("fov.half_angle_deg", f"must lie in [0, 180], got {half_angle_deg!r}")
        half = math.pi if half_angle_deg == 180 else math.radians(half_angle_deg)
        return cls(radius, dr, half, math.radians(dtheta_deg))

    @property
    def full_circle(self) -> bool:
        return self.half_angle == math.pi

    @property
    def n_radii(self) -> int:
        return int(round(self.radius / self.dr))

    @property
    def n_angles(self) -> int:
        return int(round(2 * self.half_angle / self.dtheta)) + (0 if self.full_circle else 1)

    def angles(self) -> np.ndarray:
        """The grid's bearings (rad), increasing from -half_angle; the full circle leaves out +pi (= -pi)."""
        return np.linspace(-self.half_angle, self.half_angle, self.n_angles, endpoint=not self.full_circle)

    def grid(self) -> np.ndarray:
        """Grid points gamma_j, shape (N, 2), metres, robot frame; index j = angle_index * n_radii + radius_index."""
        radii = self.dr * np.arange(1, self.n_radii + 1)
        a, r = np.meshgrid(self.angles(), radii, indexing="ij")
        pts = np.stack([(r * np.cos(a)).ravel(), (r * np.sin(a)).ravel()], axis=1)
        pts.setflags(write=False)
        return pts

    def to_dict(self) -> dict:
        return {"radius": self.radius, "dr": self.dr, "half_angle_deg": math.degrees(self.half_angle),
                "dtheta_deg": math.degrees(self.dtheta)}
