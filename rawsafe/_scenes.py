"""Seeded random local scenes (robot frame) for tests, benchmarks and the corpus."""

from __future__ import annotations

import math

import numpy as np

from .footprint import Footprint
from .grid import FieldOfView
from .sdp import LocalScene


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
    while sum(len(p) for p in pts) < n_points:
        pts.append(_sector_point(rng, fov)[None])
    cloud = np.concatenate(pts)[:n_points] if n_points else np.zeros((0, 2))
    keep = (np.abs(cloud) > 0.5 + clearance).any(axis=1)
    cloud = cloud[keep]
    while len(cloud) < n_points:
        p = _sector_point(rng, fov)
        if (np.abs(p) > 0.5 + clearance).any():
            cloud = np.vstack([cloud, p])
    cloud = np.unique(cloud, axis=0)
    dist = rng.uniform(5, 60)
    ang = rng.uniform(-math.pi, math.pi)
    goal = dist * np.array([math.cos(ang), math.sin(ang)])
    return LocalScene(Footprint.square(1.0), cloud, fov.grid(), goal)


def _sector_point(rng: np.random.Generator, fov: FieldOfView) -> np.ndarray:
    r = rng.uniform(0.6, 1.2 * fov.radius)
    a = rng.uniform(-fov.half_angle, fov.half_angle)
    return np.array([r * math.cos(a), r * math.sin(a)])


def corpus(seed: int, count: int, low: int = 20, high: int = 1000) -> list[LocalScene]:
    """The seeded corpus: ``count`` scenes with point counts drawn uniformly from [low, high]."""
    rng = np.random.default_rng(seed)
    return [random_scene(rng, int(rng.integers(low, high + 1))) for _ in range(count)]
