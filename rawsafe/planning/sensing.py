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


#: rays closer than this (rad) to angle_min + 2 pi repeat the first ray (IR-SIM's 360 deg lidar has one at +-pi)
REPEATED_RAY_RAD = 1e-9


@dataclass(frozen=True)
class Lidar:
    """A planar lidar as a ``sensor_msgs/LaserScan`` states it, and where it sits on the body.

    ``count`` rays at ``angle_min + k angle_increment`` (rad, sensor frame, k < count), returns between
    ``range_min`` and ``range_max`` (m); ``offset`` (x m, y m, yaw rad) is the sensor's pose in the body frame
    (REP 103: x forward).  A full circle may repeat its first ray at +2 pi (IR-SIM's does at +-pi): that ray is
    left out.  ``trusted_range`` (m): how far the known-free map believes a scan -- a return or no return
    beyond it counts only as "free up to it" -- None for the largest range at which neighbouring rays lie at
    most the sensor assumption's width apart (:meth:`trusted`), capped at ``range_max``.

    Examples
    --------
    >>> lds = Lidar(angle_min=0.0, angle_increment=math.radians(1.0023), count=360, range_min=0.12, range_max=3.5)
    >>> lds.full_circle, round(lds.trusted(0.05), 3)
    (True, 2.858)
    """

    angle_min: float
    angle_increment: float
    count: int
    range_min: float = 0.0
    range_max: float = 5.0
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    trusted_range: float | None = None

    def __post_init__(self) -> None:
        as_scalar(self.angle_min, "lidar.angle_min", low=-4 * math.pi, high=4 * math.pi)
        as_scalar(self.angle_increment, "lidar.angle_increment", low=0.0, low_open=True, high=math.pi)
        if isinstance(self.count, bool) or not isinstance(self.count, int) or not 2 <= self.count <= 2 ** 16:
            raise InvalidArgument("lidar.count", f"must be an integer in 2..65536, got {self.count!r}")
        as_scalar(self.range_max, "lidar.range_max", low=0.0, low_open=True, high=1e3)
        as_scalar(self.range_min, "lidar.range_min", low=0.0, high=self.range_max)
        if not (isinstance(self.offset, (tuple, list)) and len(self.offset) == 3):
            raise InvalidArgument("lidar.offset", f"must be (x, y, yaw), got {self.offset!r}")
        object.__setattr__(self, "offset", tuple(as_scalar(v, f"lidar.offset[{i}]", low=-100.0, high=100.0)
                                                 for i, v in enumerate(self.offset)))
        if self.trusted_range is not None:
            as_scalar(self.trusted_range, "lidar.trusted_range", low=0.0, low_open=True, high=self.range_max)
        if len(self.ray_angles) < 2:
            raise InvalidArgument("lidar.count", "leaves fewer than 2 distinct rays")

    @classmethod
    def from_laserscan(cls, msg: object, offset: tuple[float, float, float] = (0.0, 0.0, 0.0),
                       trusted_range: float | None = None) -> Lidar:
        """The geometry of a ``sensor_msgs/LaserScan`` message (its angle_min, angle_increment, number of ranges,
        range_min, range_max)."""
        try:
            return cls(float(msg.angle_min), float(msg.angle_increment), len(msg.ranges), float(msg.range_min),
                       float(msg.range_max), offset, trusted_range)
        except (AttributeError, TypeError, ValueError) as exc:
            raise InvalidArgument("laserscan", f"needs the fields of sensor_msgs/LaserScan ({exc})") from None

    @classmethod
    def from_fov(cls, fov: FieldOfView, resolution: float) -> Lidar:
        """Rays every ``resolution`` rad across a FOV sector (the planner's default sensor), to its radius."""
        full = fov.full_circle
        n = max(2, int(round(2 * fov.half_angle / resolution)) + (0 if full else 1))
        step = 2 * fov.half_angle / (n if full else n - 1)
        return cls(-fov.half_angle, step, n, 0.0, fov.radius)

    @property
    def ray_angles(self) -> np.ndarray:
        """Bearings of the distinct rays (rad, body frame: the offset's yaw added), increasing."""
        k = np.arange(self.count)
        a = self.angle_min + self.angle_increment * k
        keep = a < self.angle_min + 2 * math.pi - REPEATED_RAY_RAD
        return a[keep] + self.offset[2]

    @property
    def full_circle(self) -> bool:
        """Whether the rays go all the way round (the gap from the last to the first is less than pi)."""
        a = self.ray_angles
        return bool(a[-1] - a[0] + self.angle_increment >= 2 * math.pi - 1e-9)

    @property
    def widest_gap(self) -> float:
        """The widest angle (rad) between neighbouring rays (across the seam, for a full circle)."""
        a = self.ray_angles
        gaps = np.diff(np.append(a, a[0] + 2 * math.pi) if self.full_circle else a)
        return float(gaps.max())

    def trusted(self, min_width: float) -> float:
        """The range (m) the known-free map may believe: ``trusted_range`` if given, else the largest r <=
        range_max with 2 r sin(gap / 2) <= ``min_width`` (m) for the widest gap, shrunk by 1e-9 relative so
        that the map's own check of the gap holds despite rounding."""
        if self.trusted_range is not None:
            return float(self.trusted_range)
        return min(self.range_max, min_width / (2 * math.sin(self.widest_gap / 2))) * (1 - 1e-9)

    def waypoint_fov(self, min_width: float, dr: float = 0.2) -> FieldOfView:
        """The planner's waypoint sector for this lidar: out to the trusted range (rounded down to a multiple of
        ``dr``), all the way round for a full circle (every 2 deg), else across the rays (every 1 deg)."""
        radius = max(dr, math.floor(self.trusted(min_width) / dr + 1e-9) * dr)
        if self.full_circle:
            return FieldOfView.from_degrees(radius, dr, 180.0, 2.0)
        a = self.ray_angles
        return FieldOfView.from_degrees(radius, dr, min(180.0, math.ceil(math.degrees(max(abs(a[0]), abs(a[-1]))))),
                                        1.0)

    def sensor_pose(self, pose: Pose) -> tuple[np.ndarray, float]:
        """The sensor's position (m, world frame) and heading (rad) at the robot's ``pose`` (the offset's yaw is
        in the ray angles, so the heading is the robot's)."""
        return pose.to_world(np.array([self.offset[:2]]))[0], pose.theta


@dataclass(frozen=True)
class RangeSensor:
    """The simulated lidar: rays every ``resolution`` radians across the FOV sector up to ``fov.radius`` metres,
    or the rays of ``lidar`` (any planar lidar's geometry, at its offset on the body) up to its range_max."""

    fov: FieldOfView = FieldOfView()
    resolution: float = math.radians(0.5)
    lidar: Lidar | None = None

    def __post_init__(self) -> None:
        as_scalar(self.resolution, "sensor.resolution", low=0.0, low_open=True, high=math.pi)
        if self.lidar is None:
            object.__setattr__(self, "lidar", Lidar.from_fov(self.fov, self.resolution))

    @property
    def ray_angles(self) -> np.ndarray:
        """Bearings of the rays (rad, robot frame), increasing; a full circle leaves out its repeated ray."""
        return self.lidar.ray_angles

    @property
    def max_range(self) -> float:
        return self.lidar.range_max

    def read(self, world: World, pose: Pose, stamp: float) -> RangeScan:
        """The scan from ``pose`` in ``world``: the simulation knows a miss means nothing within range."""
        return RangeScan(stamp, self.ray_angles, self.ranges(world, pose), NoReturn.FREE)

    def scan(self, world: World, pose: Pose) -> np.ndarray:
        """Visible obstacle points O_t, shape (m, 2), in the robot frame (metres)."""
        return self.points(pose, self.ranges(world, pose))

    def points(self, pose: Pose, t: np.ndarray) -> np.ndarray:
        """The hit points of per-ray ranges ``t`` (from ``ranges``), robot frame, without duplicates."""
        hit = np.isfinite(t)
        origin, heading = self.lidar.sensor_pose(pose)
        angles = heading + self.ray_angles[hit]
        world_pts = origin + t[hit, None] * np.stack([np.cos(angles), np.sin(angles)], axis=1)
        return np.unique(pose.to_local(world_pts), axis=0)

    def ranges(self, world: World, pose: Pose) -> np.ndarray:
        """Distance (m) to the first hit along each ray of ``ray_angles`` from the sensor; inf when none within
        range_max (a hit nearer than range_min reads 0: a return the sensor cannot measure)."""
        origin, heading = self.lidar.sensor_pose(pose)
        angles = heading + self.ray_angles
        d = np.stack([np.cos(angles), np.sin(angles)], axis=1)
        p = origin
        t = np.full(len(angles), np.inf)
        reach = np.full(2, self.lidar.range_max)      # nothing beyond range_max is read: only the obstacles near
        seg = world.wall_segments(p - reach, p + reach)
        if len(seg):
            q, s = seg[:, 0, :], seg[:, 1, :] - seg[:, 0, :]
            denom = d[:, None, 0] * s[None, :, 1] - d[:, None, 1] * s[None, :, 0]
            qp = q[None, :, :] - p
            with np.errstate(divide="ignore", invalid="ignore"):
                tt = (qp[..., 0] * s[None, :, 1] - qp[..., 1] * s[None, :, 0]) / denom
                uu = (qp[..., 0] * d[:, None, 1] - qp[..., 1] * d[:, None, 0]) / denom
            ok = (np.abs(denom) > _PARALLEL) & (tt >= 0) & (uu >= 0) & (uu <= 1)
            t = np.minimum(t, np.where(ok, tt, np.inf).min(axis=1))
        for c in world.circles(p - reach, p + reach):
            pc = p - c.centre
            b = d @ pc
            disc = b * b - (pc @ pc - c.radius**2)
            root = -b - np.sqrt(np.maximum(disc, 0.0))
            t = np.minimum(t, np.where((disc >= 0) & (root >= 0), root, np.inf))
        t = np.where(t <= self.lidar.range_max, t, np.inf)
        return np.where(t < self.lidar.range_min, 0.0, t)
