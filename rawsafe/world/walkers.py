"""Moving obstacles for the simulation: people and other robots as discs walking along paths, and the ground truth
that tells a collision while the robot moves from something running into a robot at rest (:class:`Crowd`).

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
    #: steps around a robot standing still instead of walking into it (rawsafe.world.walkers.Crowd)
    yields: bool = False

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
        """Where the walker's centre is (m) at time ``t`` (s), walking undisturbed."""
        return self.along(max(t - self.delay, 0.0) * self.speed)

    def along(self, s: float) -> np.ndarray:
        """Where the walker's centre is (m) after walking ``s`` m of its path (as its mode repeats it)."""
        pts = np.vstack([self.path, self.path[:1]]) if self.mode == "loop" else self.path
        seg = np.hypot(*np.diff(pts, axis=0).T)
        total = float(seg.sum())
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


class Crowd:
    """Walkers as the simulation moves them: each walks its path, and one that ``yields`` steps sideways
    instead of walking into a robot that stands still (a person stepping around it; a walker never yields to
    a robot that moves -- that contact is what passive safety rules out); one that does not yield walks into
    it, then steps around it.  ``contacts`` tells each contact by
    when it begins: while the robot moves, or while it stands still."""

    #: a yielding walker keeps this far (m) from a robot at rest
    CLEARANCE_M = 0.05

    def __init__(self, walkers: Sequence[Walker], bounds: tuple[float, float, float, float]) -> None:
        self.walkers, self.bounds = list(walkers), bounds
        self.travelled = [0.0] * len(self.walkers)
        self.offsets = [np.zeros(2) for _ in self.walkers]
        self.touching = [False] * len(self.walkers)
        self.time = 0.0

    def positions(self) -> np.ndarray:
        return np.array([w.along(s) + o for w, s, o in zip(self.walkers, self.travelled, self.offsets,
                                                          strict=True)]).reshape(-1, 2)

    def world(self, world: World) -> World:
        """``world`` with every walker where it is now."""
        return World(world.bounds, world.obstacles + tuple(Circle(p, w.radius) for w, p in
                                                            zip(self.walkers, self.positions(), strict=True)))

    def advance(self, dt: float, footprint: Footprint, motions: Sequence[Motion], pose: Pose
                ) -> tuple[float, Pose, bool] | None:
        """Move every walker over the next ``dt`` s while the robot drives ``motions`` from ``pose`` (none: it
        stands still) and return the first contact that begins meanwhile -- (time s, the robot's pose, whether it
        was moving) -- or None.  Checked every GROUND_TRUTH_STEP_M of the robot's travel and at least every 20 ms,
        the walkers moving linearly between their positions at the cycle's ends."""
        before = self.positions()
        for k, w in enumerate(self.walkers):
            step = w.speed * max(0.0, min(dt, self.time + dt - w.delay))
            ahead = w.along(self.travelled[k] + step) + self.offsets[k]
            keep = self.CLEARANCE_M if w.yields else 0.0       # one that does not look steps around once it bumps
            if (w.yields or self.touching[k]) and not motions and _touches(footprint, pose, ahead, w.radius + keep):
                heading = ahead - before[k]
                side = np.array([-heading[1], heading[0]])
                side = side / (np.hypot(*side) or 1.0)
                if np.dot(side, before[k] - pose.position) < 0:
                    side = -side                    # step away from the robot
                self.offsets[k] = self.offsets[k] + step * side
            else:
                self.travelled[k] += step
        after = self.positions()
        total = sum(m.length for m in motions)
        n = max(1, math.ceil(total / GROUND_TRUTH_STEP_M), math.ceil(dt / 0.02))
        found = None
        for i in range(n + 1):
            f = i / n
            here = pose if not motions else _pose_along(motions, f * total)
            for k, w in enumerate(self.walkers):
                touch = _touches(footprint, here, before[k] + f * (after[k] - before[k]), w.radius)
                if touch and not self.touching[k] and found is None:
                    found = (self.time + f * dt, here, bool(motions))
                self.touching[k] = touch
        self.time += dt
        return found


def _touches(footprint: Footprint, pose: Pose, centre: np.ndarray, radius: float) -> bool:
    return World((-1e6, -1e6, 1e6, 1e6), (Circle(centre, radius),)).collides(footprint, pose)


def world_at(world: World, walkers: Sequence[Walker], t: float) -> World:
    """The world at time ``t`` (s): its obstacles and every walker where it is then."""
    return World(world.bounds, world.obstacles + tuple(Circle(w.position(t), w.radius) for w in walkers))


def _pose_along(motions: Sequence[Motion], s: float) -> Pose:
    for m in motions:
        if s <= m.length or m is motions[-1]:
            return m.pose_at(min(s, m.length))
        s -= m.length
    raise AssertionError("unreachable")
