"""Plane geometry shared by the body, the worlds and the solvers: convex hulls and convex containment.

Float arithmetic (numpy); nothing here decides safety.  The exact decisions live in
:mod:`rawsafe.core.exact` and the checks.
"""

from __future__ import annotations

import numpy as np


def convex_hull_indices(points: np.ndarray) -> np.ndarray:
    """Indices of the convex-hull vertices of ``points`` (n, 2), counter-clockwise from the lowest-x point
    (Andrew's monotone chain; points on an edge are dropped)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    order = np.lexsort((pts[:, 1], pts[:, 0])).tolist()
    if len(order) < 3:
        return np.array(order, dtype=int)
    xy = pts.tolist()

    def chain(indices: list[int]) -> list[int]:
        out: list[int] = []
        for i in indices:
            while len(out) >= 2:
                (ax, ay), (bx, by), (cx, cy) = xy[out[-2]], xy[out[-1]], xy[i]
                if (bx - ax) * (cy - ay) - (by - ay) * (cx - ax) > 0:
                    break
                out.pop()
            out.append(i)
        return out

    lower, upper = chain(order), chain(order[::-1])
    return np.array(lower[:-1] + upper[:-1], dtype=int)


def convex_contains(vertices: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Mask of ``points`` (k, 2) in the closed convex polygon with counter-clockwise ``vertices`` (n, 2).

    Only points inside the polygon's bounding box are tested edge by edge.
    """
    a = np.asarray(vertices, dtype=float)
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    lo, hi = a.min(axis=0), a.max(axis=0)
    near = np.flatnonzero(((pts >= lo) & (pts <= hi)).all(axis=1))
    b = np.roll(a, -1, axis=0)
    p = pts[near]
    cross = (b[:, 0] - a[:, 0])[None, :] * (p[:, 1:2] - a[:, 1][None, :]) - \
            (b[:, 1] - a[:, 1])[None, :] * (p[:, 0:1] - a[:, 0][None, :])
    out = np.zeros(len(pts), dtype=bool)
    out[near] = np.all(cross >= 0, axis=1)
    return out
