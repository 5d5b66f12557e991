"""Degenerate local scenes (robot frame), where a certified ellipse obviously exists: the families the
structured back-end must answer itself (tests/test_degenerate.py, the ``degenerate`` fuzz property, the
degenerate corpus of examples/agreement_corpus.py)."""

from __future__ import annotations

import math

import numpy as np

from ..core.footprint import Footprint
from ..filter import LocalScene
from ..filter.grid import FieldOfView

#: The degenerate families of :func:`degenerate_scene`, in the order they are drawn.
DEGENERATE_FAMILIES = ("few points", "near a grid point", "collinear", "at the grid's edge", "far outside",
                       "hugging one side", "repeated points")


def degenerate_scene(rng: np.random.Generator, family: str, *, fov: FieldOfView | None = None) -> LocalScene:
    """A scene of one degenerate ``family`` (robot frame, 1 x 1 m body, the paper's grid by default), each
    with an obvious certified ellipse (every point strictly outside the body, on at most one side of it
    when close, so no point pair pins two adjacent sides):

    * ``few points``: 1-3 points 0.75-8 m away;  ``near a grid point``: 1-3 points within 0-3 cm of grid
      points;  ``collinear``: 2-200 points on one segment (some along the body's axis), those 25 cm or
      more clear of the body (closer, a line past a corner pins two sides);
    * ``at the grid's edge``: points on the sector's arc or its two edges;  ``far outside``: 1-20 points
      10-1000 m away;  ``hugging one side``: 1-30 points 1 mm - 10 cm off one side of the body;
    * ``repeated points``: a few points, each repeated up to 5 times (the scene keeps one of each).

    The goal is 1-60 m away in any direction, a quarter of the time on a grid point.
    """
    fov = fov or FieldOfView()
    grid = fov.grid()
    if family == "few points":
        pts = _ring_points(rng, int(rng.integers(1, 4)), 0.75, 8.0)
    elif family == "near a grid point":
        k = int(rng.integers(1, 4))
        outside = grid[(np.abs(grid) > 0.55).any(axis=1)]
        pts = outside[rng.integers(0, len(outside), k)] + _ring_points(rng, k, 0.0, 0.03)
    elif family == "collinear":
        a = _ring_points(rng, 1, 0.75, 6.0)[0] if rng.random() < 0.7 else np.array([rng.uniform(0.6, 3.0), 0.0])
        b = a + (rng.uniform(-4, 4, 2) if rng.random() < 0.7 else np.array([rng.uniform(0, 4), 0.0]))
        pts = a + np.unique(rng.uniform(0, 1, int(rng.integers(2, 201))))[:, None] * (b - a)
        pts = pts[(np.abs(pts) > 0.75).any(axis=1)]   # the part of the segment clear of the body
    elif family == "at the grid's edge":
        k = int(rng.integers(1, 30))
        bearing = np.where(rng.random(k) < 0.5, rng.choice([-1, 1], k) * fov.half_angle,
                           rng.uniform(-fov.half_angle, fov.half_angle, k))
        rng_m = np.where(rng.random(k) < 0.5, fov.radius, rng.uniform(0.8, fov.radius, k))
        pts = np.stack([rng_m * np.cos(bearing), rng_m * np.sin(bearing)], axis=1)
    elif family == "far outside":
        pts = _ring_points(rng, int(rng.integers(1, 21)), 10.0, 1000.0)
    elif family == "hugging one side":
        side = int(rng.integers(0, 4))
        k = int(rng.integers(1, 31))
        off = 0.5 + 10 ** rng.uniform(-3, -1, k)
        along = rng.uniform(-0.45, 0.45, k)
        pts = np.stack([off, along], axis=1) @ _ROTATIONS[side].T
    elif family == "repeated points":
        base = _ring_points(rng, int(rng.integers(1, 6)), 0.75, 6.0)
        pts = np.repeat(base, rng.integers(1, 6, len(base)), axis=0)
        pts = pts[rng.permutation(len(pts))]
    else:
        raise ValueError(f"family must be one of {DEGENERATE_FAMILIES}, got {family!r}")
    goal = grid[rng.integers(0, len(grid))] if rng.random() < 0.25 else _ring_points(rng, 1, 1.0, 60.0)[0]
    return LocalScene(Footprint.square(1.0), pts, grid, goal)


_ROTATIONS = [np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]]) for a in
              (0.0, math.pi / 2, math.pi, 3 * math.pi / 2)]


def _ring_points(rng: np.random.Generator, k: int, low: float, high: float) -> np.ndarray:
    """k points with range uniform in [low, high] metres and any bearing."""
    r, a = rng.uniform(low, high, k), rng.uniform(-math.pi, math.pi, k)
    return np.stack([r * np.cos(a), r * np.sin(a)], axis=1)


def degenerate_corpus(seed: int, count: int) -> list[LocalScene]:
    """``count`` seeded degenerate scenes, the families taken in turn."""
    rng = np.random.default_rng(seed)
    return [degenerate_scene(rng, DEGENERATE_FAMILIES[k % len(DEGENERATE_FAMILIES)]) for k in range(count)]
