"""Simulated localisation, range and path-tracking errors: the robot the planner believes in is not the real one.

With a :class:`SimulatedError` the episode keeps two poses: the **true** one, which the world's ground truth
(scans, collisions) uses, and the **believed** one, which the planner plans from and the log records.  Each
cycle the scan is taken at the true pose, its ranges off by up to ``range_m``; the planner's motions, planned
from the believed pose, are executed from the true pose (the rigid motion between the two moves them along),
the path shifted sideways by up to ``tracking_m``; after them the robot re-localises: its new believed pose
is drawn within ``pose_m`` and ``pose_rad`` of the true one.

``worst``: every error at its full size, in the direction that hurts -- the truth displaced toward the nearest
obstacle, ranges read long (an obstacle seems farther than it is), the heading error's sign alternating.
Otherwise uniform within the sizes.  Errors within the planner's stated bounds (rawsafe.core.bounds) must
never collide; beyond them they may, which is what the bounds are for.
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

    def __post_init__(self) -> None:
        for name in ("pose_m", "pose_rad", "range_m", "tracking_m"):
            object.__setattr__(self, name, as_scalar(getattr(self, name), f"simulate_error.{name}", low=0.0, high=10.0))
        if isinstance(self.seed, bool) or not isinstance(self.seed, int):
            raise InvalidArgument("simulate_error.seed", f"must be an integer, got {self.seed!r}")

    @classmethod
    def parse(cls, text: str) -> SimulatedError:
        """``"pose=E_P,E_THETA_DEG range=M tracking=M seed=K worst"`` (any subset, in any order)."""
        out: dict = {}
        for item in text.replace(";", " ").split():
            key, _, value = item.partition("=")
            try:
                if key == "pose":
                    e_p, e_deg = value.split(",")
                    out["pose_m"], out["pose_rad"] = float(e_p), math.radians(float(e_deg))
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
                raise InvalidArgument("simulate_error", f"{item!r} is not pose=E_P,E_THETA_DEG, range=M, "
                                                        "tracking=M, seed=K or worst") from None
        return cls(**out)

    def describe(self) -> str:
        return (f"{'worst-case' if self.worst else 'random'} errors up to {self.pose_m:g} m / "
                f"{math.degrees(self.pose_rad):g} deg of pose, {self.range_m:g} m of range, {self.tracking_m:g} m "
                f"of tracking (seed {self.seed})")


class ErrorModel:
    """The draws of one episode: :meth:`believed`, :meth:`ranges`, :meth:`executed`."""

    def __init__(self, error: SimulatedError, world: World) -> None:
        self.error, self.world = error, world
        self.rng = np.random.default_rng(error.seed)
        self.calls = 0

    def _toward_obstacle(self, position: np.ndarray) -> np.ndarray:
        """The unit direction from ``position`` to the nearest obstacle (numerical gradient of the distance)."""
        h = 1e-4
        grad = np.array([obstacle_distance(self.world, (position + d)[None])[0]
                         - obstacle_distance(self.world, (position - d)[None])[0] for d in (np.array([h, 0.0]),
                                                                                             np.array([0.0, h]))])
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
