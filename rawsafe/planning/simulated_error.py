"""Simulated localisation, range and path-tracking errors: the robot the planner believes in is not the real one.

With a :class:`SimulatedError` the episode keeps two poses: the **true** one, which the world's ground truth
(scans, collisions) uses, and the **believed** one, which the planner plans from and the log records.  Each
cycle the scan is taken at the true pose, its ranges off by up to ``range_m``; the planner's motions, planned
from the believed pose, are executed from the true pose (the rigid motion between the two moves them along),
the path shifted sideways by up to ``tracking_m``; after them the robot re-localises: its new believed pose
is drawn within ``pose_m`` and ``pose_rad`` of the true one.

``worst``: every error at its full size, in the direction that hurts -- the truth displaced toward the nearest
obstacle, ranges read long (an obstacle seems farther than it is), the heading error's sign alternating.
Otherwise uniform within the sizes.

**Odometry drift** (``drift_*``, :meth:`ErrorModel.odometry`): a third pose, the odometry's, which a planner
under odometry bounds plans from and records (the localiser's pose, the believed one, then only places the
goal).  It is the true pose moved by a position error q + r and a heading error phi: |phi| <= Phi = min(c, b) / 2
(a new value each step), q a walk whose steps are at most (b - Phi) times the step's odometer travel, |r| <=
a / 2.  Between any two instants the odometry's relative motion then differs from the true one by at most
Phi |dX| + |dq| + |dr| <= a + b s in translation (|dX| <= s: the odometer counts the tracking shift too) and
2 Phi <= c in heading: inside the model, whatever the draws (tests check every pair).

Errors within the planner's stated bounds (rawsafe.core.bounds) must never collide; beyond them they may, which
is what the bounds are for.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..core.footprint import Pose
from ..core.motion import ArcMotion, LineMotion, Motion, TurnMotion
from ..core.validate import as_scalar
from ..errors import InvalidArgument
from ..world import World, obstacle_distance


@dataclass(frozen=True)
class SimulatedError:
    """Error sizes: ``pose_m`` (m) and ``pose_rad`` (rad) of the believed pose, ``range_m`` (m) of each range,
    ``tracking_m`` (m) of the executed path; ``seed`` of the draws; ``worst`` for worst-case-seeking errors."""

    pose_m: float = 0.0
    pose_rad: float = 0.0
    range_m: float = 0.0
    tracking_m: float = 0.0
    seed: int = 0
    worst: bool = False
    #: odometry drift: a (m), b (m/m), c (rad), d (rad/m), as rawsafe.core.drift.OdometryDrift states them
    drift_m: float = 0.0
    drift_per_m: float = 0.0
    drift_rad: float = 0.0
    drift_rad_per_m: float = 0.0

    def __post_init__(self) -> None:
        for name in ("pose_m", "pose_rad", "range_m", "tracking_m", "drift_m", "drift_per_m", "drift_rad",
                     "drift_rad_per_m"):
            object.__setattr__(self, name, as_scalar(getattr(self, name), f"simulate_error.{name}", low=0.0, high=10.0))
        if isinstance(self.seed, bool) or not isinstance(self.seed, int):
            raise InvalidArgument("simulate_error.seed", f"must be an integer, got {self.seed!r}")

    @classmethod
    def parse(cls, text: str) -> SimulatedError:
        """``"drift=A,B,C_DEG,D_DEG_PER_M pose=E_P,E_THETA_DEG range=M tracking=M seed=K worst"`` (any subset,
        in any order)."""
        out: dict = {}
        for item in text.replace(";", " ").split():
            key, _, value = item.partition("=")
            try:
                if key == "pose":
                    e_p, e_deg = value.split(",")
                    out["pose_m"], out["pose_rad"] = float(e_p), math.radians(float(e_deg))
                elif key == "drift":
                    a, b, c, d = (float(v) for v in value.split(","))
                    out.update(drift_m=a, drift_per_m=b, drift_rad=math.radians(c), drift_rad_per_m=math.radians(d))
                elif key in ("range", "tracking"):
                    out[f"{key}_m"] = float(value)
                elif key == "seed":
                    out["seed"] = int(value)
                elif key == "worst" and not value:
                    out["worst"] = True
                elif key == "latency":
                    raise InvalidArgument("simulate_error", "latency: the planner's robot is at rest while it plans "
                                                            "(it stops at the end of each motion), so a delay changes "
                                                            "nothing it drives; a streaming controller's latency is "
                                                            "the shield's (ErrorBounds(latency=...))")
                else:
                    raise ValueError
            except ValueError:
                raise InvalidArgument("simulate_error", f"{item!r} is not drift=A,B,C_DEG,D_DEG_PER_M, "
                                                        "pose=E_P,E_THETA_DEG, range=M, tracking=M, seed=K or "
                                                        "worst") from None
        return cls(**out)

    @property
    def drifts(self) -> bool:
        return max(self.drift_m, self.drift_per_m, self.drift_rad, self.drift_rad_per_m) > 0

    def describe(self) -> str:
        drift = (f"odometry drift {self.drift_m:g} m + {self.drift_per_m:g} m/m, {math.degrees(self.drift_rad):g} deg "
                 f"+ {math.degrees(self.drift_rad_per_m):g} deg/m, " if self.drifts else "")
        return (f"{'worst-case' if self.worst else 'random'} errors up to {drift}{self.pose_m:g} m / "
                f"{math.degrees(self.pose_rad):g} deg of pose, {self.range_m:g} m of range, {self.tracking_m:g} m "
                f"of tracking (seed {self.seed})")


#: how far the worst-case errors look for the nearest obstacle to err toward (m)
NEAREST_M = 5.0


class ErrorModel:
    """The draws of one episode: :meth:`believed`, :meth:`ranges`, :meth:`executed`."""

    def __init__(self, error: SimulatedError, world: World) -> None:
        self.error, self.world = error, world
        self.rng = np.random.default_rng(error.seed)
        self.calls = 0
        self.walk, self.shift = np.zeros(2), 0.0        # the odometry's position walk q; the last tracking shift

    def _toward_obstacle(self, position: np.ndarray) -> np.ndarray:
        """The unit direction from ``position`` to the nearest obstacle within NEAREST_M (numerical gradient of
        the distance; beyond it, +x)."""
        h = 1e-4
        steps = (np.array([h, 0.0]), np.array([0.0, h]))
        grad = np.array([obstacle_distance(self.world, (position + d)[None], NEAREST_M)[0]
                         - obstacle_distance(self.world, (position - d)[None], NEAREST_M)[0] for d in steps])
        n = float(np.hypot(*grad))
        return -grad / n if n > 0 else np.array([1.0, 0.0])

    def believed(self, true: Pose) -> Pose:
        """The pose the robot believes after re-localising at ``true``: within the pose error of it."""
        e = self.error
        self.calls += 1
        if e.worst:
            away = -self._toward_obstacle(true.position)        # the belief sits away from the obstacle
            offset, turn = e.pose_m * away, e.pose_rad * (1 if self.calls % 2 else -1)
        else:
            angle, r = self.rng.uniform(0, 2 * math.pi), e.pose_m * math.sqrt(self.rng.random())
            offset, turn = r * np.array([math.cos(angle), math.sin(angle)]), self.rng.uniform(-1, 1) * e.pose_rad
        return Pose(true.x + offset[0], true.y + offset[1], math.remainder(true.theta + turn, 2 * math.pi))

    def odometry(self, true: Pose, travelled: float) -> Pose:
        """The odometry pose at ``true`` after ``travelled`` m more of odometer travel (see the module
        docstring): the truth moved by q + r and turned by phi."""
        e = self.error
        cap = min(e.drift_rad, e.drift_per_m) / 2
        step, jitter = (e.drift_per_m - cap) * travelled, e.drift_m / 2
        if e.worst:                         # the odometry believes the robot farther from the obstacle than it is
            away = -self._toward_obstacle(true.position)
            self.walk = self.walk + step * away
            r, phi = jitter * away, cap * (1 if self.calls % 2 else -1)
        else:
            self.walk = self.walk + step * _in_disc(self.rng)
            r, phi = jitter * _in_disc(self.rng), self.rng.uniform(-1, 1) * cap
        self.calls += 1
        q = self.walk + r
        return Pose(true.x + q[0], true.y + q[1], math.remainder(true.theta + phi, 2 * math.pi))

    def ranges(self, ranges: np.ndarray) -> np.ndarray:
        """The ranges as read: off by up to range_m (worst: read long), never negative; no return stays none."""
        rho = np.asarray(ranges, dtype=float)
        noise = np.full(rho.shape, self.error.range_m) if self.error.worst else \
            self.rng.uniform(-1, 1, rho.shape) * self.error.range_m
        return np.where(np.isfinite(rho), np.maximum(rho + noise, 0.0), rho)

    def executed(self, motions: list[Motion], believed: Pose, true: Pose) -> list[Motion]:
        """The motions planned from ``believed`` as the robot at ``true`` drives them (the same lengths, gears,
        turns and radii from the true pose), the whole path shifted sideways by up to tracking_m."""
        out: list[Motion] = []
        shift = self.error.tracking_m * (1.0 if self.error.worst else self.rng.uniform(-1, 1))
        self.shift = abs(shift)
        pose = Pose(true.x - shift * math.sin(true.theta), true.y + shift * math.cos(true.theta), true.theta)
        for m in motions:
            if isinstance(m, LineMotion):
                r: Motion = LineMotion(pose, m.length, m.gear)
            elif isinstance(m, TurnMotion):
                r = TurnMotion(pose, m.angle, m.turn)
            else:
                r = ArcMotion(pose, m.length, m.gear, m.steer, m.turning_radius)
            out.append(r)
            pose = r.end
        return out


def _in_disc(rng: np.random.Generator) -> np.ndarray:
    """A point drawn uniformly from the unit disc."""
    angle, r = rng.uniform(0, 2 * math.pi), math.sqrt(rng.random())
    return r * np.array([math.cos(angle), math.sin(angle)])
