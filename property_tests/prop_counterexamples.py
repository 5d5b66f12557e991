"""Counterexamples to the paper's guarantee: the paper-faithful planner collides in ground truth while
every one of its own per-step certificates is valid (docs/site/safety-argument.md).  Each is a scenario
file (``rawsafe run FILE`` replays it) with a PNG; the sound mode must not collide on any of them."""

import dataclasses
from pathlib import Path

import pytest
from hypothesis import example, given, settings

from rawsafe import verify_certificate
from rawsafe.io import load_scenario
from rawsafe.planning import PlannerConfig, run_episode
from rawsafe.testing.properties import episode_property
from rawsafe.testing.strategies import scenarios

CASES = sorted((Path(__file__).parent / "counterexamples").glob("*.json"))


@pytest.mark.parametrize("path", CASES, ids=lambda p: p.stem)
def test_paper_mode_collides_with_every_certificate_valid(path):
    sc = load_scenario(path)
    res = run_episode(sc.world, sc.start, sc.goal, PlannerConfig.from_scenario(sc, "raw", "paper"))
    assert res.status == "collided"
    certs = [c for s in res.steps for c in s.certificates]
    assert certs and all(verify_certificate(c).valid for c in certs)
    assert all(s.safe for s in res.steps)  # the monitor approved every executed motion


@pytest.mark.parametrize("path", CASES, ids=lambda p: p.stem)
def test_sound_mode_reaches_the_goal_of_every_counterexample(path):
    # reverse_into_unseen states its start region (0.79 m: the body and 8 cm; the default 0.3 m margin does
    # not fit there); the others run with the default
    sc = load_scenario(path)
    res = run_episode(sc.world, sc.start, sc.goal, PlannerConfig.from_scenario(sc, "sound", "memory"))
    assert res.status == "reached", res.reason
    assert res.collision_pose is None


def test_counterexamples_exist():
    assert len(CASES) >= 2


def as_sound(path: Path):
    """The counterexample for the sound mode, its free start disc cut to the clearance the world has."""
    from rawsafe.world import obstacle_distance

    sc = load_scenario(path)
    clear = float(obstacle_distance(sc.world, sc.start.position[None])[0])
    radius = min(1.5, round(clear - 0.01, 2))
    return dataclasses.replace(sc, params={**sc.params, "mode": "sound", "initial_free_radius": radius})


def sound_examples(test):
    for path in CASES:
        test = example(as_sound(path))(test)
    return test


@settings(max_examples=2)
@given(scenarios(mode="sound", max_steps=8))
@sound_examples
def test_sound_mode_episode_property_holds_on_every_counterexample(sc):
    violations, summary = episode_property(sc)
    assert violations == [], summary
