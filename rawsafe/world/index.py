"""A uniform bucket grid over obstacles' bounding boxes: which obstacles can meet a query box, in O(box area).

The simulation asks three questions of its world every step -- does the body collide (ground truth), where does
each ray first hit (the simulated lidar), how far is the nearest obstacle -- and each involves only the
obstacles near the robot.  A building floor imported from a grid map holds ~10^4 obstacles; scanning all of them
made a step cost seconds.  Here each obstacle is listed in every bucket its bounding box overlaps; a query box
gathers the buckets it overlaps and keeps the obstacles whose boxes really meet it, so the answer is exactly the
obstacles whose bounding boxes meet the box (a superset of those that meet it), whatever their number.
Units: metres.
"""

from __future__ import annotations

import math

import numpy as np

#: bucket side (m): about a robot's size, so a body or a lidar's reach overlaps a few to a few dozen buckets
BUCKET_M = 1.0
#: the grid never has more buckets than this along a side (a huge world gets larger buckets)
MAX_BUCKETS_PER_SIDE = 2048


class BoxIndex:
    """The boxes [lo[k], hi[k]] (each (n, 2), metres) bucketed for :meth:`meeting`."""

    def __init__(self, lo: np.ndarray, hi: np.ndarray) -> None:
        self.lo, self.hi = np.asarray(lo, float).reshape(-1, 2), np.asarray(hi, float).reshape(-1, 2)
        n = len(self.lo)
        self._origin = self.lo.min(axis=0) if n else np.zeros(2)
        extent = (self.hi.max(axis=0) - self._origin) if n else np.ones(2)
        self._cell = max(BUCKET_M, float(extent.max()) / MAX_BUCKETS_PER_SIDE)
        self._shape = np.maximum(np.ceil(extent / self._cell).astype(int), 1)
        i0, i1 = self._cells(self.lo), self._cells(self.hi)
        counts = np.prod(i1 - i0 + 1, axis=1)
        owner = np.repeat(np.arange(n), counts)
        # the k-th entry of owner o runs over its box's buckets row by row
        first = np.repeat(np.cumsum(counts) - counts, counts)
        k = np.arange(len(owner)) - first
        width = np.repeat(i1[:, 1] - i0[:, 1] + 1, counts)
        bx, by = np.repeat(i0[:, 0], counts) + k // width, np.repeat(i0[:, 1], counts) + k % width
        bucket = bx * self._shape[1] + by
        order = np.argsort(bucket, kind="stable")
        self._owners = owner[order]
        self._starts = np.searchsorted(bucket[order], np.arange(int(np.prod(self._shape)) + 1))

    def _cells(self, p: np.ndarray) -> np.ndarray:
        return np.clip(np.floor((p - self._origin) / self._cell).astype(int), 0, self._shape - 1)

    def meeting(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """Indices (sorted) of the boxes that meet the closed box [lo, hi]."""
        lo, hi = np.asarray(lo, float), np.asarray(hi, float)
        if not len(self.lo) or np.any(hi < self._origin) or np.any(lo > self._origin + self._shape * self._cell):
            return np.zeros(0, dtype=int)
        (x0, y0), (x1, y1) = self._cells(lo), self._cells(hi)
        rows = np.arange(x0, x1 + 1) * self._shape[1]
        a, b = self._starts[rows + y0], self._starts[rows + y1 + 1]
        if math.prod(b.shape) == 1:
            found = self._owners[a[0]:b[0]]
        else:
            found = np.concatenate([self._owners[s:e] for s, e in zip(a.tolist(), b.tolist(), strict=True)])
        found = np.unique(found)
        keep = np.all(self.lo[found] <= hi, axis=1) & np.all(self.hi[found] >= lo, axis=1)
        return found[keep]
