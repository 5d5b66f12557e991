"""A lower bound on the length of any collision-free path: a visibility graph among inflated obstacles.

Any pose whose body is free keeps the body's inscribed disc (radius r_in about the
reference point) free, so the reference point stays out of every obstacle grown by
r_in.  Growing by an inscribed regular polygon of that disc instead (a smaller
obstacle, hence a larger free region) and forgetting the heading and the turning
radius only relaxes the problem further.  The shortest reference-point path in the
relaxed region, a polygonal domain, runs through obstacle vertices (visibility
graph), so its length is a lower bound on the optimum.  Units: metres.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from ..core.geometry import convex_hull_indices
from ..world.model import Circle, Polygon, World

#: Sides of the polygons inscribed in discs (the growth disc, circle obstacles).
DISC_SIDES = 16
#: A segment may graze a piece by this much (m) and still count as free: lengthens nothing.
_GRAZE = 1e-9


class VisibilityGraph:
    """Shortest reference-point path among the obstacles of ``world`` grown by ``radius`` (m)."""

    def __init__(self, world: World, radius: float) -> None:
        self.pieces = inflated_pieces(world, radius)
        normals, offsets = [], []
        width = max(len(p) for p in self.pieces)
        for p in self.pieces:
            edge = np.roll(p, -1, axis=0) - p
            n = np.stack([edge[:, 1], -edge[:, 0]], 1) / np.hypot(*edge.T)[:, None]  # outward for CCW
            c = np.sum(n * p, axis=1)
            pad = width - len(p)
            normals.append(np.vstack([n, np.zeros((pad, 2))]))
            offsets.append(np.concatenate([c, np.ones(pad)]))
        self._n, self._c = np.array(normals), np.array(offsets)
        nodes = np.vstack(self.pieces)
        self.nodes = nodes[~self._inside(nodes)]
        m = len(self.nodes)
        i, j = np.triu_indices(m, 1)
        ok = self._free(self.nodes[i], self.nodes[j])
        w = np.hypot(*(self.nodes[i[ok]] - self.nodes[j[ok]]).T)
        self._graph = csr_matrix((np.concatenate([w, w]), (np.concatenate([i[ok], j[ok]]),
                                                           np.concatenate([j[ok], i[ok]]))), shape=(m, m))

    def shortest(self, a: np.ndarray, b: np.ndarray) -> float:
        """Length of the shortest relaxed path from point ``a`` to point ``b`` (inf when none exists)."""
        a, b = np.asarray(a, float).reshape(2), np.asarray(b, float).reshape(2)
        if self._inside(np.array([a, b])).any():
            return math.inf
        if self._free(a[None], b[None])[0]:
            return float(math.hypot(*(a - b)))
        from_a = self._free(np.broadcast_to(a, self.nodes.shape), self.nodes)
        to_b = self._free(np.broadcast_to(b, self.nodes.shape), self.nodes)
        if not from_a.any() or not to_b.any():
            return math.inf
        src = np.flatnonzero(from_a)
        legs = np.hypot(*(self.nodes[src] - a).T)
        dist = dijkstra(self._graph, indices=src)
        d_a = np.min(dist + legs[:, None], axis=0)
        tail = np.hypot(*(self.nodes - b).T)
        return float(np.min(np.where(to_b, d_a + tail, math.inf)))

    def _inside(self, pts: np.ndarray) -> np.ndarray:
        s = np.einsum("pkd,nd->npk", self._n, pts) - self._c[None]
        return np.any(np.all(s < -_GRAZE, axis=2), axis=1)

    def _free(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Segments a[i]-b[i] that meet no piece's interior (Cyrus–Beck clipping against each piece)."""
        free = np.ones(len(a), dtype=bool)
        lo_box, hi_box = np.minimum(a, b), np.maximum(a, b)
        length = np.hypot(*(b - a).T)
        for p, n, c in zip(self.pieces, self._n, self._c, strict=True):
            near = np.flatnonzero(free & np.all(lo_box <= p.max(0), 1) & np.all(hi_box >= p.min(0), 1))
            if not len(near):
                continue
            A, D = a[near], b[near] - a[near]
            alpha = A @ n.T - c  # < 0: inside the half-plane at t = 0
            beta = D @ n.T
            beta[np.abs(beta) <= _GRAZE * length[near, None]] = 0.0  # along an edge: rounding decides nothing
            with np.errstate(divide="ignore", invalid="ignore"):
                t = -alpha / beta
            lo = np.max(np.where(beta < 0, t, 0.0), axis=1).clip(min=0.0)
            hi = np.min(np.where(beta > 0, t, 1.0), axis=1).clip(max=1.0)
            parallel_out = np.any((beta == 0) & (alpha >= -_GRAZE), axis=1)
            free[near[(~parallel_out) & ((hi - lo) * length[near] > _GRAZE)]] = False
        return free


def inflated_pieces(world: World, radius: float) -> list[np.ndarray]:
    """Convex CCW polygons whose union lies inside the obstacles (and the outside of the bounds) grown by radius."""
    disc = _regular(DISC_SIDES, radius)
    pieces = []
    for o in world.obstacles:
        if isinstance(o, Circle):
            pieces.append(o.centre + _regular(max(DISC_SIDES, 24), o.radius + radius))
        elif isinstance(o, Polygon):
            pieces += [hull((tri[:, None, :] + disc[None]).reshape(-1, 2)) for tri in _triangulate(o.vertices)]
    x0, y0, x1, y1 = world.bounds
    big = 2 * max(x1 - x0, y1 - y0)
    for wall in ([[x0 - big, y0 - big], [x1 + big, y0 - big], [x1 + big, y0], [x0 - big, y0]],
                 [[x0 - big, y1], [x1 + big, y1], [x1 + big, y1 + big], [x0 - big, y1 + big]],
                 [[x0 - big, y0], [x0, y0], [x0, y1], [x0 - big, y1]],
                 [[x1, y0], [x1 + big, y0], [x1 + big, y1], [x1, y1]]):
        pieces.append(hull((np.array(wall, float)[:, None, :] + disc[None]).reshape(-1, 2)))
    return pieces


def _regular(sides: int, radius: float) -> np.ndarray:
    a = 2 * np.pi * np.arange(sides) / sides
    return radius * np.stack([np.cos(a), np.sin(a)], 1)


def hull(pts: np.ndarray) -> np.ndarray:
    """Convex hull vertices, counter-clockwise, of ``pts`` rounded to 1e-12 m (so near-collinear
    rounding noise does not add vertices)."""
    p = np.round(np.asarray(pts, dtype=float), 12)
    return p[convex_hull_indices(p)]


def _triangulate(v: np.ndarray) -> list[np.ndarray]:
    """Ear clipping of a simple counter-clockwise polygon."""
    idx = list(range(len(v)))
    tris = []

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    while len(idx) > 3:
        for k in range(len(idx)):
            i, j, n = idx[k - 1], idx[k], idx[(k + 1) % len(idx)]
            a, b, c = v[i], v[j], v[n]
            if cross(a, b, c) <= 0:
                continue
            if any(cross(a, b, v[m]) >= 0 and cross(b, c, v[m]) >= 0 and cross(c, a, v[m]) >= 0
                   for m in idx if m not in (i, j, n)):
                continue
            tris.append(np.array([a, b, c]))
            idx.pop(k)
            break
        else:
            raise ValueError("polygon could not be triangulated (not simple?)")
    tris.append(v[idx])
    return tris
