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


def degenerate_scenes(rng):
    """Obstacles hugging one side of the body, collinear points, empty clouds."""
    out = []
    for _ in range(20):
        side = rng.uniform(0.52, 0.6)
        ys = rng.uniform(-0.45, 0.45, rng.integers(1, 30))
        out.append(LocalScene.build(np.stack([np.full(len(ys), side), ys], axis=1), goal=rng.uniform(-40, 40, 2)))
    for _ in range(20):
        a, b = rng.uniform(1, 4, 2) * rng.choice([-1, 1], 2), rng.uniform(-3, 3, 2)
        t = np.unique(rng.uniform(0, 1, rng.integers(2, 200)))
        out.append(LocalScene.build(a + t[:, None] * b, goal=rng.uniform(-40, 40, 2)))
    out += [random_scene(rng, 0) for _ in range(10)]
    return out


AGREEMENT_CORPUS = 500


@pytest.mark.slow
def test_agreement_on_a_seeded_corpus():
    """500 scenes (0-1500 points plus degenerate ones): the structured back-end agrees with the reference."""
    rng = np.random.default_rng(7007)
    scenes = degenerate_scenes(rng)
    scenes += corpus(7007, AGREEMENT_CORPUS - len(scenes), low=0, high=1500)
    assert len(scenes) == AGREEMENT_CORPUS
    for scene in scenes:
        try:
            ref = safety_filter(scene)
        except InfeasibleScene:
            with pytest.raises(InfeasibleScene):
                safety_filter(scene, backend="structured")
            continue
        st = safety_filter(scene, backend="structured")
        assert st.verdict.safe
        if ref.report.paper_optimum:
            assert_agree(ref, st, scene)
        else:  # no minimiser of the paper's program (unbounded): nothing to agree on but safety
            assert st.report.attempts[0].status == "unbounded" and not st.report.paper_optimum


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
