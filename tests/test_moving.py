"""People and other robots: the shield stops the cycle a scan contradicts its map, and with a stated obstacle
speed the robot is at rest before anything moving that fast reaches it (rawsafe.core.moving); each argument
caught by a mutant that drops it."""

import math

import numpy as np
import pytest

import rawsafe.core.drift as drift_module
from rawsafe import ErrorBounds, Footprint, InvalidArgument, Lidar, Pose, Shield, verify_episode
from rawsafe.core.bounds import EXACT
from rawsafe.core.known_free import KnownFree
from rawsafe.planning import RangeSensor
from rawsafe.testing.moving import go_to_goal, shield_episode
from rawsafe.world import World
from rawsafe.world.walkers import Walker, world_at

#: the issue's robot: a 0.4 x 0.3 m body, a 360 deg / 1 deg lidar, 0.5 m/s in 0.1 s cycles
LIDAR = Lidar(angle_min=-math.pi, angle_increment=math.radians(1.0), count=360, range_max=5.0)
BODY = Footprint.rectangle(0.4, 0.3, 0.2)
OPEN = World((-10, -10, 10, 10))
MOVING = ErrorBounds(decel=1.0, obstacle_speed=1.5)
#: a person (a 0.25 m disc) who steps in 1.2 m ahead after two cycles and stands; one crossing at 1 m/s; one
#: walking toward the robot at 1 m/s
STEP_IN = [Walker([[1.4, 1.6], [1.4, 0.0]], 8.0, 0.125, "once", delay=0.2)]
WALKS_IN = [Walker([[1.4, 1.6], [1.4, 0.0]], 1.4, 0.125, "once", delay=0.2)]
CROSSING = [Walker([[1.6, 3.0], [1.6, -3.0]], 1.0, 0.125, "once")]
TOWARD = [Walker([[4.0, 0.0], [-4.0, 0.0]], 1.0, 0.125, "once")]


def _drive(walkers, bounds=EXACT, cycles=30, on_change="stop"):
    """The issue's loop: the shield's decision each cycle, and the smallest gap (m) between body and person."""
    lines = []
    shield = Shield(BODY, LIDAR, Pose(0.0, 0.0, 0.0), no_return="free", bounds=bounds, log=lines.append,
                    on_change=on_change)
    sensor, pose, gaps, decisions = RangeSensor(lidar=LIDAR), Pose(0.0, 0.0, 0.0), [], []
    for k in range(cycles):
        t = 0.1 * k
        shield.add_scan(sensor.ranges(world_at(OPEN, walkers, t), pose), pose)
        d = shield.filter(0.5, 0.0, 0.1, pose)
        decisions.append(d)
        if d.motions:
            pose = d.motions[-1].end
        person = walkers[0].position(t + 0.1)          # the person walks on, undisturbed
        gaps.append(float(np.hypot(person[0] - pose.x, person[1] - pose.y)) - 0.125 - BODY.circumradius)
    shield.close("stopped-safe")
    return decisions, gaps, lines, shield


def test_in_a_static_world_the_shield_stops_the_cycle_whose_scan_shows_the_person():
    decisions, gaps, lines, shield = _drive(STEP_IN)
    first = next(k for k, d in enumerate(decisions) if "world contradicts the map" in d.reason)
    assert all(d.action == "pass" for d in decisions[:first]) and first <= 3       # it saw the person at once
    assert all(d.action == "stop" and not d.motions for d in decisions[first:])    # and never moved again
    assert min(gaps) > 0.3 and shield.status.world_changed and shield.status.stuck
    v = verify_episode(lines)
    assert v.verdict == "certified" and len(v.world_changes) == 1 and f"record {first + 1}:" in v.world_changes[0]
    assert "static" in str(v) and "certified up to this step" in str(v)


def test_without_the_test_the_shield_drives_into_the_person_and_the_verifier_says_so(monkeypatch):
    """The mutant: no world-change test in the loop (neither a return in free space nor free space where a return
    was) -- the issue's measurement: certified into the person."""
    monkeypatch.setattr(KnownFree, "world_change", lambda self, *a, **k: "")
    monkeypatch.setattr(KnownFree, "_note_hits", lambda self, *a, **k: None)
    decisions, gaps, lines, _ = _drive(STEP_IN)
    assert min(gaps) < 0 and all(d.certified for d in decisions if d.motions)
    monkeypatch.undo()
    v = verify_episode(lines)
    assert v.verdict == "violated" and any("drives after the world contradicted the map" in p for p in v.problems)


def test_rebuilding_from_the_scan_drives_up_to_the_person_not_into_it():
    decisions, gaps, lines, shield = _drive(STEP_IN, on_change="rebuild", cycles=40)
    assert min(gaps) > 0 and not shield.status.world_changed
    assert sum(d.action != "stop" for d in decisions) > 5      # it moved again after the rebuild
    v = verify_episode(lines)
    assert v.verdict == "certified" and any("rebuilt" in c for c in v.world_changes), v


@pytest.mark.parametrize("walkers", [WALKS_IN, CROSSING, TOWARD], ids=["walks-in", "crossing", "toward"])
def test_with_an_obstacle_speed_the_robot_is_at_rest_before_any_contact(walkers):
    out = shield_episode(OPEN, walkers, Pose(0.0, 0.0, 0.0), [6.0, 0.0], MOVING, lidar=LIDAR, max_time=20.0)
    assert out.moving_collision is None and out.verdict == "certified", out
    assert out.actions.get("pass", 0) >= 3                      # it drove where nothing was near
    text = str(verify_episode(out.lines))
    assert "1.5 m/s" in text and "at rest before" in text
    if walkers is CROSSING:
        assert out.status == "reached"
    if walkers is TOWARD:
        assert out.rest_collision is not None                   # the walker ran into a robot standing still


def test_something_faster_than_the_stated_speed_stops_it_as_a_changed_world():
    out = shield_episode(OPEN, STEP_IN, Pose(0.0, 0.0, 0.0), [6.0, 0.0], MOVING, lidar=LIDAR, max_time=5.0)
    v = verify_episode(out.lines)
    assert out.status == "stopped-safe" and out.moving_collision is None and v.verdict == "certified"
    assert "of anything moving at <= 1.5 m/s" in v.world_changes[0]


def test_without_the_speed_term_it_is_moving_when_the_walker_arrives(monkeypatch):
    real = drift_module.evidence_reach
    monkeypatch.setattr(drift_module, "evidence_reach", lambda d, speed, *a: real(d, 0.0, *a))
    out = shield_episode(OPEN, TOWARD, Pose(0.0, 0.0, 0.0), [6.0, 0.0], MOVING, lidar=LIDAR, max_time=12.0)
    assert out.moving_collision is not None


def test_the_go_to_goal_controller_turns_toward_the_goal():
    assert go_to_goal(Pose(0, 0, 0), np.array([1.0, 0.0]), 0.5) == (0.5, 0.0)
    v, w = go_to_goal(Pose(0, 0, 0), np.array([0.0, 1.0]), 0.5)
    assert v == pytest.approx(0.0, abs=1e-12) and w == 1.5


def test_the_log_states_the_speed_and_its_times_are_checked():
    out = shield_episode(OPEN, CROSSING, Pose(0.0, 0.0, 0.0), [6.0, 0.0], MOVING, lidar=LIDAR, max_time=2.0)
    import json

    from rawsafe.core.episode import encode_record

    records = [json.loads(line) for line in out.lines]
    assert records[0]["bounds"]["obstacle_speed"] == 1.5 and "bands" in records[0]["known_free_grid"]
    assert all("time" in r for r in records[1:])
    records[5]["time"] = records[3]["time"]                      # a clock that runs backwards
    lines, prev = [], None
    for r in records:
        r["prev"] = prev
        line = encode_record(r)
        prev = json.loads(line)["hash"]
        lines.append(line)
    v = verify_episode(lines)
    assert v.verdict == "violated" and any("before its own" in p or "never decrease" in p for p in v.problems)
    records[5].pop("time")
    with pytest.raises(InvalidArgument, match=r"record 5\.time"):
        verify_episode([encode_record(r) for r in records])


def test_the_stated_speed_needs_braking_and_no_map_frame_pose_error():
    with pytest.raises(InvalidArgument, match="bounds.obstacle_speed.*decel"):
        ErrorBounds(obstacle_speed=1.0)
    with pytest.raises(InvalidArgument, match="bounds.obstacle_speed.*map-frame"):
        ErrorBounds(decel=1.0, obstacle_speed=1.0, pose_m=0.05)
    with pytest.raises(InvalidArgument, match="bounds.obstacle_speed"):
        ErrorBounds(decel=1.0, obstacle_speed=-1.0)
    b = ErrorBounds(decel=1.0, obstacle_speed=1.5)
    assert b.moving and not b.exact and "1.5 m/s" in b.describe()
    known = KnownFree((-1, -1, 1, 1), 0.1, bounds=b)
    with pytest.raises(InvalidArgument, match="until"):
        known.motion_clear(BODY, [])


def test_the_planner_among_walkers_is_at_rest_before_any_contact_and_its_log_verifies(tmp_path):
    """rawsafe run with people: a scenario's walkers move through the world; with --obstacle-speed the planner's
    evidence ages with its clock (each cycle its motion at the recorded speed) and the log verifies."""
    import json

    from rawsafe.cli import main
    from rawsafe.io.scenario import scenario_from_dict

    doc = {"name": "hallway with people",
           "world": {"bounds": [-3, -3, 9, 3], "obstacles": []}, "start": [0, 0, 0], "goal": [6, 0],
           "params": {"footprint": [[0.2, 0.15], [-0.2, 0.15], [-0.2, -0.15], [0.2, -0.15]],
                      "kinematics": "diff-drive", "max_steps": 120,
                      "lidar": {"angle_min": -math.pi, "angle_increment": math.radians(1.0), "count": 360,
                                "range_min": 0.05, "range_max": 5.0}},
           "walkers": [{"path": [[3, -2.5], [3, 2.5]], "speed": 1.0, "mode": "pace"},
                       {"path": [[8, 0.6], [0, 0.6]], "speed": 0.8, "delay": 1.0, "yields": True}]}
    assert scenario_from_dict(doc).to_dict()["walkers"][1]["yields"] is True
    path = tmp_path / "people.json"
    path.write_text(json.dumps(doc))
    out = tmp_path / "o"
    code = main(["run", str(path), "--quiet", "--out", str(out), "--obstacle-speed", "1.5", "--max-decel", "1"])
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] != "collided" and summary["time_s"] > 0 and code in (0, 1)
    assert main(["verify", str(out / "steps.jsonl"), "--require", "sound"]) == 0
    records = [json.loads(line) for line in (out / "steps.jsonl").read_text().splitlines()]
    assert records[0]["bounds"]["obstacle_speed"] == 1.5 and all("time" in r for r in records[1:])


@pytest.mark.parametrize("walkers", [CROSSING, TOWARD], ids=["crossing", "toward"])
def test_a_rebuilt_map_never_assumes_free_what_its_scan_shows(walkers):
    """on_change="rebuild" assumes the body's disc free again -- shrunk clear of the scan's returns, the disc the
    verifier checks them against; it protects no one who keeps walking (a contact while moving is its own)."""
    import json

    out = shield_episode(OPEN, walkers, Pose(0.0, 0.0, 0.0), [6.0, 0.0], EXACT, lidar=LIDAR, max_time=15.0,
                         on_change="rebuild")
    restarts = [json.loads(line)["restart"] for line in out.lines if b'"restart"' in line]
    assert restarts and all(r["radius"] <= 0.45 for r in restarts)
    assert out.verdict == ("violated" if out.moving_collision is not None else "certified")
