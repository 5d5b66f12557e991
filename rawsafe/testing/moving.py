"""Shielded episodes among people and other robots (``rawsafe fuzz --property moving``).

A go-to-goal controller (turn toward the goal, drive when facing it) proposes commands, the
:class:`~rawsafe.Shield` filters them, and the simulation moves the robot by what the shield let through and
the :class:`~rawsafe.world.walkers.Walker` discs along their paths (:class:`~rawsafe.world.walkers.Crowd`).  The
ground truth samples every cycle in time: a contact that begins while the shield's command moves the robot is a
collision **while moving** (what passive safety rules out); one that begins while it stands still is a walker
running into it (reported, not a violation; the walker walks on through).  The simulated robot stops within the
cycle the shield says stop (a kinematic plant: the braking every command is certified with is not simulated).
Untrusted glue.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..core.bounds import ErrorBounds
from ..core.episode import verify_episode
from ..core.footprint import Footprint, Pose
from ..planning.sensing import Lidar, RangeSensor
from ..shield import Shield
from ..world.model import World
from ..world.walkers import Crowd, Walker

#: the robot of the campaign: a 0.4 x 0.3 m body, a 360 deg / 0.5 deg lidar to 4 m
BODY = Footprint.rectangle(0.4, 0.3, 0.2)
LIDAR = Lidar(angle_min=-math.pi, angle_increment=math.radians(0.5), count=720, range_max=4.0)


@dataclass
class MovingOutcome:
    """How a shielded episode among walkers ended: ``status`` ("reached", "step-limit", "stopped-safe" or
    "collided"), ``moving_collision`` / ``rest_collision`` (time s and pose of the first contact while the robot
    moved / stood still, or None), ``steps``, ``time`` (s), the log's verdict, and the shield's decisions by kind."""

    status: str
    moving_collision: tuple[float, Pose] | None
    rest_collision: tuple[float, Pose] | None
    steps: int
    time: float | None
    verdict: str
    actions: dict = field(default_factory=dict)
    lines: list = field(default_factory=list, repr=False)


def go_to_goal(pose: Pose, goal: np.ndarray, v_max: float, w_max: float = 1.5) -> tuple[float, float]:
    """(v m/s, w rad/s) toward ``goal``: turn by twice the bearing error (clipped), drive v_max cos(error)."""
    err = math.remainder(math.atan2(goal[1] - pose.y, goal[0] - pose.x) - pose.theta, 2 * math.pi)
    return v_max * max(math.cos(err), 0.0), max(-w_max, min(w_max, 2.0 * err))


def shield_episode(world: World, walkers: Sequence[Walker], start: Pose, goal: Sequence[float],
                   bounds: ErrorBounds, *, footprint: Footprint = BODY, lidar: Lidar = LIDAR, dt: float = 0.1,
                   v_max: float = 0.5, max_time: float = 60.0, goal_tolerance: float = 0.3,
                   on_change: str = "stop") -> MovingOutcome:
    """One shielded episode (module docstring), to the goal, ``max_time`` s, or a shield that stopped for good;
    the shield's log verified at the end."""
    goal = np.asarray(goal, dtype=float)
    lines: list[bytes] = []
    shield = Shield(footprint, lidar, start, no_return="free", bounds=bounds, goal=list(goal),
                    goal_tolerance=goal_tolerance, log=lines.append, on_change=on_change,
                    extent=(world.bounds[0] - 1, world.bounds[1] - 1, world.bounds[2] + 1, world.bounds[3] + 1))
    sensor, crowd = RangeSensor(lidar=lidar), Crowd(walkers, world.bounds)
    pose, status, moving, resting, actions, steps = start, "step-limit", None, None, {}, 0
    while crowd.time < max_time - 1e-9:
        if math.hypot(goal[0] - pose.x, goal[1] - pose.y) <= goal_tolerance:
            status = "reached"
            break
        shield.add_scan(sensor.ranges(crowd.world(world), pose), pose)
        d = shield.filter(*go_to_goal(pose, goal, v_max), dt, pose)
        actions[d.action] = actions.get(d.action, 0) + 1
        contact = crowd.advance(dt, footprint, list(d.motions), pose)
        if contact is not None and contact[2] and moving is None:
            moving = contact[:2]
        elif contact is not None and not contact[2] and resting is None:
            resting = contact[:2]
        if d.motions:
            end = d.motions[-1].end
            pose = Pose(end.x, end.y, math.remainder(end.theta, 2 * math.pi))
        steps += 1
        if shield.status.world_changed or shield.status.lost:
            status = "stopped-safe"
            break
    # a contact while moving contradicts the certificate; a walker running into a robot at rest does not
    shield.close("collided" if moving is not None else status)
    return MovingOutcome(status, moving, resting, steps, crowd.time, verify_episode(lines).verdict, actions, lines)


#: the campaign's stated obstacle speed (m/s) and braking (m/s^2)
CAMPAIGN_SPEED, CAMPAIGN_DECEL = 1.5, 1.0


def moving_scenes():
    """Hypothesis strategy: scene documents of a room (8-14 m long, 4-9 m wide, walls at its bounds), 0-3
    pillars off the start-goal line, 1-4 walkers (discs 0.15-0.3 m) crossing, pacing, walking toward the
    robot or along it at up to CAMPAIGN_SPEED, each yielding to a robot at rest or not, and ``faster``: walkers
    up to twice that (beyond the stated bound: reported, not a violation).  The goal is reachable: nothing
    stands on the line for good."""
    from hypothesis import strategies as st

    @st.composite
    def scene(draw):
        length, width = draw(st.floats(8.0, 14.0)), draw(st.floats(4.0, 9.0))
        faster = draw(st.booleans())
        top = 2 * CAMPAIGN_SPEED if faster else CAMPAIGN_SPEED
        pillars = []
        for _ in range(draw(st.integers(0, 3))):
            x, side = draw(st.floats(2.0, length - 2.0)), draw(st.sampled_from([-1, 1]))
            y = side * draw(st.floats(1.2, max(1.3, width / 2 - 0.6)))
            pillars.append([x, y, draw(st.floats(0.2, 0.5))])
        walkers = []
        for _ in range(draw(st.integers(1, 4))):
            kind = draw(st.sampled_from(["crossing", "pacing", "toward", "along"]))
            x = draw(st.floats(1.5, length - 1.0))
            half = width / 2 - 0.4
            if kind == "crossing":
                path = [[x, -half], [x + draw(st.floats(-2.0, 2.0)), half]]
            elif kind == "pacing":
                y0, dx, y1 = draw(st.floats(-half, half)), draw(st.floats(-2.0, 2.0)), draw(st.floats(-half, half))
                path = [[x, y0], [x + dx, y1]]
            elif kind == "toward":
                path = [[length - 0.5, draw(st.floats(-0.5, 0.5))], [0.0, draw(st.floats(-half, half))]]
            else:
                path = [[x, draw(st.floats(-half, half))], [length - 0.5, draw(st.floats(-half, half))]]
            walkers.append({"path": path, "speed": draw(st.floats(0.2, top)), "radius": draw(st.floats(0.15, 0.3)),
                            "mode": "once" if kind in ("crossing", "toward") else "pace",
                            "delay": draw(st.floats(0.0, 4.0)), "yields": draw(st.booleans())})
        return {"length": length, "width": width, "pillars": pillars, "walkers": walkers, "faster": faster}

    return scene()


def scene_world(doc: dict) -> tuple[World, list[Walker], Pose, np.ndarray]:
    """A scene document's room, walkers, start pose and goal."""
    from ..world.model import Circle

    length, width = float(doc["length"]), float(doc["width"])
    world = World((-1.0, -width / 2, length, width / 2), tuple(Circle([x, y], r) for x, y, r in doc["pillars"]))
    walkers = [Walker(w["path"], w["speed"], w["radius"], w["mode"], w["delay"], w.get("yields", False))
               for w in doc["walkers"]]
    return world, walkers, Pose(0.0, 0.0, 0.0), np.array([length - 1.5, 0.0])


def moving_property(doc: dict) -> tuple[list[str], dict]:
    """The moving property: a shielded episode (CAMPAIGN_SPEED, CAMPAIGN_DECEL) among the scene's walkers; with
    walkers within the stated speed a collision while the robot moves, or a log that does not verify certified,
    is a violation.  The summary's status also says whether a walker ran into the robot at rest and whether the
    walkers were faster than stated."""
    world, walkers, start, goal = scene_world(doc)
    out = shield_episode(world, walkers, start, goal, ErrorBounds(decel=CAMPAIGN_DECEL, obstacle_speed=CAMPAIGN_SPEED),
                         max_time=60.0)
    within = all(w.speed <= CAMPAIGN_SPEED for w in walkers)
    violations = []
    if within and out.moving_collision is not None:
        t, pose = out.moving_collision
        violations.append(f"a walker within {CAMPAIGN_SPEED} m/s met the robot while it moved, at {t:.2f} s, "
                          f"{pose.as_tuple()}")
    if within and out.verdict != "certified":
        violations.append(f"the log of a scene within the stated speed is {out.verdict}")
    status = ("moving-contact" if out.moving_collision is not None else out.status) + \
        (", contact at rest" if out.rest_collision is not None else "")
    return violations, {"status": ("within: " if within else "faster: ") + status, "time": out.time,
                        "steps": out.steps, "verdict": out.verdict}
