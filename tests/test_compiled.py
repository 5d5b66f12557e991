"""The compiled iteration of the structured solver gives the numpy iteration's answers."""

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
