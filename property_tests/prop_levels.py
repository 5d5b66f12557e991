"""The named property levels of ``rawsafe.properties`` on hypothesis worlds (``rawsafe.strategies``).

CI runs the ``ci`` profile (few, derandomised examples); ``rawsafe fuzz`` runs the same checks as large
campaigns.  The paper-faithful mode is only held to the filter and step levels: at the episode level it
collides (property_tests/counterexamples), the sound mode must not.
"""

from hypothesis import given, settings
from hypothesis import strategies as st

from rawsafe.io.scene_file import scene_from_dict
from rawsafe.testing.faults import fault_schedules, faults_property
from rawsafe.testing.properties import (
    degenerate_property,
    episode_property,
    errors_property,
    filter_property,
    step_property,
)
from rawsafe.testing.strategies import degenerate_documents, local_scenes, scenarios


@settings(max_examples=15)
@given(local_scenes())
def test_filter_level(scene):
    assert filter_property(scene) == []


@settings(max_examples=30)
@given(degenerate_documents())
def test_degenerate_level(doc):
    assert degenerate_property(scene_from_dict(doc)[0]) == []


@settings(max_examples=6)
@given(scenarios(mode="sound", max_steps=2, random_footprint=True, random_sensor=True))
def test_step_level_sound(sc):
    assert step_property(sc) == []


@settings(max_examples=6)
@given(scenarios(mode="raw", max_steps=2, random_footprint=True, random_sensor=True, start_clearance=0.8))
def test_step_level_paper(sc):
    assert step_property(sc) == []


@settings(max_examples=4)
@given(scenarios(mode="sound", max_steps=10))
def test_episode_level_sound(sc):
    violations, summary = episode_property(sc)
    assert violations == [], summary


@settings(max_examples=6)
@given(scenarios(mode="sound", max_steps=8), fault_schedules(7), st.sampled_from(["sound", "paper"]),
       st.sampled_from(["memory", "paper"]))
def test_faults_level(sc, schedule, mode, policy):
    violations, summary = faults_property(sc, schedule, mode, policy)
    assert violations == [], summary


@settings(max_examples=4)
@given(scenarios(mode="sound", max_steps=10), st.integers(0, 2**31 - 1), st.booleans(), st.booleans())
def test_errors_level(sc, seed, worst, odometry):
    """Pose, range and tracking errors (and, with odometry bounds, odometry drift) within the stated typical
    bounds: no collision, the log certifies."""
    violations, summary = errors_property(sc, seed, worst, odometry=odometry)
    assert violations == [], summary
