"""The limited-FOV range sensor (paper §III-B): ray casting with occlusion, in the robot frame, and the
contract every sensor's scans meet before the planner uses them.

Decision: the sensor sits at the robot's reference point (the body centre) and
looks along the heading.  Each ray returns its first hit within the FOV radius,
so a point behind a nearer obstacle is never seen.

**The scan contract** (:class:`RangeScan`, checked by :func:`check_scan`): a scan carries a stamp that
increases from scan to scan (a repeated or older stamp is a stale scan), its own ray angles (they must be
the ones the planner was configured with), one range per ray (m, >= 0, not NaN; ``inf``: no return) and
what no return means: :attr:`NoReturn.FREE` (nothing within range, the simulated sensor's meaning) or
:attr:`NoReturn.UNKNOWN` (the ray says nothing; the default, the cautious reading).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from ..core.footprint import Pose
from ..core.validate import as_scalar
from ..errors import InvalidArgument
from ..filter.grid import FieldOfView
from ..world.model import World

#: A ray and a wall this close to parallel (|cross product| of unit ray and edge) do not meet.
_PARALLEL = 1e-15


class NoReturn(StrEnum):
    """What a ray without a return (range ``inf``) says: ``free`` -- nothing within the sensor's range (the
    ray shows its whole length free) -- or ``unknown`` -- nothing (the ray is ignored; the cautious reading)."""

    FREE = "free"
    UNKNOWN = "unknown"


@dataclass(frozen=True)
class RangeScan:
    """One scan as a sensor delivers it: ``stamp`` (increasing from scan to scan), ``angles`` (rad, robot
    frame, increasing), ``ranges`` (m per ray, ``inf`` for no return) and what no return means."""

    stamp: float
    angles: np.ndarray
    ranges: np.ndarray
    no_return: NoReturn = NoReturn.UNKNOWN
    #: (unchecked) anything the sensor wants recorded
    info: dict = field(default_factory=dict)


#: A LaserScan's ray angles may differ from the configured ones by rounding only (rad)
ANGLE_MATCH_RAD = 1e-9


def scan_from_laserscan(msg: object, rays: np.ndarray, no_return: NoReturn | str = NoReturn.UNKNOWN) -> RangeScan:
    """A :class:`RangeScan` from a ``sensor_msgs/LaserScan`` (a ROS message, a ``rosbags`` one, or anything with
    its fields: header.stamp.sec / nanosec, angle_min, angle_increment, range_min, range_max, ranges), read
    as REP 117 defines its values:

    * a range in [range_min, range_max] (m) is a return;
    * ``+inf`` or a finite range above range_max is no return, meaning ``no_return`` (REP 117's +inf is
      "nothing within range_max", i.e. :attr:`NoReturn.FREE`; the default stays the cautious UNKNOWN);
    * ``NaN`` (an erroneous reading) is no return, and a scan with one is never read as FREE (its no_return
      becomes UNKNOWN: a ray that measured nothing shows nothing free);
    * ``-inf`` or a range below range_min (an object closer than the sensor can measure) is a return at
      0 m: a point at the sensor, inside the body, so the planner stops.

    The rays must be the configured ones (``rays``, e.g. ``RangeSensor.ray_angles``), to ANGLE_MATCH_RAD; the
    scan carries the configured angles.  Raises InvalidArgument naming the field otherwise.
    """
    try:
        stamp = float(msg.header.stamp.sec) + 1e-9 * float(msg.header.stamp.nanosec)
        a0, da = float(msg.angle_min), float(msg.angle_increment)
        lo, hi = float(msg.range_min), float(msg.range_max)
        raw = np.asarray(msg.ranges, dtype=float).ravel()
    except (AttributeError, TypeError, ValueError) as exc:
        raise InvalidArgument("laserscan", f"needs the fields of sensor_msgs/LaserScan ({exc})") from None
    rays = np.asarray(rays, dtype=float).ravel()
    angles = a0 + da * np.arange(len(raw))
    if len(raw) != len(rays) or np.abs(angles - rays).max(initial=0.0) > ANGLE_MATCH_RAD:
        raise InvalidArgument("laserscan.angle_min", f"rays {a0:.6g} + k {da:.6g} rad (k < {len(raw)}) are not the "
                                                     f"configured {len(rays)} rays from {rays[0]:.6g} rad every "
                                                     f"{(rays[1] - rays[0]) if len(rays) > 1 else 0:.6g} rad")
    meaning = NoReturn(no_return)
    nan = np.isnan(raw)
    ranges = np.where(nan | (raw > hi), np.inf, raw)
    ranges = np.where(~nan & (raw < lo), 0.0, ranges)
    if nan.any():
        meaning = NoReturn.UNKNOWN
    return RangeScan(stamp, rays, ranges, meaning, {"source": "sensor_msgs/LaserScan", "nan_rays": int(nan.sum()),
                                                     "too_close_rays": int((~nan & (raw < lo)).sum())})


#: A pluggable sensor: called with the pose the planner believes it is at (world frame) and the cycle index.
Sensor = Callable[[Pose, int], RangeScan]


def check_scan(scan: object, angles: np.ndarray, last_stamp: float | None) -> np.ndarray:
    """The ranges (m) of a scan that meets the contract, as the known-free map reads them: ``inf`` where no
    return means free, 0 where it means unknown (a ray of length 0 shows nothing).  Raises InvalidArgument
    naming what is wrong: not a RangeScan, a stamp not after ``last_stamp`` (stale), other ray angles than
    ``angles``, a wrong number of ranges, NaN, negative or -inf ranges."""
    if not isinstance(scan, RangeScan):
        raise InvalidArgument("scan", f"must be a RangeScan, got {type(scan).__name__}")
    stamp = scan.stamp
    if isinstance(stamp, bool) or not isinstance(stamp, (int, float)) or not math.isfinite(stamp):
        raise InvalidArgument("scan.stamp", f"must be a finite number, got {stamp!r}")
    if last_stamp is not None and not stamp > last_stamp:
        raise InvalidArgument("scan.stamp", f"{stamp!r} is not after the last scan's {last_stamp!r} (a stale scan)")
    try:
        got = np.asarray(scan.angles, dtype=float).ravel()
        ranges = np.asarray(scan.ranges, dtype=float).ravel()
    except (TypeError, ValueError):
        raise InvalidArgument("scan", "angles and ranges must be arrays of numbers") from None
    if got.shape != angles.shape or not np.array_equal(got, angles):
        raise InvalidArgument("scan.angles", f"must be the configured {len(angles)} ray angles, got {len(got)} "
                                             "other ones")
    if ranges.shape != angles.shape:
        raise InvalidArgument("scan.ranges", f"must hold one range per ray ({len(angles)}), got {ranges.size}")
    if np.isnan(ranges).any() or (ranges < 0).any():
        bad = int(np.flatnonzero(np.isnan(ranges) | (ranges < 0))[0])
        raise InvalidArgument(f"scan.ranges[{bad}]", f"must be >= 0 m or inf (no return), got {ranges[bad]!r}")
    try:
        meaning = NoReturn(scan.no_return)
    except ValueError:
        raise InvalidArgument("scan.no_return", f"must be one of {[m.value for m in NoReturn]}, "
                                                f"got {scan.no_return!r}") from None
    return ranges if meaning == NoReturn.FREE else np.where(np.isinf(ranges), 0.0, ranges)


@dataclass(frozen=True)
class RangeSensor:
    """Rays every ``resolution`` radians across the FOV sector, up to ``fov.radius`` metres."""

    fov: FieldOfView = FieldOfView()
    resolution: float = math.radians(0.5)

    def __post_init__(self) -> None:
        as_scalar(self.resolution, "sensor.resolution", low=0.0, low_open=True, high=math.pi)

    @property
    def ray_angles(self) -> np.ndarray:
        """Bearings of the rays (rad, robot frame), increasing; a full circle leaves out +pi (= -pi)."""
        full = self.fov.full_circle
        n = max(2, int(round(2 * self.fov.half_angle / self.resolution)) + (0 if full else 1))
        return np.linspace(-self.fov.half_angle, self.fov.half_angle, n, endpoint=not full)

    def read(self, world: World, pose: Pose, stamp: float) -> RangeScan:
        """The scan from ``pose`` in ``world``: the simulation knows a miss means nothing within range."""
        return RangeScan(stamp, self.ray_angles, self.ranges(world, pose), NoReturn.FREE)

    def scan(self, world: World, pose: Pose) -> np.ndarray:
        """Visible obstacle points O_t, shape (m, 2), in the robot frame (metres)."""
        return self.points(pose, self.ranges(world, pose))

    def points(self, pose: Pose, t: np.ndarray) -> np.ndarray:
        """The hit points of per-ray ranges ``t`` (from ``ranges``), robot frame, without duplicates."""
        hit = np.isfinite(t)
        angles = pose.theta + self.ray_angles[hit]
        world_pts = pose.position + t[hit, None] * np.stack([np.cos(angles), np.sin(angles)], axis=1)
        return np.unique(pose.to_local(world_pts), axis=0)

    def ranges(self, world: World, pose: Pose) -> np.ndarray:
        """Distance (m) to the first hit along each ray of ``ray_angles``; inf when none within the radius."""
        angles = pose.theta + self.ray_angles
        d = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        p = pose.position
        t = np.full(len(angles), np.inf)
        seg = world.wall_segments()
        if len(seg):
            q, s = seg[:, 0, :], seg[:, 1, :] - seg[:, 0, :]
            denom = d[:, None, 0] * s[None, :, 1] - d[:, None, 1] * s[None, :, 0]
            qp = q[None, :, :] - p
            with np.errstate(divide="ignore", invalid="ignore"):
                tt = (qp[..., 0] * s[None, :, 1] - qp[..., 1] * s[None, :, 0]) / denom
                uu = (qp[..., 0] * d[:, None, 1] - qp[..., 1] * d[:, None, 0]) / denom
            ok = (np.abs(denom) > _PARALLEL) & (tt >= 0) & (uu >= 0) & (uu <= 1)
            t = np.minimum(t, np.where(ok, tt, np.inf).min(axis=1))
        for c in world.circles():
            pc = p - c.centre
            b = d @ pc
            disc = b * b - (pc @ pc - c.radius**2)
            root = -b - np.sqrt(np.maximum(disc, 0.0))
            t = np.minimum(t, np.where((disc >= 0) & (root >= 0), root, np.inf))
        return np.where(t <= self.fov.radius, t, np.inf)
