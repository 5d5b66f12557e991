"""Compiled inner loops of the planner (numba; untrusted, like the planner), each the arithmetic of a numpy
function, tested to give its results (tests/test_compiled.py).  Without numba (or with RAWSAFE_PURE_NUMPY=1)
the numpy functions run.

* ``nearest_and_blocked``: the paper agent's potential map and zeta (``policy.potential_map``,
  ``policy.blocked``) in one pass over grid points and sensed points; the projection gamma_j . z_i is summed
  without the fused multiply-add the BLAS product may use.
* ``body_in_known``: the manoeuvre search's float test (``maneuver.ManeuverSearch._free``), stopping at a pose's
  first sample point outside the known cells.
* ``grid_dijkstra``: the navigation map's cost-to-go (``navigation.NavigationMap._dijkstra``, scipy's Dijkstra
  on the 8-connected grid) on the grid itself, with a binary heap.  The distances are the same doubles:
  with positive weights, any Dijkstra that relaxes with d(u) + w < d(v) ends with d(v) = the least
  d(u) + w over the neighbours u with d(u) < d(v), whatever order it settles equal distances in.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import AVAILABLE, jit

__all__ = ["AVAILABLE", "body_in_known", "grid_dijkstra", "nearest_and_blocked", "warm_up"]


@jit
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


@jit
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


@jit
def grid_dijkstra(cost, cell, source_i, source_j):
    """Distances (m) from the source cell over the 8-connected grid; an edge costs 0.5 (c_u + c_v) cell
    |(di, dj)|, cells of infinite cost are never entered (nor left: their edges cost inf)."""
    nx, ny = cost.shape
    n = nx * ny
    dist = np.full(n, np.inf)
    done = np.zeros(n, dtype=np.bool_)
    heap_d = np.empty(8 * n + 1)
    heap_v = np.empty(8 * n + 1, dtype=np.int64)
    size = 0
    src = source_i * ny + source_j
    dist[src] = 0.0
    heap_d[0], heap_v[0], size = 0.0, src, 1
    diag = math.hypot(1.0, 1.0)
    while size > 0:
        d, u = heap_d[0], heap_v[0]
        size -= 1
        last_d, last_v, k = heap_d[size], heap_v[size], 0      # sift the last entry down from the root
        while True:
            child = 2 * k + 1
            if child >= size:
                break
            if child + 1 < size and heap_d[child + 1] < heap_d[child]:
                child += 1
            if heap_d[child] >= last_d:
                break
            heap_d[k], heap_v[k] = heap_d[child], heap_v[child]
            k = child
        heap_d[k], heap_v[k] = last_d, last_v
        if done[u]:
            continue
        done[u] = True
        ui, uj = u // ny, u % ny
        cu = cost[ui, uj]
        if not cu < math.inf:
            continue
        for di in range(-1, 2):
            for dj in range(-1, 2):
                vi, vj = ui + di, uj + dj
                if (di == 0 and dj == 0) or vi < 0 or vj < 0 or vi >= nx or vj >= ny:
                    continue
                cv = cost[vi, vj]
                v = vi * ny + vj
                if done[v] or not cv < math.inf:
                    continue
                w = 0.5 * (cu + cv) * cell * (diag if di != 0 and dj != 0 else 1.0)
                nd = d + w
                if nd < dist[v]:
                    dist[v] = nd
                    k = size                                      # sift up
                    size += 1
                    while k > 0:
                        parent = (k - 1) // 2
                        if heap_d[parent] <= nd:
                            break
                        heap_d[k], heap_v[k] = heap_d[parent], heap_v[parent]
                        k = parent
                    heap_d[k], heap_v[k] = nd, v
    return dist.reshape(nx, ny)


def warm_up() -> None:
    """Compile (first time after installing, ~2 s) or load from the cache (~0.4 s) every loop above, with the
    argument types the planner passes, so that a timing run does not charge it to its first cycle."""
    if not AVAILABLE:
        return
    nearest_and_blocked(np.ones((3, 2)), np.ones((2, 2)), 0.5)
    body_in_known(np.zeros(1), np.zeros(1), np.ones(1), np.zeros(1), np.zeros((1, 2)), 0.0, 0.0, 0.1,
                  np.ones((2, 2), dtype=bool))
    grid_dijkstra(np.ones((3, 3)), 0.3, 0, 0)
