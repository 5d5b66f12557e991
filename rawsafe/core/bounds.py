"""Stated error bounds: what the sound argument allows between the robot rawsafe reasons about and the real one.

The sound mode replays scans at recorded poses; a real robot knows its pose and ranges only to within some
error, and follows a commanded path only to within some error.  With bounds stated, every certificate holds
for every robot within them (proofs/error_bounds.py):

* **pose** (``pose_m`` e_p, ``pose_rad`` e_th): the true pose at the start of each step is within e_p of the
  recorded position and e_th of the recorded heading.  The rigid motion T taking the recorded pose to the true
  one moves a point y by at most e_p + e_th |y - p| (|R(d) v - v| = 2 |sin(d / 2)| |v| <= |d| |v|), p the
  recorded position.
* **range** (``range_m`` delta): each range is within delta of the true distance along its ray (a "no
  return" means nothing closer than max_range - delta).
* **tracking** (``tracking_m`` e_t): the executed path stays within e_t of the commanded one, as the plant
  executes it from the true pose.

The argument's two changes (rawsafe.core.known_free):

* a scan shows free only what its free sectors, computed from ranges shortened by delta, keep at least
  ``scan_margin`` = e_p + e_th (|offset| + d + e_p) inside them, d the distance from the sensor of the cell's
  farthest corner: the true free region is T(S), and a point x with B(x, scan_margin) inside S has T^-1(x)
  in S (T^-1 moves x at most e_p + e_th |x - p'|, |x - p'| <= |offset| + d + e_p);
* a motion is certified with the body grown by ``motion_margin`` = e_p + e_th (circumradius + L) + e_t, L the
  motion's length: every point of the swept body lies within circumradius + L of the start position, so T
  moves it at most e_p + e_th (circumradius + L), and tracking adds e_t.

Re-localisation: a step may start away from where the last motion ended, by at most ``jump`` (2 e_p +
e_th L + e_t: the estimate within e_p of the truth, the truth within e_p + e_th L + e_t of the dead-reckoned
end; and 2 e_th); a larger jump proves a bound false, and so do poses recorded while nothing is driven that lie
farther apart than ``standstill`` (2 e_p, 2 e_th: all within e_p, e_th of one true pose).  All zero is the
exact robot: exact pose and ranges, a path followed exactly, an instant stop.  Braking (``decel``): every
certified motion leaves its stopping motion, recorded speed^2 / 2 decel along the same line, arc or turn, in
known-free space.
Latency (``latency``): a command takes effect that long after its scan; the last command drives meanwhile,
and is part of what the shield certifies and the log records.

**Odometry** (``odometry``, rawsafe.core.drift.OdometryDrift): scans and motions are placed at odometry poses and
the argument pays only for the drift between a scan and the motion it justifies (a + b s, c + d s over the
odometer travel s between them), not for a map-frame pose error: no scan margin, the body grown by the tracking
bound, and each piece of evidence counted with the drift margin its age allows (rawsafe.core.known_free).
``pose_m`` and ``pose_rad`` then describe the localiser, which the planner uses and the certificate does not.
A step may start away from where the last motion ended by the drift over that motion (plus tracking), and
the poses recorded while nothing is driven lie within a and c of each other.

**Moving obstacles** (``obstacle_speed`` V, rawsafe.core.moving): anything may move, at most V m/s.  Evidence then
ages with time as well as travel, and every certified motion with its braking must end before anything outside
the evidence can reach it: passive safety (the robot is at rest before any contact).  Needs ``decel`` > 0, and
exact poses or odometry (a map-frame pose error is not combined with it).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import InvalidArgument
from .drift import OdometryDrift, _up
from .motion import ArcMotion, LineMotion, Motion, TurnMotion, travel
from .validate import as_scalar, require_type

#: the largest bound accepted (m; rad): beyond it nothing could be certified anyway
MAX_BOUND = 10.0
#: the fields, in the order the log's header writes them
BOUND_FIELDS = ("pose_m", "pose_rad", "range_m", "tracking_m", "decel", "latency")
#: the largest braking deceleration accepted (m/s^2)
MAX_DECEL = 1e3


@dataclass(frozen=True)
class ErrorBounds:
    """Bounds on the pose (m, rad), range (m) and path-tracking (m) errors the sound argument allows, and the
    deceleration ``decel`` (m/s^2; rad/s^2 for a turn on the spot) the robot can always brake with: 0 means
    it stops the instant a motion ends; > 0, every certified motion must leave its stopping motion
    (``stopping_motion``) inside known-free space too, so the robot stays safe if every later cycle fails."""

    pose_m: float = 0.0
    pose_rad: float = 0.0
    range_m: float = 0.0
    tracking_m: float = 0.0
    decel: float = 0.0
    #: s from a scan to the moment the command it justifies takes effect (the shield certifies the last command
    #: driven meanwhile as part of the motion; the log records what was driven)
    latency: float = 0.0
    #: odometry drift (rawsafe.core.drift): the certificate rests on odometry poses, the pose fields describe the
    #: localiser only
    odometry: OdometryDrift | None = None
    #: m/s: the fastest anything in the world may move (0: a static world, rawsafe.core.moving)
    obstacle_speed: float = 0.0

    def __post_init__(self) -> None:
        for name in BOUND_FIELDS:
            object.__setattr__(self, name, as_scalar(getattr(self, name), f"bounds.{name}", low=0.0,
                                                     high=MAX_DECEL if name == "decel" else MAX_BOUND))
        if self.odometry is not None:
            require_type(self.odometry, OdometryDrift, "bounds.odometry")
        speed = as_scalar(self.obstacle_speed, "bounds.obstacle_speed", low=0.0, high=MAX_BOUND)
        object.__setattr__(self, "obstacle_speed", speed)
        if speed > 0 and not self.decel > 0:
            raise InvalidArgument("bounds.obstacle_speed", f"{speed!r} m/s needs braking stated (bounds.decel > 0; "
                                                           "rawsafe run --max-decel A): passive safety is being at "
                                                           "rest before anything moving arrives, and an instant stop "
                                                           "is no such statement")
        if speed > 0 and self.odometry is None and (self.pose_m > 0 or self.pose_rad > 0):
            raise InvalidArgument("bounds.obstacle_speed", "moving obstacles are certified with exact poses or under "
                                                           "odometry bounds (bounds.odometry), not with a map-frame "
                                                           f"pose error ({self.pose_m!r} m, {self.pose_rad!r} rad)")

    @property
    def moving(self) -> bool:
        """Anything may move (obstacle_speed > 0): evidence ages with time (rawsafe.core.moving)."""
        return self.obstacle_speed > 0

    def rest_time(self, speed: float) -> float:
        """s to brake from ``speed`` (m/s; rad/s for a turn) at ``decel``: speed / decel (0 for an instant stop)."""
        return float(_up(speed / self.decel)) if self.decel > 0 else 0.0

    def stopping_motion(self, last: Motion, speed: float) -> Motion | None:
        """Where the robot goes braking from ``speed`` (m/s; rad/s for a turn) at the end of ``last``: the same
        line, arc or turn continued by speed^2 / (2 decel) (constant deceleration a from v covers
        v t - a t^2 / 2, largest at t = v / a: v^2 / 2a); None when braking is not modelled (decel 0)."""
        if not self.decel > 0:
            return None
        d = _up(speed * speed / (2 * self.decel))
        if isinstance(last, LineMotion):
            return LineMotion(last.end, d, last.gear)
        if isinstance(last, TurnMotion):
            return TurnMotion(last.end, d, last.turn)
        return ArcMotion(last.end, d, last.gear, last.steer, last.turning_radius)

    @property
    def exact(self) -> bool:
        """No error allowed: the robot is where the log says, its ranges exact, its path as commanded."""
        return self == EXACT

    def scan_margin(self, sensor_offset_m, distance):
        """How far (m) inside a scan's free sectors a point at up to ``distance`` (m; a number or an array) from
        the sensor must lie: e_p + e_th (``|offset|`` + distance + e_p); 0 under odometry (scans placed exactly)."""
        if self.odometry is not None:
            return 0.0 * distance
        return _up(self.pose_m + self.pose_rad * (sensor_offset_m + distance + self.pose_m))

    def motion_margin(self, circumradius: float, length: float) -> float:
        """How far (m) the body is grown for a motion of ``length`` (m or rad for a turn on the spot, whose
        swept body stays within the circumradius): e_p + e_th (circumradius + length) + e_t; e_t under odometry
        (the drift is paid per piece of evidence, rawsafe.core.drift)."""
        if self.odometry is not None:
            return self.tracking_m
        return _up(self.pose_m + self.pose_rad * (circumradius + length) + self.tracking_m)

    def jump(self, motions: list[Motion], odometer: float | None = None) -> tuple[float, float]:
        """How far (m, rad) a step may start from where ``motions`` ended: re-localised, 2 e_p + e_th L + e_t
        and 2 e_th (L their translational length); under odometry the drift over the odometer's travel meanwhile
        (``odometer`` m, by default their travel) plus tracking, a + b s + e_t and c + d s."""
        if self.odometry is not None:
            s = self.odometry.travel(motions) if odometer is None else max(odometer, self.odometry.travel(motions))
            return _up(self.odometry.jump_m(s) + self.tracking_m), self.odometry.jump_rad(s)
        return _up(2 * self.pose_m + self.pose_rad * travel(motions) + self.tracking_m), 2 * self.pose_rad

    @property
    def standstill(self) -> tuple[float, float]:
        """How far apart (m, rad) any two poses recorded while nothing is driven may be: each within e_p, e_th
        of the one true pose (2 e_p, 2 e_th); under odometry the drift at no travel (a, c)."""
        if self.odometry is not None:
            return self.odometry.jump_m(0.0), self.odometry.jump_rad(0.0)
        return _up(2 * self.pose_m), _up(2 * self.pose_rad)

    def describe(self) -> str:
        """The bounds in words, exactly."""
        stop = f"braking at >= {self.decel!r} m/s^2" if self.decel > 0 else "instant stop"
        if self.latency > 0:
            stop += f", latency <= {self.latency!r} s"
        if self.moving:
            stop += (f", anything moving at <= {self.obstacle_speed!r} m/s (certified: the robot is at rest before "
                     "it can arrive)")
        if self.odometry is not None:
            return (f"{self.odometry.describe()}, range error <= {self.range_m!r} m, path tracking error <= "
                    f"{self.tracking_m!r} m, {stop} (the localiser's pose, within {self.pose_m!r} m and "
                    f"{self.pose_rad!r} rad, is not part of the argument)")
        if self == ErrorBounds(decel=self.decel, latency=self.latency, obstacle_speed=self.obstacle_speed):
            return f"exact pose and ranges, the path followed exactly, {stop}"
        return (f"pose error <= {self.pose_m!r} m and {self.pose_rad!r} rad ({math.degrees(self.pose_rad):.4g} deg), "
                f"range error <= {self.range_m!r} m, path tracking error <= {self.tracking_m!r} m, {stop}")


#: the exact robot (no error allowed): the default everywhere
EXACT = ErrorBounds()

