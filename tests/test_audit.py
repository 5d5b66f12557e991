"""rawsafe audit: a recorded ROS 2 bag (written here with rosbags) checked step by step against its own scans."""

import math

import numpy as np
import pytest

pytest.importorskip("rosbags")

from rosbags.rosbag2 import Writer  # noqa: E402
from rosbags.typesys import Stores, get_typestore  # noqa: E402

from rawsafe import FieldOfView, Footprint, InvalidArgument, Polygon, Pose, World  # noqa: E402
from rawsafe.audit import audit_bag, motion_between  # noqa: E402
from rawsafe.cli import main  # noqa: E402
from rawsafe.planning import RangeSensor  # noqa: E402

STORE = get_typestore(Stores.ROS2_HUMBLE)
T = STORE.types
WORLD = World((-10, -10, 10, 10), (Polygon([[4.5, -0.5], [4.9, -0.5], [4.9, 4.0], [4.5, 4.0]]),))   # a wall


def _stamp(t):
    return T["builtin_interfaces/msg/Time"](sec=int(t), nanosec=int(round((t - int(t)) * 1e9)))


def _header(t, frame):
    return T["std_msgs/msg/Header"](stamp=_stamp(t), frame_id=frame)


def _odometry(t, pose):
    g = T
    q = g["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(pose.theta / 2), w=math.cos(pose.theta / 2))
    p = g["geometry_msgs/msg/Pose"](position=g["geometry_msgs/msg/Point"](x=pose.x, y=pose.y, z=0.0), orientation=q)
    zero3 = g["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
    return g["nav_msgs/msg/Odometry"](
        header=_header(t, "odom"), child_frame_id="base_link",
        pose=g["geometry_msgs/msg/PoseWithCovariance"](pose=p, covariance=np.zeros(36)),
        twist=g["geometry_msgs/msg/TwistWithCovariance"](
            twist=g["geometry_msgs/msg/Twist"](linear=zero3, angular=zero3), covariance=np.zeros(36)))


def _scan(t, pose, sensor):
    r = sensor.ranges(WORLD, pose)
    rays = sensor.ray_angles
    return T["sensor_msgs/msg/LaserScan"](
        header=_header(t, "base_link"), angle_min=float(rays[0]), angle_max=float(rays[-1]),
        angle_increment=float(rays[1] - rays[0]), time_increment=0.0, scan_time=0.1, range_min=0.05,
        range_max=sensor.fov.radius, ranges=r.astype(np.float32), intensities=np.zeros(0, np.float32))


def _write_bag(path, odometry, scans):
    with Writer(path, version=8) as w:
        c_odom = w.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=STORE)
        c_scan = w.add_connection("/scan", "sensor_msgs/msg/LaserScan", typestore=STORE)
        for t, msg, conn, kind in sorted([(t, m, c_odom, "nav_msgs/msg/Odometry") for t, m in odometry]
                                         + [(t, m, c_scan, "sensor_msgs/msg/LaserScan") for t, m in scans],
                                         key=lambda e: e[0]):
            w.write(conn, int(t * 1e9), STORE.serialize_cdr(msg, kind))


def test_the_audit_certifies_what_the_scans_showed_free_and_names_what_they_did_not(tmp_path):
    sensor = RangeSensor(FieldOfView.from_degrees(radius=6.0, half_angle_deg=180.0), math.radians(0.25))
    start = Pose(0.0, 0.0, 0.0)
    line_end = Pose(2.0, 0.0, 0.0)
    arc = motion_between(line_end, Pose(2.0 + math.sin(0.5) * 2, 2 * (1 - math.cos(0.5)), 0.5))
    poses = [start, line_end, arc.end,                        # a line, an arc: in the scanned free space
             Pose(arc.end.x, arc.end.y, 1.5),                 # on the spot: a turn, in the scanned free space
             Pose(arc.end.x + 0.3, arc.end.y + 0.4, 1.5)]     # sideways: no constant-curvature step
    poses.append(Pose(poses[-1].x + 7 * math.cos(1.5), poses[-1].y + 7 * math.sin(1.5), 1.5))  # past the 6 m range
    odometry = [(float(k), _odometry(float(k), p)) for k, p in enumerate(poses)]
    bag = tmp_path / "run"
    _write_bag(bag, odometry, [(0.0, _scan(0.0, start, sensor))])   # scanned as the first step starts
    fp = Footprint.square(0.6)
    report = audit_bag(bag, fp, no_return="free")
    verdicts = [(s.certified, s.reason.split(":")[0][:24]) for s in report.steps]
    assert [v[0] for v in verdicts] == [True, True, True, False, False]
    assert "not a constant-curvature" in report.steps[3].reason
    assert "unknown cell" in report.steps[4].reason or "edge" in report.steps[4].reason
    assert report.scans_used == 1 and not report.certified
    # read cautiously (+inf says nothing) only the rays that hit the wall show free space: not enough here
    cautious = audit_bag(bag, fp)
    assert not cautious.certified and "unknown cell" in cautious.steps[0].reason
    out = tmp_path / "out"
    assert main(["audit", str(bag), "--robot-radius", "0.3", "--no-return", "free", "--out", str(out)]) == 1
    assert (out / "audit.json").exists()


def test_audit_input_errors(tmp_path):
    with pytest.raises(InvalidArgument, match="not a readable ROS 2 bag"):
        audit_bag(tmp_path / "missing", Footprint.square(0.6))
    bag = tmp_path / "odom_only"
    _write_bag(bag, [(0.0, _odometry(0.0, Pose(0, 0, 0))), (1.0, _odometry(1.0, Pose(1, 0, 0)))], [])
    with pytest.raises(InvalidArgument, match="/scan"):
        audit_bag(bag, Footprint.square(0.6))
    assert main(["audit", str(bag), "--robot-radius", "0.3"]) == 2


def test_an_audit_never_passes_on_the_start_disc_alone_nor_on_a_contradicted_one(tmp_path, capsys):
    coarse = RangeSensor(FieldOfView.from_degrees(radius=6.0, half_angle_deg=180.0), math.radians(1.0))   # 10 cm gaps
    poses = [Pose(0.01 * k, 0.0, 0.0) for k in range(5)]                  # inside the start disc all along
    odometry = [(float(k), _odometry(float(k), p)) for k, p in enumerate(poses)]
    bag = tmp_path / "unusable"
    _write_bag(bag, odometry, [(float(k), _scan(float(k), p, coarse)) for k, p in enumerate(poses)])
    report = audit_bag(bag, Footprint.square(0.6), no_return="free")
    assert report.scans_used == 0 and not report.certified
    assert all("no usable scan" in s.reason for s in report.steps)
    assert main(["audit", str(bag), "--robot-radius", "0.3", "--out", str(tmp_path / "o")]) == 1
    fine = RangeSensor(FieldOfView.from_degrees(radius=6.0, half_angle_deg=180.0), math.radians(0.25))
    near = Pose(3.9, 0.0, 0.0)                                             # 0.6 m from the wall at x = 4.5
    odometry = [(0.0, _odometry(0.0, near)), (1.0, _odometry(1.0, Pose(3.95, 0.0, 0.0)))]
    bag = tmp_path / "contradicted"
    _write_bag(bag, odometry, [(0.0, _scan(0.0, near, fine))])
    report = audit_bag(bag, Footprint.square(0.6), no_return="free", start_free_radius=1.0)
    assert report.contradictions and "inside the assumed start disc" in report.contradictions[0]
    assert not report.certified
    assert audit_bag(bag, Footprint.square(0.6), no_return="free", start_free_radius=0.5).contradictions == []
    capsys.readouterr()
    assert main(["audit", str(bag), "--robot-radius", "0.3", "--start-free-radius", "1.0", "--out",
                 str(tmp_path / "o")]) == 1
    assert "CONTRADICTION" in capsys.readouterr().out


def test_audit_refuses_wrong_topic_types_and_bad_arguments(tmp_path, capsys):
    sensor = RangeSensor(FieldOfView.from_degrees(radius=6.0, half_angle_deg=180.0), math.radians(0.25))
    bag = tmp_path / "run"
    _write_bag(bag, [(0.0, _odometry(0.0, Pose(0, 0, 0))), (1.0, _odometry(1.0, Pose(0.5, 0, 0)))],
               [(0.0, _scan(0.0, Pose(0, 0, 0), sensor))])
    assert main(["audit", str(bag), "--robot-radius", "0.3", "--odom-topic", "/scan"]) == 2
    assert "carries sensor_msgs/msg/LaserScan, not nav_msgs/msg/Odometry" in capsys.readouterr().err
    assert main(["audit", str(bag), "--robot-radius", "0.3", "--scan-topic", "/odom"]) == 2
    assert main(["audit", str(bag), "--robot-radius", "0.3", "--start-free-radius", "-1"]) == 2
    assert "start_free_radius" in capsys.readouterr().err


def test_the_laser_offset_places_the_scans_where_the_laser_was(tmp_path):
    """A scan taken by a laser 0.5 m ahead of the base: read at the base, its free wedge ends 0.5 m short of
    where it does, and the step into that space is refused; with --laser-offset it is certified."""
    sensor = RangeSensor(FieldOfView.from_degrees(radius=6.0, half_angle_deg=180.0), math.radians(0.25))
    base, laser = Pose(0.0, 0.0, 0.0), Pose(0.5, 0.0, 0.0)
    odometry = [(0.0, _odometry(0.0, base)), (1.0, _odometry(1.0, Pose(3.9, 0.0, 0.0)))]    # body front at 4.2
    bag = tmp_path / "offset"
    _write_bag(bag, odometry, [(0.0, _scan(0.0, laser, sensor))])    # the wall at 4.5: 4.0 m from the laser
    fp = Footprint.square(0.6)
    assert not audit_bag(bag, fp, no_return="free", start_free_radius=1.0).certified
    assert audit_bag(bag, fp, no_return="free", start_free_radius=1.0, laser_offset=(0.5, 0.0, 0.0)).certified
    assert main(["audit", str(bag), "--robot-radius", "0.3", "--no-return", "free", "--start-free-radius", "1.0",
                 "--laser-offset", "0.5", "0", "0", "--out", str(tmp_path / "o")]) == 0


def test_the_laser_offset_comes_from_the_bags_static_transforms(tmp_path):
    """base_link -> mount -> laser in /tf_static (0.3 m then 0.2 m ahead): the audit places the laser 0.5 m
    ahead of the base without being told, and says so when the bag has no such chain."""
    sensor = RangeSensor(FieldOfView.from_degrees(radius=6.0, half_angle_deg=180.0), math.radians(0.25))
    base, laser = Pose(0.0, 0.0, 0.0), Pose(0.5, 0.0, 0.0)
    scan = _scan(0.0, laser, sensor)
    scan = T["sensor_msgs/msg/LaserScan"](**{**{k: getattr(scan, k) for k in scan.__dataclass_fields__},
                                            "header": _header(0.0, "laser")})

    def link(parent, child, x):
        return T["geometry_msgs/msg/TransformStamped"](
            header=_header(0.0, parent), child_frame_id=child,
            transform=T["geometry_msgs/msg/Transform"](
                translation=T["geometry_msgs/msg/Vector3"](x=x, y=0.0, z=0.1),
                rotation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)))

    bag = tmp_path / "tf"
    odometry = [(0.0, _odometry(0.0, base)), (1.0, _odometry(1.0, Pose(3.9, 0.0, 0.0)))]
    with Writer(bag, version=8) as w:
        c_tf = w.add_connection("/tf_static", "tf2_msgs/msg/TFMessage", typestore=STORE)
        c_odom = w.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=STORE)
        c_scan = w.add_connection("/scan", "sensor_msgs/msg/LaserScan", typestore=STORE)
        tf = T["tf2_msgs/msg/TFMessage"](transforms=[link("base_link", "mount", 0.3), link("mount", "laser", 0.2)])
        w.write(c_tf, 0, STORE.serialize_cdr(tf, "tf2_msgs/msg/TFMessage"))
        w.write(c_scan, 1, STORE.serialize_cdr(scan, "sensor_msgs/msg/LaserScan"))
        for t, msg in odometry:
            w.write(c_odom, int(t * 1e9) + 2, STORE.serialize_cdr(msg, "nav_msgs/msg/Odometry"))
    report = audit_bag(bag, Footprint.square(0.6), no_return="free", start_free_radius=1.0)
    assert report.laser_offset == pytest.approx((0.5, 0.0, 0.0)) and report.certified
    plain = tmp_path / "no_tf"
    _write_bag(plain, odometry, [(0.0, scan)])                          # frame "laser", and no transform to it
    report = audit_bag(plain, Footprint.square(0.6), no_return="free", start_free_radius=1.0)
    assert report.laser_offset == (0.0, 0.0, 0.0) and not report.certified
    assert any("no static transform from 'base_link' to 'laser'" in s for s in report.skipped)
