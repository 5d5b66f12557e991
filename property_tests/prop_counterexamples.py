"""Counterexamples to the paper's guarantee: the paper-faithful planner collides in ground truth while
every one of its own per-step certificates is valid.  Found by a random-world campaign and shrunk by
removing obstacles while the collision persists (README, "Safety argument")."""

from pathlib import Path

import pytest

from rawsafe import verify_certificate
from rawsafe.planner import run_episode
from rawsafe.scenario import load_scenario

CASES = sorted((Path(__file__).parent / "counterexamples").glob("*.json"))


@pytest.mark.parametrize("path", CASES, ids=lambda p: p.stem)
def test_paper_mode_collides_with_every_certificate_valid(path):
    sc = load_scenario(path)
    res = run_episode(sc.world, sc.start, sc.goal, sc.config("raw"))
    assert res.status == "collided"
    certs = [c for s in res.steps for c in s.certificates]
    assert certs and all(verify_certificate(c).valid for c in certs)
    assert all(s.safe for s in res.steps)  # the monitor approved every executed motion


def test_counterexamples_exist():
    assert len(CASES) >= 2
