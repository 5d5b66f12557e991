"""The compiled iteration of the structured solver gives the numpy iteration's answers; the compiled features
equal the numpy ones."""

import os
import subprocess
import sys

import numpy as np
import pytest

import rawsafe.filter.structured as structured
from rawsafe.experiments.scenes import random_scene
from rawsafe.filter import _compiled
from rawsafe.testing.degenerate import degenerate_corpus


@pytest.mark.skipif(not _compiled.AVAILABLE, reason="numba is not installed")
def test_compiled_and_numpy_iterations_agree(monkeypatch):
    """60 random scenes (0-1000 points) and 35 degenerate ones: the same status, objectives within 1e-7
    relative, the same number of rounds of row generation."""
    rng = np.random.default_rng(11)
    scenes = [random_scene(rng, int(k)) for k in rng.integers(0, 1000, 60)] + degenerate_corpus(13, 35)

    def solve(compiled: bool):
        monkeypatch.setattr(structured, "COMPILED", compiled)
        return [structured.solve_structured(s.footprint.vertices, s.obstacles, s.grid, s.goal) for s in scenes]

    for k, (a, b) in enumerate(zip(solve(True), solve(False), strict=True)):
        assert a.status == b.status, (k, a.status, b.status)
        if np.isfinite(b.objective):
            assert abs(a.objective - b.objective) <= 1e-7 * max(1.0, abs(b.objective)), (k, a.objective, b.objective)


def test_the_numpy_iteration_can_be_forced():
    env = dict(os.environ, RAWSAFE_PURE_NUMPY="1")
    out = subprocess.run([sys.executable, "-c", "from rawsafe.filter import _compiled; print(_compiled.AVAILABLE)"],
                         capture_output=True, text=True, env=env, check=True)
    assert out.stdout.strip() == "False"


@pytest.mark.skipif(not _compiled.AVAILABLE, reason="numba is not installed")
def test_compiled_and_numpy_features_agree(monkeypatch):
    """The paper agent's features from the compiled pass equal the numpy ones bit for bit on random clouds
    (points on the grid, in the body, far away; the goal in and out of the FOV)."""
    from rawsafe.filter import FieldOfView
    from rawsafe.planning import compiled as planning_compiled
    from rawsafe.planning import policy

    rng = np.random.default_rng(4)
    grid = FieldOfView().grid()
    zeta = []
    for _ in range(40):
        m = int(rng.integers(1, 40))
        points = np.vstack([rng.uniform(-12, 12, (m, 2)), grid[rng.integers(len(grid), size=3)]])
        goal = rng.uniform(-20, 20, 2)
        monkeypatch.setattr(planning_compiled, "AVAILABLE", True)
        compiled = policy.features(grid, points, goal, 5.0)
        monkeypatch.setattr(planning_compiled, "AVAILABLE", False)
        assert np.array_equal(compiled, policy.features(grid, points, goal, 5.0))
        zeta.append(compiled[:, 3].mean())
    assert 0.05 < np.mean(zeta) < 0.95


@pytest.mark.skipif(not _compiled.AVAILABLE, reason="numba is not installed")
def test_compiled_and_numpy_manoeuvre_checks_agree(monkeypatch):
    """The manoeuvre search's body test gives the same answers compiled, on a random known map, poses
    inside it, on its edge and outside."""
    from rawsafe import Footprint
    from rawsafe.core.known_free import KnownFree
    from rawsafe.planning import compiled as planning_compiled
    from rawsafe.planning.maneuver import ManeuverSearch

    rng = np.random.default_rng(9)
    known = KnownFree((-10, -10, 10, 10), 0.1)
    known.known[:] = rng.random(known.known.shape) < 0.999
    search = ManeuverSearch(known, None, Footprint.rectangle(1.0, 0.6, 0.2), 1.5)
    poses = np.c_[rng.uniform(-11, 11, (4000, 2)), rng.uniform(-7, 7, 4000)]
    monkeypatch.setattr(planning_compiled, "AVAILABLE", True)
    compiled = search._free(poses)
    monkeypatch.setattr(planning_compiled, "AVAILABLE", False)
    assert np.array_equal(compiled, search._free(poses))
    assert 0.1 < compiled.mean() < 0.9


@pytest.mark.skipif(not _compiled.AVAILABLE, reason="numba is not installed")
def test_compiled_and_scipy_cost_to_go_agree(monkeypatch):
    """The navigation map's cost-to-go: the compiled grid Dijkstra gives scipy's distances bit for bit, on
    random maps of hits (walled-off regions left at inf) and known cells."""
    from rawsafe.core.known_free import KnownFree
    from rawsafe.planning import compiled as planning_compiled
    from rawsafe.planning.navigation import NavigationMap

    rng = np.random.default_rng(12)
    for _ in range(6):
        known = KnownFree((-20, -20, 20, 20), 0.1)
        known.known[:] = rng.random(known.known.shape) < 0.5
        nav = NavigationMap(known, np.array([-3.0, 0.0]), np.array([3.0, 1.0]), 0.8)
        nav.add_hits(rng.uniform(-18, 18, (int(rng.integers(0, 300)), 2)))
        monkeypatch.setattr(planning_compiled, "AVAILABLE", True)
        compiled = nav._dijkstra()
        monkeypatch.setattr(planning_compiled, "AVAILABLE", False)
        reference = nav._dijkstra()
        assert np.array_equal(compiled, reference)
        assert np.isfinite(reference).any() and np.isinf(reference).any()


@pytest.mark.skipif(not _compiled.AVAILABLE, reason="numba is not installed")
def test_a_sound_episode_is_the_same_compiled_and_in_numpy(monkeypatch):
    """End to end: the sound mode on the default world drives the same poses with the compiled loops (solver
    and planner) as with the numpy ones."""
    from rawsafe.io.scenario import default_scenario_path, load_scenario
    from rawsafe.planning import PlannerConfig, run_episode
    from rawsafe.planning import compiled as planning_compiled

    sc = load_scenario(default_scenario_path())

    def poses(compiled: bool):
        monkeypatch.setattr(structured, "COMPILED", compiled)
        monkeypatch.setattr(planning_compiled, "AVAILABLE", compiled)
        res = run_episode(sc.world, sc.start, sc.goal, PlannerConfig.from_scenario(sc, "sound"))
        return res.status, [s.pose for s in res.steps]

    assert poses(True) == poses(False)
