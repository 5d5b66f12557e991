"""One planning cycle's SDP input in the robot frame, and the quadric's linear rows."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..core.footprint import Footprint
from ..core.validate import as_points, as_vector
from ..errors import InvalidArgument
from .grid import FieldOfView


def quadric_rows(points: np.ndarray) -> np.ndarray:
    """Rows [x^2, 2xy, y^2, x, y, 1]: f(points) = rows @ (p11, p12, p22, q1, q2, r)."""
    x, y = points[:, 0], points[:, 1]
    return np.stack([x * x, 2 * x * y, y * y, x, y, np.ones_like(x)], axis=1)


@dataclass(frozen=True)
class LocalScene:
    """One planning cycle's input in the robot frame: body, obstacle points O_t, grid gamma, goal z_g (metres).
    A point a scan repeats is kept once (first occurrence, order kept); grid points must be distinct."""

    footprint: Footprint
    obstacles: np.ndarray
    grid: np.ndarray
    goal: np.ndarray

    def __post_init__(self) -> None:
        if not isinstance(self.footprint, Footprint):
            raise InvalidArgument("footprint", f"must be a Footprint, got {type(self.footprint).__name__}")
        points = as_points(self.obstacles, "obstacles", unique=False)
        if len(points) > 1:
            points = points[np.sort(np.unique(points, axis=0, return_index=True)[1])]
            points.setflags(write=False)
        object.__setattr__(self, "obstacles", points)
        object.__setattr__(self, "grid", as_points(self.grid, "grid", allow_empty=False))
        object.__setattr__(self, "goal", as_vector(self.goal, "goal", 2))

    @classmethod
    def build(cls, obstacles: object, goal: object, *, footprint: Footprint | None = None,
              fov: FieldOfView | None = None) -> LocalScene:
        """A scene with the paper's defaults: 1 x 1 m body, 5 m / 0.2 m / 60 deg / 1 deg FOV grid."""
        return cls(footprint or Footprint.square(1.0), obstacles, (fov or FieldOfView()).grid(), goal)
