"""The structured back-end agrees with the reference (cvxpy + Clarabel) and falls back to it."""

import numpy as np
import pytest

from rawsafe import InfeasibleScene, LocalScene, safety_filter
from rawsafe._scenes import corpus, random_scene


def assert_agree(ref, st, scene):
    assert st.verdict.safe and ref.verdict.safe
    rel = abs(st.objective - ref.objective) / max(1.0, abs(ref.objective))
    assert rel <= 1e-7, rel
    differ = ref.feasible != st.feasible
    near_one = (np.abs(ref.lam - 1) <= 1e-6) | (np.abs(st.lam - 1) <= 1e-6)
    assert not (differ & ~near_one).any()


@pytest.mark.slow
def test_agreement_on_a_seeded_corpus():
    scenes = corpus(7007, 40, low=0, high=1500)
    scenes += [random_scene(np.random.default_rng(k), 0) for k in range(3)]   # empty clouds
    for scene in scenes:
        ref = safety_filter(scene)
        st = safety_filter(scene, backend="structured")
        if ref.report.paper_optimum:
            assert st.report.attempts[0].solver == "STRUCTURED" and st.report.attempts[0].accepted
            assert_agree(ref, st, scene)
        else:  # unbounded scenes: the structured solver says so and the reference rule applies
            assert st.report.attempts[0].status == "unbounded"
            assert st.report.program == ref.report.program
            assert st.verdict.safe


def test_structured_reports_gap_and_constraint_generation():
    scene = random_scene(np.random.default_rng(4), 1000)
    st = safety_filter(scene, backend="structured")
    a = st.report.attempts[0]
    assert a.solver == "STRUCTURED" and a.status == "optimal" and "gap bound" in a.settings
    assert st.report.paper_optimum and st.verdict.safe


def test_infeasible_scene_still_raises_through_the_fallback():
    hug = [[0.3, 0.55], [0.55, 0.3], [0.55, -0.3], [-0.3, 0.55]]
    with pytest.raises(InfeasibleScene):
        safety_filter(LocalScene.build(hug, goal=[10.0, 0.0]), backend="structured")


def test_unknown_backend():
    from rawsafe import InvalidArgument

    with pytest.raises(InvalidArgument, match="backend"):
        safety_filter(LocalScene.build([], goal=[1.0, 0.0]), backend="fast")
