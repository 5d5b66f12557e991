"""Writing an episode log (the format of :mod:`rawsafe.core.episode`), for rawsafe's planner or any other.

>>> from rawsafe import Footprint, LineMotion, Pose, verify_episode
>>> records = []
>>> log = EpisodeLog(records.append)
>>> log.header(mode="awgs", policy="straight", footprint=Footprint.square(1.0), start=Pose(0, 0, 0), goal=[5, 0])
>>> log.step(Pose(0, 0, 0), [LineMotion(Pose(0, 0, 0), 1.0)])
>>> log.final(Pose(1, 0, 0), "step-limit", "one step")
>>> [r["record"] for r in records], verify_episode(records).verdict
(['header', 'step', 'final'], 'uncertified')

Each record is sealed (index, previous hash, own hash) and handed to ``sink`` at once, so a log
written line by line verifies up to where a crash cut it.  Untrusted: ``rawsafe verify`` re-derives
everything it certifies from the records.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from ..core.episode import FORMAT, UNITS, VERSION, record_hash
from ..core.footprint import Footprint, Pose
from ..core.known_free import KnownFree
from ..core.motion import Motion, motion_to_dict


class EpisodeLog:
    """Seals records into a hash chain and hands each to ``sink`` (e.g. a line writer)."""

    def __init__(self, sink: Callable[[dict], None]) -> None:
        self.sink, self.prev, self.index = sink, None, 0

    def _seal(self, record: dict) -> None:
        record = {**record, "index": self.index, "prev": self.prev}
        record["hash"] = record_hash(record)
        self.prev, self.index = record["hash"], self.index + 1
        self.sink(record)

    def header(self, *, mode: str, policy: str, footprint: Footprint, start: Pose, goal: Sequence[float],
               known: KnownFree | None = None, start_region: tuple[Sequence[float], float] | None = None,
               ray_angles: Sequence[float] | None = None, max_range: float | None = None,
               full_circle: bool = False) -> None:
        """The header.  Mode "sound" needs the known-free map as it was before the first scan (its grid and
        sensor assumption), the ``start_region`` (centre, radius in m) assumed free, and the sensor's
        ``ray_angles`` (rad about the heading), ``max_range`` (m) and ``full_circle``."""
        rec = {"record": "header", "format": FORMAT, "version": VERSION, "mode": mode, "policy": policy,
               "units": dict(UNITS), "footprint": np.asarray(footprint.vertices, float).tolist(),
               "start": list(start.as_tuple()), "goal": [float(v) for v in goal]}
        if mode == "sound":
            centre, radius = start_region
            rec["assumptions"] = {"start_region": {"centre": [float(v) for v in centre], "radius": float(radius)},
                                  "sensor": {"min_corner_angle": known.assumption.min_corner_angle,
                                             "min_width": known.assumption.min_width}}
            rec["sensor"] = {"ray_angles": [float(a) for a in ray_angles], "max_range": float(max_range),
                             "full_circle": bool(full_circle)}
            rec["known_free_grid"] = {"extent": list(known.extent), "cell": known.cell}
        self._seal(rec)

    def step(self, pose: Pose, motions: Sequence[Motion], *, ranges: Sequence[float] | None = None,
             certificates: Sequence[dict] = (), info: dict | None = None) -> None:
        """One cycle from ``pose``: the executed ``motions`` (none: the robot did not move), the scan's
        ``ranges`` (sound mode; m, inf for nothing within range), the mode's certificates, and ``info``."""
        rec = {"record": "step", "pose": list(pose.as_tuple()), "executed": bool(motions),
               "motions": [motion_to_dict(m) for m in motions], "certificates": list(certificates),
               "info": dict(info or {})}
        if ranges is not None:
            rec["ranges"] = [None if math.isinf(r) else float(r) for r in ranges]
        self._seal(rec)

    def final(self, pose: Pose, status: str, reason: str, info: dict | None = None) -> None:
        """The final record: ``pose`` where the last executed motion ended, the outcome."""
        self._seal({"record": "final", "pose": list(pose.as_tuple()), "status": status, "reason": reason,
                    "info": dict(info or {})})
