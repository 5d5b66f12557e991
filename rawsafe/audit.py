"""The monitor as an after-the-fact auditor of a recorded ROS 2 bag (``rawsafe audit BAG``; the ``ros`` extra).

From the bag's ``sensor_msgs/LaserScan`` and ``nav_msgs/Odometry`` messages (read with rosbags), per
odometry step: did the recorded motion stay in space the recorded scans had shown free?

* **Known free**: the sound mode's map (:class:`~rawsafe.core.known_free.KnownFree`, sensor assumption S):
  a disc about the first pose (the "feasible start", ``start_free_radius``), then every scan, added at the
  last odometry pose at or before its stamp (the laser at ``laser_offset`` in the body frame: given, or
  from the bag's /tf_static chain from the odometry's child frame to the scans' frame, else the reference
  point looking along the heading), no return read as ``no_return`` (REP 117's +inf is
  "nothing within range_max": ``free``; the default ``unknown`` reads it as nothing).
* **Steps**: between consecutive odometry poses the robot is taken to have driven at constant curvature
  (what odometry integration assumes): the line or arc from the first pose that ends at the second
  (within ARC_TOLERANCE_M and ARC_TOLERANCE_RAD), or a turn on the spot when the position stays put.  The step
  is certified when its swept body lies in the cells known free from the scans stamped before it started
  (``motion_in_known_free``, exact).  A step that is no such motion (lateral slip, a jump, a turn tighter than
  MIN_TURNING_RADIUS_M about a point that moves) or leaves the known cells is reported uncertified, with the
  reason.  So is every step before which no scan could be used:
  the start disc is an assumption, not evidence, and an audit never passes on it alone.
* **Contradictions**: a return (0 < range <= range_max) that a used scan records inside the assumed start disc
  contradicts the assumption the audit rests on; the report lists each, and is then not certified.
* **Messages**: the scan topic must carry ``sensor_msgs/msg/LaserScan`` and the odometry topic
  ``nav_msgs/msg/Odometry``; another type is refused naming the topic and its type.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from ._extras import require
from .core.footprint import Footprint, Pose
from .core.known_free import KnownFree, SensorAssumption
from .core.motion import ArcMotion, LineMotion, Motion, TurnMotion
from .core.validate import as_scalar
from .errors import InvalidArgument
from .planning.sensing import NoReturn, scan_from_laserscan
from .tolerances import MAX_COORDINATE_M, MIN_TURNING_RADIUS_M

#: a reconstructed constant-curvature step must end this close to the next odometry pose (m, rad)
ARC_TOLERANCE_M = 1e-6
ARC_TOLERANCE_RAD = 1e-6
#: the known-free grid reaches this far (m) beyond the odometry's extent plus the scans' range
EXTENT_PAD_M = 2.0


@dataclass(frozen=True)
class AuditStep:
    """One odometry step: stamps (s), poses (x, y in m, yaw in rad), whether it was certified, and why not."""

    t0: float
    t1: float
    start: tuple[float, float, float]
    end: tuple[float, float, float]
    certified: bool
    reason: str = ""


@dataclass(frozen=True)
class AuditReport:
    """Every step of the bag, the scans used, and what could not be used (with the reason)."""

    bag: str
    steps: list[AuditStep]
    scans_used: int
    skipped: list[str] = field(default_factory=list)
    contradictions: list[str] = field(default_factory=list)
    #: the laser's pose on the body used (x m, y m, yaw rad)
    laser_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def certified(self) -> bool:
        return bool(self.steps) and all(s.certified for s in self.steps) and not self.contradictions

    def summary(self) -> dict:
        bad = [s for s in self.steps if not s.certified]
        return {"bag": self.bag, "steps": len(self.steps), "certified_steps": len(self.steps) - len(bad),
                "scans_used": self.scans_used, "all_certified": self.certified,
                "first_uncertified": asdict(bad[0]) if bad else None, "skipped": self.skipped,
                "contradictions": self.contradictions, "laser_offset": list(self.laser_offset)}


def audit_bag(path: str | Path, footprint: Footprint, *, scan_topic: str = "/scan", odom_topic: str = "/odom",
              no_return: NoReturn | str = NoReturn.UNKNOWN, start_free_radius: float | None = None,
              cell: float = 0.1, assumption: SensorAssumption | None = None,
              laser_offset: tuple[float, float, float] | None = None) -> AuditReport:
    """Audit a ROS 2 bag (module docstring); ``assumption`` defaults to S(20 deg, 5 cm); ``laser_offset`` (x m,
    y m, yaw rad) is the laser's pose in the odometry's child frame (base_link); None: the bag's /tf_static
    chain from that frame to the scans' frame, else the reference point (said in ``skipped``)."""
    require("ros")
    assumption = assumption or SensorAssumption()
    if start_free_radius is not None:
        start_free_radius = as_scalar(start_free_radius, "start_free_radius", low=0.0, high=MAX_COORDINATE_M)
    cell = as_scalar(cell, "cell", low=0.0, low_open=True, high=10.0)
    if laser_offset is not None and len(laser_offset) != 3:
        raise InvalidArgument("laser_offset", f"must be (x, y, yaw), got {laser_offset!r}")
    scans, odom, static, frames = _read(Path(path), scan_topic, odom_topic)
    skipped: list[str] = []
    if laser_offset is None:
        laser_offset = planar_chain(static, *frames)
        if laser_offset is None:
            laser_offset = (0.0, 0.0, 0.0)
            skipped.append(f"laser offset: no static transform from {frames[0]!r} to {frames[1]!r} in /tf_static: the "
                           "laser taken at the reference point (give --laser-offset)")
    ox, oy, oyaw = (as_scalar(v, f"laser_offset[{i}]", low=-100.0, high=100.0) for i, v in enumerate(laser_offset))
    if len(odom) < 2:
        raise InvalidArgument(f"{path}: {odom_topic}", f"needs at least 2 odometry messages, got {len(odom)}")
    if not scans:
        raise InvalidArgument(f"{path}: {scan_topic}", "has no LaserScan message")
    first = scans[0][1]
    rays = first.angle_min + first.angle_increment * np.arange(len(first.ranges))
    full_circle = bool(rays[-1] - rays[0] + first.angle_increment >= 2 * math.pi - 1e-9)
    reach = float(first.range_max) + EXTENT_PAD_M
    xy = np.array([[p.x, p.y] for _, p in odom])
    lo, hi = xy.min(axis=0) - reach, xy.max(axis=0) + reach
    known = KnownFree((lo[0], lo[1], hi[0], hi[1]), cell, assumption)
    centre = odom[0][1].position
    radius = footprint.circumradius + 0.3 if start_free_radius is None else start_free_radius
    known.add_disc(centre, radius)
    contradictions: list[str] = []
    steps: list[AuditStep] = []
    used, k = 0, 0
    for (t0, a), (t1, b) in zip(odom, odom[1:], strict=False):
        while k < len(scans) and scans[k][0] <= t0:      # every scan stamped before this step starts
            ts, msg = scans[k]
            k += 1
            pose = _pose_at(odom, ts)
            if pose is None:
                skipped.append(f"scan at {ts:.3f} s: before the first odometry")
                continue
            try:
                scan = scan_from_laserscan(msg, rays, no_return)
                ranges = np.where(np.isinf(scan.ranges), 0.0, scan.ranges) if scan.no_return == NoReturn.UNKNOWN \
                    else scan.ranges
                laser = pose.to_world(np.array([[ox, oy]]))[0]
                known.add_scan(laser, pose.theta + oyaw, rays, ranges, float(msg.range_max), full_circle)
                used += 1
            except InvalidArgument as exc:
                skipped.append(f"scan at {ts:.3f} s: {exc}")
                continue
            contradictions += _inside_start_disc(ts, laser, pose.theta + oyaw, rays, scan.ranges, float(msg.range_max),
                                                 centre, radius)
        if used == 0:
            steps.append(AuditStep(t0, t1, a.as_tuple(), b.as_tuple(), False,
                                   "no usable scan before it: the assumed start disc alone is not evidence"))
            continue
        motion = motion_between(a, b)
        if isinstance(motion, str):
            steps.append(AuditStep(t0, t1, a.as_tuple(), b.as_tuple(), False, motion))
            continue
        check = known.motion_clear(footprint, [motion])
        steps.append(AuditStep(t0, t1, a.as_tuple(), b.as_tuple(), check.passed, "" if check.passed else check.detail))
    return AuditReport(str(path), steps, used, skipped, contradictions, (ox, oy, oyaw))


def _inside_start_disc(t: float, laser: np.ndarray, heading: float, rays: np.ndarray, ranges: np.ndarray,
                       range_max: float, centre: np.ndarray, radius: float) -> list[str]:
    hit = np.isfinite(ranges) & (ranges > 0) & (ranges <= range_max)
    p = laser + ranges[hit, None] * np.stack([np.cos(heading + rays[hit]), np.sin(heading + rays[hit])], axis=1)
    inside = np.hypot(*(p - centre).T) < radius
    if not inside.any():
        return []
    d = float(np.min(ranges[hit][inside]))
    return [f"scan at {t:.3f} s: {int(inside.sum())} returns inside the assumed start disc (radius {radius:.3g} m; "
            f"the nearest {d:.3g} m from the laser) contradict it: state a smaller --start-free-radius"]


def motion_between(a: Pose, b: Pose) -> Motion | str:
    """The line or constant-curvature arc from ``a`` that ends at ``b``, or why there is none."""
    d = a.to_local(np.array([[b.x, b.y]]))[0]
    turn = math.remainder(b.theta - a.theta, 2 * math.pi)
    chord = float(np.hypot(*d))
    if chord <= ARC_TOLERANCE_M and abs(turn) <= ARC_TOLERANCE_RAD:
        return LineMotion(a, 0.0)
    if chord <= ARC_TOLERANCE_M:                     # a turn on the spot (a differential-drive base)
        return TurnMotion(a, abs(turn), 1 if turn > 0 else -1)
    if abs(turn) <= ARC_TOLERANCE_RAD:
        candidates: list[Motion] = [LineMotion(a, chord, 1), LineMotion(a, chord, -1)]
    else:
        radius = chord / (2 * abs(math.sin(turn / 2)))
        if radius < MIN_TURNING_RADIUS_M:
            return f"turns {turn:.3g} rad within {chord:.3g} m: tighter than {MIN_TURNING_RADIUS_M:g} m, yet not on " \
                   "the spot"
        candidates = [ArcMotion(a, radius * abs(turn), gear, steer, radius) for gear in (1, -1) for steer in (1, -1)]
    for m in candidates:
        e = m.end
        if math.hypot(e.x - b.x, e.y - b.y) <= ARC_TOLERANCE_M and \
                abs(math.remainder(e.theta - b.theta, 2 * math.pi)) <= ARC_TOLERANCE_RAD:
            return m
    off = min(math.hypot(m.end.x - b.x, m.end.y - b.y) for m in candidates)
    return f"not a constant-curvature step (the nearest line or arc ends {off:.3g} m off)"


def _pose_at(odom: list[tuple[float, Pose]], t: float) -> Pose | None:
    """The last odometry pose at or before t."""
    times = [s for s, _ in odom]
    i = int(np.searchsorted(times, t, side="right")) - 1
    return odom[i][1] if i >= 0 else None


def _read(path: Path, scan_topic: str, odom_topic: str):
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    try:
        reader = Reader(path)
        reader.open()
    except Exception as exc:  # rosbags raises its own errors for a missing or malformed bag
        raise InvalidArgument(str(path), f"is not a readable ROS 2 bag ({type(exc).__name__}: {exc})") from None
    try:
        topics = {c.topic: c for c in reader.connections}
        for topic, kind in ((scan_topic, "sensor_msgs/msg/LaserScan"), (odom_topic, "nav_msgs/msg/Odometry")):
            if topic not in topics:
                raise InvalidArgument(f"{path}: {topic}", f"is not a topic of the bag; it has {sorted(topics)}")
            if topics[topic].msgtype != kind:
                raise InvalidArgument(f"{path}: {topic}", f"carries {topics[topic].msgtype}, not {kind}")
        scans, odom, static = [], [], {}
        base = laser = None
        wanted = [topics[scan_topic], topics[odom_topic]]
        tf = topics.get("/tf_static")
        if tf is not None and tf.msgtype == "tf2_msgs/msg/TFMessage":
            wanted.append(tf)
        for conn, _, raw in reader.messages(connections=wanted):
            msg = store.deserialize_cdr(raw, conn.msgtype)
            if conn.topic == "/tf_static":
                for tr in msg.transforms:
                    q, v = tr.transform.rotation, tr.transform.translation
                    static[(tr.header.frame_id, tr.child_frame_id)] = (v.x, v.y, 2 * math.atan2(q.z, q.w))
                continue
            t = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
            if conn.topic == scan_topic:
                scans.append((t, msg))
                laser = laser or msg.header.frame_id
            else:
                q = msg.pose.pose.orientation
                odom.append((t, Pose(msg.pose.pose.position.x, msg.pose.pose.position.y,
                                     2 * math.atan2(q.z, q.w))))
                base = base or msg.child_frame_id
    finally:
        reader.close()
    return sorted(scans, key=lambda s: s[0]), sorted(odom, key=lambda s: s[0]), static, (base, laser)


def planar_chain(static: dict, base: str | None, laser: str | None) -> tuple[float, float, float] | None:
    """The pose (x m, y m, yaw rad) of frame ``laser`` in frame ``base`` from static planar transforms
    {(parent, child): (x, y, yaw)} (either direction), or None when no chain joins them."""
    if base is None or laser is None:
        return None
    if base == laser:
        return (0.0, 0.0, 0.0)
    edges: dict[str, list[tuple[str, tuple[float, float, float]]]] = {}
    for (parent, child), (x, y, yaw) in static.items():
        c, s = math.cos(yaw), math.sin(yaw)
        edges.setdefault(parent, []).append((child, (x, y, yaw)))
        edges.setdefault(child, []).append((parent, (-(c * x + s * y), s * x - c * y, -yaw)))   # the inverse
    seen, queue = {base: (0.0, 0.0, 0.0)}, [base]
    while queue:
        frame = queue.pop(0)
        px, py, pyaw = seen[frame]
        for nxt, (x, y, yaw) in edges.get(frame, []):
            if nxt not in seen:
                c, s = math.cos(pyaw), math.sin(pyaw)
                seen[nxt] = (px + c * x - s * y, py + s * x + c * y, pyaw + yaw)
                queue.append(nxt)
    return seen.get(laser)
