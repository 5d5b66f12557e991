"""Another planner certifying its own episode with rawsafe's known-free map, then verifying the log.

    python3 examples/foreign_planner_certified.py

The planner here is not rawsafe's: each cycle it tries a straight metre when it faces the goal, else a
metre of arc towards it, straight on, or a metre of arc away.  What it borrows is the trusted part:
every scan goes into a :class:`rawsafe.KnownFree` map (its own sensor's ray angles and range limit),
and a motion is driven only as far as ``clear_duration`` certifies that the body's swept region stays
in known-free cells.
Every cycle goes to an episode log (:class:`rawsafe.EpisodeLog`) that ``rawsafe verify`` -- here
:func:`rawsafe.verify_episode` -- checks as a whole.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from rawsafe import ArcMotion, EpisodeLog, Footprint, KnownFree, LineMotion, Pose, SensorAssumption, verify_episode
from rawsafe.filter import FieldOfView
from rawsafe.planning.sensing import RangeSensor
from rawsafe.world import Circle, Polygon, World

#: this planner's lidar: 270 deg in 0.4 deg steps (4.2 cm apart at 6 m: S holds), 6 m (simulated here by rawsafe's
#: ray caster, a stand-in for the robot's own sensor driver)
LIDAR = RangeSensor(FieldOfView(radius=6.0, half_angle=math.radians(135.0)), resolution=math.radians(0.4))
RAY_ANGLES, MAX_RANGE = LIDAR.ray_angles, LIDAR.fov.radius


def main(out: str = "foreign-planner-log.jsonl") -> str:
    world = World((0, 0, 20, 12), (Polygon([[8, 6], [10, 6], [10, 11], [8, 11]]), Circle([13.5, 2.5], 1.0)))
    body, start, goal = Footprint.rectangle(0.8, 0.5), Pose(2.0, 5.0, 0.0), np.array([17.0, 4.0])
    known = KnownFree((-2, -2, 22, 14), 0.1, SensorAssumption())
    region = (start.position, 0.6)             # stated: nothing within 0.6 m of the start
    known.add_disc(*region)
    lines: list[bytes] = []
    log = EpisodeLog(lines.append)
    log.header(mode="sound", policy="straight-or-turn", footprint=body, start=start, goal=goal, goal_tolerance=0.5,
               known=known, start_region=region, ray_angles=RAY_ANGLES, max_range=MAX_RANGE)
    pose, status = start, "step-limit"
    for _ in range(60):
        if np.hypot(*(goal - pose.position)) <= 0.5:
            status = "reached"
            break
        ranges = LIDAR.ranges(world, pose)
        known.add_scan(pose.position, pose.theta, RAY_ANGLES, ranges, MAX_RANGE)
        bearing = math.remainder(math.atan2(*(goal - pose.position)[::-1]) - pose.theta, 2 * math.pi)
        toward = 1 if bearing > 0 else -1
        options = ([LineMotion(pose, 1.0)] if abs(bearing) < 0.2 else []) + [
            ArcMotion(pose, 1.0, 1, toward, 2.0), LineMotion(pose, 1.0), ArcMotion(pose, 1.0, 1, -toward, 2.0)]
        driven = []
        for option in options:
            length, kept, check = known.clear_duration(body, [option], t_max=1.0)
            if check.passed and length >= 0.1:
                driven = kept
                break
        log.step(pose, driven, ranges=ranges)
        if not driven:
            status = "stopped-safe"
            break
        end = driven[-1].end
        pose = Pose(end.x, end.y, math.remainder(end.theta, 2 * math.pi))
    log.final(pose, status, "")
    Path(out).write_bytes(b"".join(line + b"\n" for line in lines))
    verdict = verify_episode(lines)
    print(f"{status} after {len(lines) - 2} cycles; log {out}; rawsafe verify: {verdict}")
    return verdict.verdict


if __name__ == "__main__":
    main()
