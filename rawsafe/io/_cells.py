"""Blocked cells of a boolean grid as rectangles (a ROS map's cells, a mesh cut's cells)."""

from __future__ import annotations

import numpy as np


def rectangles(blocked: np.ndarray) -> list[tuple[int, int, int, int]]:
    """Blocked cells as rectangles (top row, bottom row + 1, first column, last column + 1): the runs of each
    row, merged with the same run of the rows below."""
    out, open_runs = [], {}
    for r in range(blocked.shape[0] + 1):
        line = blocked[r] if r < blocked.shape[0] else np.zeros(blocked.shape[1], bool)
        edges = np.flatnonzero(np.diff(np.r_[0, line.astype(np.int8), 0]))
        runs = set(zip(edges[0::2].tolist(), edges[1::2].tolist(), strict=True))
        for run in list(open_runs):
            if run not in runs:
                out.append((open_runs.pop(run), r, *run))
        for run in runs:
            open_runs.setdefault(run, r)
    return out
