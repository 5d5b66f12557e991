"""Record a run into a ROS 2 bag, then audit it with rawsafe: the monitor as an after-the-fact checker.

A sound-mode episode on the default world is recorded as a robot would record it -- a 360 deg
``sensor_msgs/LaserScan`` at every planning cycle and ``nav_msgs/Odometry`` at every driven segment's end
(rosbags, the ``ros`` extra) -- and ``rawsafe audit`` checks, step by step, that every recorded motion
stayed in the cells those scans showed free.  The auditor knows nothing of the planner: only the bag.

    python3 examples/audit_a_recorded_run.py [BAG_DIR]
"""

import math
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

import numpy as np

from rawsafe import FieldOfView, Footprint, Pose, run_episode
from rawsafe.audit import audit_bag
from rawsafe.core.motion import motion_from_dict
from rawsafe.io import default_scenario_path, load_scenario
from rawsafe.planning import PlannerConfig, RangeSensor


def record(bag: Path) -> int:
    """Drive the default world (360 deg lidar, 0.25 deg rays) and write the bag; returns the steps driven."""
    from rosbags.rosbag2 import Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    T = store.types
    sc = load_scenario(default_scenario_path())
    cfg = replace(PlannerConfig.from_scenario(sc), fov=FieldOfView.from_degrees(half_angle_deg=180.0),
                  sensor_resolution=math.radians(0.25))
    result = run_episode(sc.world, sc.start, sc.goal, cfg)
    lidar = RangeSensor(cfg.fov, cfg.sensor_resolution)
    rays = lidar.ray_angles

    def stamp(t):
        return T["builtin_interfaces/msg/Time"](sec=int(t), nanosec=int(round((t - int(t)) * 1e9)))

    def odometry(t, p: Pose):
        q = T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(p.theta / 2), w=math.cos(p.theta / 2))
        pose = T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](x=p.x, y=p.y, z=0.0), orientation=q)
        v = T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
        return T["nav_msgs/msg/Odometry"](
            header=T["std_msgs/msg/Header"](stamp=stamp(t), frame_id="odom"), child_frame_id="base_link",
            pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
            twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=T["geometry_msgs/msg/Twist"](linear=v, angular=v),
                                                            covariance=np.zeros(36)))

    def laserscan(t, p: Pose):
        return T["sensor_msgs/msg/LaserScan"](
            header=T["std_msgs/msg/Header"](stamp=stamp(t), frame_id="base_link"), angle_min=float(rays[0]),
            angle_max=float(rays[-1]), angle_increment=float(rays[1] - rays[0]), time_increment=0.0, scan_time=0.1,
            range_min=0.05, range_max=cfg.fov.radius, ranges=lidar.ranges(sc.world, p).astype(np.float32),
            intensities=np.zeros(0, np.float32))

    with Writer(bag, version=8) as w:
        odom = w.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=store)
        scan = w.add_connection("/scan", "sensor_msgs/msg/LaserScan", typestore=store)
        t = 0.0
        w.write(odom, 0, store.serialize_cdr(odometry(0.0, sc.start), "nav_msgs/msg/Odometry"))
        for step in result.steps:
            msg = laserscan(t, Pose(*step.pose))
            w.write(scan, int(t * 1e9), store.serialize_cdr(msg, "sensor_msgs/msg/LaserScan"))
            for m in (motion_from_dict(d) for d in step.motions):
                t += max(m.duration, 1e-3)
                w.write(odom, int(t * 1e9), store.serialize_cdr(odometry(t, m.end), "nav_msgs/msg/Odometry"))
    return sum(1 for s in result.steps if s.motions)


def main(bag: Path) -> dict:
    driven = record(bag)
    summary = audit_bag(bag, Footprint.square(1.0), no_return="free").summary()
    return {"cycles driven": driven, **summary}


if __name__ == "__main__":
    where = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp()) / "run"
    s = main(where)
    print(f"recorded {s['cycles driven']} cycles into {where}; audit: {s['certified_steps']}/{s['steps']} odometry "
          f"steps certified by {s['scans_used']} scans; first uncertified: {s['first_uncertified']}")
