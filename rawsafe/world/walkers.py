"""Moving obstacles for the simulation: people and other robots as discs walking along paths, and the ground truth
that tells a collision while the robot moves from something running into a robot at rest.

A :class:`Walker` is a disc of ``radius`` m that starts at ``path[0]`` and, after ``delay`` s, walks along the
polyline ``path`` at ``speed`` m/s: ``"once"`` (then stands at the end), ``"pace"`` (back and forth) or ``"loop"``
(back to the start along a closing edge).  A person stepping in and standing is a two-point path walked once; a
second robot crossing is a long line.  Untrusted: the simulation's world, not part of any argument.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..core.footprint import Footprint, Pose
from ..core.motion import Motion
from ..core.validate import as_scalar
from ..errors import InvalidArgument
from .ground_truth import GROUND_TRUTH_STEP_M
from .model import Circle, World

MODES = ("once", "pace", "loop")


@dataclass(frozen=True)
class Walker:
    """A disc of ``radius`` (m) walking ``path`` ((k, 2) m) at ``speed`` (m/s) after ``delay`` (s), ``mode`` one
    of MODES."""

    path: np.ndarray
    speed: float
    radius: float = 0.25
    mode: str = "once"
    delay: float = 0.0

    def __post_init__(self) -> None:
        path = np.asarray(self.path, dtype=float)
        if path.ndim != 2 or path.shape[1] != 2 or len(path) < 1 or not np.isfinite(path).all():
            raise InvalidArgument("walker.path", f"must be finite (x, y) points (m), one or more, got {self.path!r}")
        if self.mode not in MODES:
            raise InvalidArgument("walker.mode", f"must be one of {list(MODES)}, got {self.mode!r}")
        object.__setattr__(self, "path", path)
        object.__setattr__(self, "speed", as_scalar(self.speed, "walker.speed", low=0.0, high=100.0))
        object.__setattr__(self, "radius", as_scalar(self.radius, "walker.radius", low=0.0, low_open=True, high=100.0))
        object.__setattr__(self, "delay", as_scalar(self.delay, "walker.delay", low=0.0, high=1e6))

    def position(self, t: float) -> np.ndarray:
        """Where the walker's centre is (m) at time ``t`` (s)."""
        pts = np.vstack([self.path, self.path[:1]]) if self.mode == "loop" else self.path
        seg = np.hypot(*np.diff(pts, axis=0).T)
        total = float(seg.sum())
        s = max(t - self.delay, 0.0) * self.speed
        if total <= 0:
            return pts[0].copy()
        if self.mode == "once":
            s = min(s, total)
        elif self.mode == "loop":
            s = s % total
        else:
            s = s % (2 * total)
            s = s if s <= total else 2 * total - s
        k = min(int(np.searchsorted(np.cumsum(seg), s, side="right")), len(seg) - 1)
        before = float(seg[:k].sum())
        f = 0.0 if seg[k] <= 0 else min(max((s - before) / seg[k], 0.0), 1.0)
        return pts[k] + f * (pts[k + 1] - pts[k])


def world_at(world: World, walkers: Sequence[Walker], t: float) -> World:
    """The world at time ``t`` (s): its obstacles and every walker where it is then."""
    return World(world.bounds, world.obstacles + tuple(Circle(w.position(t), w.radius) for w in walkers))


def walker_collision(world: World, walkers: Sequence[Walker], footprint: Footprint, motions: Sequence[Motion],
                     t0: float, t1: float, pose: Pose) -> tuple[float, Pose] | None:
    """The first (time s, pose) at which the body meets a walker while it drives ``motions`` over [t0, t1] (s)
    at constant speed, checked every GROUND_TRUTH_STEP_M of travel and at least every 20 ms; with no motions, at
    rest at ``pose`` over [t0, t1].  None if it meets none."""
    total = sum(m.length for m in motions)
    n = max(1, math.ceil(total / GROUND_TRUTH_STEP_M), math.ceil((t1 - t0) / 0.02))
    for k in range(n + 1):
        f = k / n
        t = t0 + f * (t1 - t0)
        here = pose if not motions else _pose_along(motions, f * total)
        people = World(world.bounds, tuple(Circle(w.position(t), w.radius) for w in walkers))
        if walkers and people.collides(footprint, here):
            return t, here
    return None


def _pose_along(motions: Sequence[Motion], s: float) -> Pose:
    for m in motions:
        if s <= m.length or m is motions[-1]:
            return m.pose_at(min(s, m.length))
        s -= m.length
    raise AssertionError("unreachable")
