"""A waypoint policy with memory (untrusted): cost-to-go over what the robot has learned.

The :class:`NavigationMap` keeps, on a coarse grid aligned with the known-free map, the cells seen
occupied (scan hits), the cells known free (every fine known-free cell inside) and how often the robot
has been in each.  Its cost-to-go is Dijkstra from the goal over 8-connected cells: known free cells
cost their length, unknown ones UNKNOWN_COST times it (the map is optimistic: unknown space may be
free), cells within the block radius of a hit cost BAND_COST times it (a route passes there only to get
out) and cells a little farther cost more.
:class:`MemoryPolicy` ranks candidate waypoints by cost-to-go there plus the distance from the robot
plus a penalty per earlier visit of that cell, so dead ends, once seen, are left and not re-entered.

Nothing here is trusted: the planner tries the ranked waypoints in order and the monitor certifies
every motion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.known_free import KnownFree
from . import compiled

#: coarse cell (in fine known-free cells per side)
COARSE = 3
#: cost factor of an unknown cell (>= 1: known routes are preferred a little)
UNKNOWN_COST = 1.3
#: cost factor of a cell within the block radius of a hit (routes avoid it; from inside it, it leads out)
BAND_COST = 30.0
#: extra cost per metre of a cell within SOFT_CLEARANCE_M beyond the band around hits
PROXIMITY_COST = 2.0
SOFT_CLEARANCE_M = 0.6
#: metres added to a candidate's score per earlier visit of its cell, and per visit of the cells around it
REVISIT_M = 2.0
#: waypoints tried per cycle come from different bearing buckets of this width (rad)
BEARING_BUCKET_RAD = math.radians(10.0)
#: visits counted for a cell where the robot had to back out
STUCK_VISITS = 5
#: the cost-to-go is computed over the box of start and goal widened by this (m)
WINDOW_MARGIN_M = 15.0


@dataclass(frozen=True)
class Ranking:
    """Candidate indices, best first, and the scores (m) behind them (inf: blocked)."""

    order: np.ndarray
    scores: np.ndarray


class NavigationMap:
    """Hits, known-free cells and visits on a coarse grid; cost-to-go to a goal (metres)."""

    def __init__(self, known: KnownFree, start: np.ndarray, goal: np.ndarray, block_radius: float) -> None:
        from scipy.ndimage import distance_transform_edt  # imported with the map, not in a planning cycle

        self._distance_transform = distance_transform_edt
        self.known, self.cell = known, known.cell * COARSE
        shape = np.array(known.known.shape) // COARSE
        lo = np.floor((np.minimum(start, goal) - WINDOW_MARGIN_M - known.origin) / self.cell).astype(int)
        hi = np.ceil((np.maximum(start, goal) + WINDOW_MARGIN_M - known.origin) / self.cell).astype(int)
        self.lo, self.hi = np.maximum(lo, 0), np.minimum(hi, shape)
        self.origin = known.origin + self.cell * self.lo
        self.shape = tuple(self.hi - self.lo)
        self.hits = np.zeros(self.shape, dtype=bool)
        self.visits = np.zeros(self.shape, dtype=np.int32)
        self.goal = np.asarray(goal, dtype=float)
        self.block_radius = block_radius
        self._ctg: np.ndarray | None = None
        self._graph: tuple | None = None
        self._ctg_hits = -1

    def move_goal(self, goal: np.ndarray) -> None:
        """A new goal (m): the cost-to-go is recomputed when it lies in another coarse cell."""
        goal = np.asarray(goal, dtype=float)
        before, after = self.cells_of(self.goal), self.cells_of(goal)
        if (before[0][0], before[1][0]) != (after[0][0], after[1][0]):
            self._ctg = None
        self.goal = goal

    # ------------------------------------------------------------------ what the robot learns
    def cells_of(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(i, j, inside) coarse indices of world points and whether they fall in the window."""
        idx = np.floor((np.asarray(points, dtype=float).reshape(-1, 2) - self.origin) / self.cell).astype(int)
        inside = (idx >= 0).all(axis=1) & (idx[:, 0] < self.shape[0]) & (idx[:, 1] < self.shape[1])
        return idx[:, 0], idx[:, 1], inside

    def add_hits(self, points: np.ndarray) -> None:
        i, j, inside = self.cells_of(points)
        self.hits[i[inside], j[inside]] = True

    def visit(self, position: np.ndarray) -> None:
        i, j, inside = self.cells_of(position)
        if inside[0]:
            self.visits[i[0], j[0]] += 1

    # ------------------------------------------------------------------ cost-to-go
    def cost_to_go(self) -> np.ndarray:
        """Metres to the goal from every coarse cell (inf where blocked or cut off), recomputed when the hits
        changed."""
        n_hits = int(self.hits.sum())
        if self._ctg is None or n_hits != self._ctg_hits:
            self._ctg, self._ctg_hits = self._dijkstra(), n_hits
        return self._ctg

    def _cell_costs(self) -> np.ndarray:
        fine = self.known.known[self.lo[0] * COARSE:self.hi[0] * COARSE, self.lo[1] * COARSE:self.hi[1] * COARSE]
        fine = fine[:self.shape[0] * COARSE, :self.shape[1] * COARSE]
        known = np.ones(self.shape, dtype=bool)        # every fine cell of a coarse one known
        for di in range(COARSE):
            for dj in range(COARSE):
                known &= fine[di::COARSE, dj::COARSE]
        cost = np.where(known, 1.0, UNKNOWN_COST)
        if self.hits.any():
            dist = self._distance_transform(~self.hits) * self.cell
            cost = cost + PROXIMITY_COST * np.clip(self.block_radius + SOFT_CLEARANCE_M - dist, 0.0, None)
            cost[dist <= self.block_radius] = BAND_COST       # passable at a price: a way out of a tight spot
            cost[self.hits] = np.inf
        return cost

    def _dijkstra(self) -> np.ndarray:
        from scipy.sparse import csr_matrix
        from scipy.sparse.csgraph import dijkstra

        gi, gj, inside = self.cells_of(self.goal)
        if not inside[0]:
            return np.full(self.shape, np.inf)
        if compiled.AVAILABLE:
            return compiled.grid_dijkstra(self._cell_costs(), self.cell, int(gi[0]), int(gj[0]))
        cost = self._cell_costs().ravel()
        rows, cols, length, indices, indptr = self._grid_graph()
        # an edge between two cells costs its length times their mean cost; inf (never relaxed) at a hit cell
        weights = 0.5 * (cost.take(rows) + cost.take(cols)) * self.cell * length
        n = self.shape[0] * self.shape[1]
        graph = csr_matrix((weights, indices, indptr), shape=(n, n))
        return dijkstra(graph, indices=int(gi[0] * self.shape[1] + gj[0])).reshape(self.shape)

    def _grid_graph(self):
        """The 8-connected grid's edges, both ways, in the order of a canonical CSR matrix: (rows, cols,
        length in cells, indices, indptr); built once."""
        if self._graph is None:
            from scipy.sparse import coo_matrix

            nx, ny = self.shape
            ids = np.arange(nx * ny).reshape(nx, ny)
            rows, cols, length = [], [], []
            for di, dj in ((1, 0), (0, 1), (1, 1), (1, -1)):
                i0, i1, j0, j1 = max(0, -di), nx - max(0, di), max(0, -dj), ny - max(0, dj)
                a, b = ids[i0:i1, j0:j1].ravel(), ids[i0 + di:i1 + di, j0 + dj:j1 + dj].ravel()
                rows += [a, b]
                cols += [b, a]
                length.append(np.full(2 * len(a), math.hypot(di, dj)))
            r, c, h = np.concatenate(rows), np.concatenate(cols), np.concatenate(length)
            order = coo_matrix((np.arange(1, len(r) + 1, dtype=float), (r, c)), shape=(nx * ny, nx * ny)).tocsr()
            perm = order.data.astype(int) - 1
            self._graph = (r[perm], c[perm], h[perm], order.indices, order.indptr)
        return self._graph

    def value(self, points: np.ndarray) -> np.ndarray:
        """Cost-to-go at each world point plus its revisit penalty (m; inf outside the window or blocked)."""
        ctg = self.cost_to_go()
        i, j, inside = self.cells_of(points)
        out = np.full(len(i), np.inf)
        ii, jj = i[inside], j[inside]
        out[inside] = ctg[ii, jj] + REVISIT_M * self.visits[ii, jj]
        return out

    def score(self, points: np.ndarray, robot: np.ndarray) -> np.ndarray:
        """:meth:`value` plus the distance from the robot (m): the rank of a waypoint."""
        return self.value(points) + np.hypot(*(np.asarray(points, dtype=float).reshape(-1, 2) - robot).T)

    def mark_stuck(self, position: np.ndarray) -> None:
        """Where no waypoint gave a certified motion: counted as STUCK_VISITS visits."""
        i, j, inside = self.cells_of(position)
        if inside[0]:
            self.visits[i[0], j[0]] += STUCK_VISITS


class MemoryPolicy:
    """Ranks candidate waypoints by :meth:`NavigationMap.score` (lower first), feasible ones first, with only
    the best of each BEARING_BUCKET_RAD of bearing from the robot kept (the waypoints tried differ)."""

    name = "memory"

    def __init__(self, turn_m_per_rad: float = 0.0) -> None:
        #: metres of score per radian between the heading and a waypoint's bearing: under odometry drift every
        #: radian turned (on the spot or along an arc) adds the drift's turn radius to the odometer, travel that
        #: ages all the evidence, so a waypoint straight ahead is cheaper than one the robot must turn to
        self.turn_m_per_rad = float(turn_m_per_rad)

    def rank(self, nav: NavigationMap, candidates_world: np.ndarray, robot: np.ndarray, heading: float,
             feasible: np.ndarray) -> Ranking:
        scores = nav.score(candidates_world, robot)
        rel = candidates_world - robot
        if self.turn_m_per_rad:
            turn = np.abs(np.remainder(np.arctan2(rel[:, 1], rel[:, 0]) - heading + np.pi, 2 * np.pi) - np.pi)
            scores = scores + self.turn_m_per_rad * turn
        bucket = np.floor((np.arctan2(rel[:, 1], rel[:, 0]) - heading) / BEARING_BUCKET_RAD).astype(int)
        order = np.lexsort((scores, ~feasible))            # feasible first, then by score
        order = order[np.isfinite(scores[order])]
        _, first = np.unique(2 * bucket[order] + feasible[order], return_index=True)   # one key per pair
        best = order[np.sort(first)]                        # the best of each (bucket, feasibility), in order
        return Ranking(best, scores)
