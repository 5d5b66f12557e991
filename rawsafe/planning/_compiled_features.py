"""The paper agent's potential map and zeta in one compiled pass over grid points and sensed points (numba;
untrusted, like the agent).  The same arithmetic as ``policy.potential_map`` and ``policy.blocked``, except
that the projection gamma_j . z_i is summed without the fused multiply-add the BLAS product may use, and
tested to give the same features (tests/test_policy.py).  Without numba (or with RAWSAFE_PURE_NUMPY=1)
the numpy functions run.
"""

from __future__ import annotations

import math

import numpy as np

from ..filter._compiled import AVAILABLE, _jit

__all__ = ["AVAILABLE", "nearest_and_blocked"]


@_jit
def nearest_and_blocked(grid, points, clearance):
    """(d, zeta): d_j the distance (m) from grid point j to its nearest sensed point, zeta_j whether some
    sensed point lies within ``clearance`` (m) of the segment [0, gamma_j]."""
    n, m = grid.shape[0], points.shape[0]
    d = np.empty(n)
    zeta = np.zeros(n, dtype=np.bool_)
    c2 = clearance * clearance
    for j in range(n):
        gx, gy = grid[j, 0], grid[j, 1]
        g2 = gx * gx + gy * gy
        best = math.inf
        hit = False
        for i in range(m):
            px, py = points[i, 0], points[i, 1]
            ex, ey = gx - px, gy - py
            s = ex * ex + ey * ey
            if s < best:
                best = s
            if not hit:
                t = (px * gx + py * gy) / g2
                if t < 0.0:
                    t = 0.0
                elif t > 1.0:
                    t = 1.0
                dx, dy = px - t * gx, py - t * gy
                hit = dx * dx + dy * dy <= c2
        d[j] = math.sqrt(best)
        zeta[j] = hit
    return d, zeta
