"""A clearance raster that answers the ground-truth collision query fast, with the same answer.

For a sampling planner that asks millions of "does the body at this pose collide?"
questions.  Let d(c) be the distance from the reference point c to the obstacle set
(obstacles and the outside of the bounds; 0 inside them), r_in the distance from the
reference point to the nearest footprint edge and r_out the circumradius.  Then

* d(c) > r_out  => every body point is within r_out of c, so the body is free;
* d(c) < r_in   => an obstacle point lies in the inscribed disc, so the body collides;

and only poses in between go to the exact test ``World.collides``.  d(c) is bracketed
from the nearest raster cell g by the triangle inequality: |d(c) - d(g)| <= |c - g|,
with d(g) computed exactly (to rounding) at every cell centre, so the fast answers
are the exact answers.  Units: metres.
"""

from __future__ import annotations

import math

import numpy as np

from ..core.footprint import Footprint, Pose
from .model import Circle, Polygon, World

#: Slack in metres against rounding in the raster distances.
_ROUNDING_SLACK_M = 1e-9


class ClearanceMap:
    """``collides(x, y, theta)`` equal to ``world.collides(footprint, Pose(x, y, theta))``, mostly in O(1)."""

    def __init__(self, world: World, footprint: Footprint, cell: float = 0.1) -> None:
        self.world, self.footprint, self.cell = world, footprint, float(cell)
        x0, y0, x1, y1 = world.bounds
        self._origin = np.array([x0, y0])
        nx, ny = math.ceil((x1 - x0) / cell) + 1, math.ceil((y1 - y0) / cell) + 1
        self._shape = (nx, ny)
        xs, ys = x0 + cell * np.arange(nx), y0 + cell * np.arange(ny)
        self._distance = obstacle_distance(world, np.stack(np.meshgrid(xs, ys, indexing="ij"), -1).reshape(-1, 2)
                                           ).reshape(nx, ny)
        self.r_in = footprint.inradius
        self.r_out = footprint.circumradius
        self.exact_calls = 0

    def collides(self, x: float, y: float, theta: float) -> bool:
        i = round((x - self._origin[0]) / self.cell)
        j = round((y - self._origin[1]) / self.cell)
        if not (0 <= i < self._shape[0] and 0 <= j < self._shape[1]):
            return True
        gap = math.hypot(x - (self._origin[0] + i * self.cell), y - (self._origin[1] + j * self.cell))
        d = float(self._distance[i, j])
        if d - gap > self.r_out + _ROUNDING_SLACK_M:
            return False
        if d + gap < self.r_in - _ROUNDING_SLACK_M:
            return True
        self.exact_calls += 1
        return self.world.collides(self.footprint, Pose(x, y, theta))


def obstacle_distance(world: World, points: np.ndarray, within: float | None = None) -> np.ndarray:
    """Distance (m) from each point to the union of the obstacles and the outside of the bounds; with ``within``
    (m), the distance or ``within``, whichever is less (only the obstacles that near are looked at)."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    x0, y0, x1, y1 = world.bounds
    d = np.minimum.reduce([p[:, 0] - x0, x1 - p[:, 0], p[:, 1] - y0, y1 - p[:, 1]]).clip(min=0.0)
    near = world.obstacles if within is None else \
        [world.obstacles[i] for i in world.near(p.min(axis=0) - within, p.max(axis=0) + within)]
    if within is not None:
        d = np.minimum(d, within)
    for o in near:
        if isinstance(o, Circle):
            d = np.minimum(d, (np.hypot(*(p - o.centre).T) - o.radius).clip(min=0.0))
        elif isinstance(o, Polygon):
            for a, b in o.edges():
                ab = b - a
                t = np.clip((p - a) @ ab / (ab @ ab), 0.0, 1.0)
                d = np.minimum(d, np.hypot(*(p - a - t[:, None] * ab).T))
            d = np.where(o.contains(p), 0.0, d)
    return d
