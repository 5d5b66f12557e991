"""Seeded random local scenes (robot frame) for tests, benchmarks and the corpus."""

from __future__ import annotations

import math

import numpy as np

from ..core.footprint import Footprint
from ..filter import LocalScene
from ..filter.grid import FieldOfView


def random_scene(rng: np.random.Generator, n_points: int, *, fov: FieldOfView | None = None,
                 clearance: float = 0.25) -> LocalScene:
    """A scene with ``n_points`` obstacle points inside the FOV sector (plus 20 % margin in range).

    Half the points lie on a few random walls (segments), half are scattered, all at
    least ``clearance`` metres (Chebyshev distance) outside the 1 x 1 m body; the goal is
    5–60 m away.  Points hugging two adjacent sides of the body make the SDP genuinely
    infeasible (no ellipse through the corners is that flat on two sides), hence the clearance.
    """
    fov = fov or FieldOfView()
    pts: list[np.ndarray] = []
    n_wall = n_points // 2
    n_walls = max(1, min(4, n_wall // 10 + 1))
    for k in range(n_walls):
        cnt = n_wall // n_walls + (1 if k < n_wall % n_walls else 0)
        a = _sector_point(rng, fov)
        b = a + rng.uniform(-3, 3, 2)
        t = rng.uniform(0, 1, cnt)[:, None]
        pts.append(a + t * (b - a))
    have = sum(len(p) for p in pts)
    if have < n_points:
        pts.append(_sector_points(rng, fov, n_points - have))
    cloud = np.concatenate(pts)[:n_points] if n_points else np.zeros((0, 2))
    keep = (np.abs(cloud) > 0.5 + clearance).any(axis=1)
    cloud = cloud[keep]
    while len(cloud) < n_points:  # refill with the first draws outside the clearance box
        state = rng.bit_generator.state
        trial = _sector_points(rng, fov, 2 * (n_points - len(cloud)) + 8)
        ok = np.flatnonzero((np.abs(trial) > 0.5 + clearance).any(axis=1))[: n_points - len(cloud)]
        rng.bit_generator.state = state       # draw exactly as many as the point-by-point loop did
        used = int(ok[-1]) + 1 if len(ok) == n_points - len(cloud) else len(trial)
        trial = _sector_points(rng, fov, used)
        cloud = np.vstack([cloud, trial[(np.abs(trial) > 0.5 + clearance).any(axis=1)]])
    cloud = np.unique(cloud, axis=0)
    dist = rng.uniform(5, 60)
    ang = rng.uniform(-math.pi, math.pi)
    goal = dist * np.array([math.cos(ang), math.sin(ang)])
    return LocalScene(Footprint.square(1.0), cloud, fov.grid(), goal)


def _sector_point(rng: np.random.Generator, fov: FieldOfView) -> np.ndarray:
    return _sector_points(rng, fov, 1)[0]


def _sector_points(rng: np.random.Generator, fov: FieldOfView, k: int) -> np.ndarray:
    """k points uniform in (range, bearing) over the sector, drawn range then bearing per point."""
    draws = rng.uniform(np.tile([0.6, -fov.half_angle], k), np.tile([1.2 * fov.radius, fov.half_angle], k))
    r, a = draws[0::2], draws[1::2]
    return np.stack([r * np.cos(a), r * np.sin(a)], axis=1)


def corpus(seed: int, count: int, low: int = 20, high: int = 1000) -> list[LocalScene]:
    """The seeded corpus: ``count`` scenes with point counts drawn uniformly from [low, high]."""
    rng = np.random.default_rng(seed)
    return [random_scene(rng, int(rng.integers(low, high + 1))) for _ in range(count)]

