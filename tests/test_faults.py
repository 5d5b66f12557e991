"""Fault injection (rawsafe.testing.faults): from cycle 3 of the default world a stage misbehaves.  In every
mode no exception escapes run_episode, the robot never moves on the faulty output (the episode log verifies,
the sound mode does not collide), and the stop reason names the fault."""

import dataclasses
import json
import time

import numpy as np
import pytest

from rawsafe.core.episode import verify_episode
from rawsafe.filter import safety_filter
from rawsafe.io import default_scenario_path, load_scenario
from rawsafe.planning import EpisodeStatus, NoReturn, PlannerConfig, RangeScan, RangeSensor, run_episode
from rawsafe.testing.faults import FAULTS, Fault, faults_property

FAULT_AT = 3
SCENARIO = load_scenario(default_scenario_path())
SHORT = {**SCENARIO.params, "max_steps": FAULT_AT + 4}
SC = dataclasses.replace(SCENARIO, params=SHORT)


def _case(name, mode):
    policy = "paper" if mode == "paper" or FAULTS[name].stage == "policy" else "memory"
    return faults_property(SC, {FAULT_AT: name}, mode, policy)


@pytest.mark.parametrize("mode", ["sound", "paper", "awgs"])
@pytest.mark.parametrize("name", sorted(FAULTS))
def test_every_fault_in_every_mode(name, mode):
    violations, summary = _case(name, mode)
    assert violations == []
    fault = FAULTS[name]
    stops = not ((mode == "sound" and fault.sound_rides_through) or (mode == "awgs" and fault.stage == "filter"))
    assert (summary["steps"] == FAULT_AT + 1 and summary["status"] == "stopped-safe") == stops, summary
    if stops:
        assert fault.cause in summary["reason"]


def test_the_property_catches_a_robot_that_moves_on_a_fault(monkeypatch):
    import rawsafe.testing.faults as faults

    harmless = Fault("sensor", lambda s, prev: s, "never said")
    monkeypatch.setitem(faults.FAULTS, "sensor: harmless", harmless)
    violations, _ = faults_property(SC, {FAULT_AT: "sensor: harmless"}, "sound")
    assert violations == [f"cycle {FAULT_AT}: the robot went on after 'sensor: harmless'"]


def _run(mode, **cfg_changes):
    cfg = dataclasses.replace(PlannerConfig.from_scenario(SC, mode, "paper" if mode == "paper" else "memory"),
                              **cfg_changes)
    return run_episode(SC.world, SC.start, SC.goal, cfg)


def test_a_solve_over_the_deadline_is_not_used():
    def slow(scene, **kw):
        calls.append(1)
        if len(calls) > FAULT_AT:
            time.sleep(0.3)
        return safety_filter(scene, **kw)
    calls = []
    paper = _run("paper", safety_filter=slow, solver_deadline=0.25)
    assert paper.status == EpisodeStatus.STOPPED_SAFE and "deadline of 0.25 s" in paper.reason
    assert len(paper.steps) == FAULT_AT + 1
    calls.clear()
    sound = _run("sound", safety_filter=slow, solver_deadline=0.25)
    assert len(sound.steps) > FAULT_AT + 1 and all(s.ellipse is None for s in sound.steps[FAULT_AT:])


def test_an_all_true_feasible_mask_is_not_believed():
    def all_feasible(scene, **kw):
        res = safety_filter(scene, **kw)
        return dataclasses.replace(res, feasible=np.ones_like(res.feasible))
    honest, lying = _run("paper"), _run("paper", safety_filter=all_feasible)
    assert [s.waypoint for s in lying.steps] == [s.waypoint for s in honest.steps]


def test_no_return_of_unknown_meaning_shows_nothing_free():
    """A sensor that does not say what inf means is read cautiously: the sound mode learns nothing from rays
    without a return (and stays certified); the paper mode cannot characterise the FOV and stops."""
    assert RangeScan(0, np.zeros(2), np.zeros(2)).no_return == NoReturn.UNKNOWN
    cfg = PlannerConfig.from_scenario(SC, "sound")
    lidar = RangeSensor(cfg.fov, cfg.sensor_resolution)
    unqualified = dataclasses.replace(
        cfg, sensor=lambda pose, k: RangeScan(k, lidar.ray_angles, lidar.ranges(SC.world, pose)))
    records = []
    sound = run_episode(SC.world, SC.start, SC.goal, unqualified, log=records.append)
    assert sound.status != EpisodeStatus.COLLIDED and verify_episode(records).verdict == "certified"
    honest = run_episode(SC.world, SC.start, SC.goal, cfg)
    assert sound.known_free.known.sum() < honest.known_free.known.sum()
    paper = run_episode(SC.world, SC.start, SC.goal, dataclasses.replace(unqualified, mode="paper", policy="paper"))
    assert paper.status == EpisodeStatus.STOPPED_SAFE and "without a return of unknown meaning" in paper.reason


def test_a_faults_file_replays(tmp_path):
    from rawsafe.testing.faults import replay

    path = tmp_path / "faults.json"
    path.write_text(json.dumps({"scenario": SC.to_dict(), "policy": "paper", "mode": "paper",
                                "faults": [[FAULT_AT, "filter: garbage"]]}))
    violations, summary = replay(str(path))
    assert violations == [] and summary["status"] == "stopped-safe" and "not a FilterResult" in summary["reason"]
