"""Compiled inner loops of the planner (numba; untrusted, like the planner), each the arithmetic of a numpy
function, tested to give its results (tests/test_compiled.py).  Without numba (or with RAWSAFE_PURE_NUMPY=1)
the numpy functions run.

* ``nearest_and_blocked``: the paper agent's potential map and zeta (``policy.potential_map``,
  ``policy.blocked``) in one pass over grid points and sensed points; the projection gamma_j . z_i is summed
  without the fused multiply-add the BLAS product may use.
* ``body_in_known``: the manoeuvre search's float test (``maneuver.ManeuverSearch._free``), stopping at a pose's
  first sample point outside the known cells.
"""

from __future__ import annotations

import math

import numpy as np

from ..filter._compiled import AVAILABLE, _jit

__all__ = ["AVAILABLE", "body_in_known", "nearest_and_blocked"]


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


@_jit
def body_in_known(x, y, c, s, body, ox, oy, cell, known):
    """Per pose (x, y and cos, sin of its heading): do all body sample points fall in known cells?"""
    n, nx, ny = x.shape[0], known.shape[0], known.shape[1]
    out = np.ones(n, dtype=np.bool_)
    for k in range(n):
        for b in range(body.shape[0]):
            px = x[k] + c[k] * body[b, 0] - s[k] * body[b, 1]
            py = y[k] + s[k] * body[b, 0] + c[k] * body[b, 1]
            i, j = math.floor((px - ox) / cell), math.floor((py - oy) / cell)
            if not (0 <= i < nx and 0 <= j < ny and known[i, j]):
                out[k] = False
                break
    return out
