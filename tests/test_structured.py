"""The structured back-end agrees with the reference (cvxpy + Clarabel) and falls back to it."""

import numpy as np
import pytest

from rawsafe import InfeasibleScene, LocalScene, safety_filter
from rawsafe.experiments.agreement import agreement_corpus, compare_many, summary
from rawsafe.experiments.scenes import random_scene

AGREEMENT_CORPUS = 500


@pytest.mark.slow
def test_agreement_on_a_seeded_corpus():
    """500 scenes (0-5000 points plus degenerate ones): the structured back-end agrees with the reference
    (objective within 1e-7 relative, masks equal except at lambda_j within 1e-6 of 1), both certified.
    Where the reference chain fell back to SCS its objective is only ~1e-6 accurate (scene 384:
    9.0e-7 above a structured answer certified to 6e-9), so there the structured one must not be worse."""
    scenes = agreement_corpus(AGREEMENT_CORPUS)
    assert len(scenes) == AGREEMENT_CORPUS
    results = compare_many(scenes, workers=2)
    print(summary(results))
    assert max(r.points for r in results) > 4500
    for k, r in enumerate(results):
        assert r.infeasible in ("", "both"), (k, r)
        if r.infeasible:
            continue
        assert r.safe, (k, r)
        assert r.structured_answered, (k, r)     # a fallback to the reference would agree trivially
        if r.paper_optimum:
            if r.reference_solver == "CLARABEL":
                assert abs(r.relative_error) <= 1e-7 and r.mask_mismatch == 0, (k, r)
            else:  # SCS, the chain's last resort, is accurate to ~1e-6: the structured answer may be better
                assert r.relative_error <= 1e-7, (k, r)
        else:  # no minimiser of the paper's program (unbounded): nothing to agree on but safety
            assert r.first_status == "unbounded", (k, r)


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


def test_a_warm_start_changes_the_work_not_the_answer():
    """Good, poor and absurd guesses (the previous cycle's ellipse, another scene's, a far-off circle)
    give the same optimum; grid rows whose guessed sign was wrong are added until every sign holds."""
    from rawsafe import Ellipse

    rng = np.random.default_rng(11)
    scenes = [random_scene(rng, n) for n in (20, 300, 1500)]
    cold = [safety_filter(s, backend="structured") for s in scenes]
    far = Ellipse([[1.0, 0.0], [0.0, 1.0]], [-40.0, 0.0], 399.0)    # a unit circle about (20, 0)
    for k, (scene, c) in enumerate(zip(scenes, cold, strict=True)):
        for guess in (c.ellipse, cold[(k + 1) % 3].ellipse, far):
            w = safety_filter(scene, backend="structured", warm_start=guess)
            a = w.report.attempts[0]
            assert a.solver == "STRUCTURED" and a.accepted and "warm start" in a.settings
            assert abs(w.objective - c.objective) <= 1e-7 * abs(c.objective)
            assert (w.feasible == c.feasible).all()


def test_grid_generation_repairs_a_wrong_guess():
    """Row generation from guesses whose grid signs are wrong (every row outside; the unit circle about the
    body; a far-off circle): wrong rows become hinges, violated obstacles rows, until the answer is the
    paper's optimum, the same as from the coarse guess."""
    import time

    from rawsafe.filter import quadric_rows
    from rawsafe.filter.structured import _generate, _initial_subset, solve_structured

    scene = random_scene(np.random.default_rng(5), 200)
    fp = scene.footprint.vertices
    full = solve_structured(fp, scene.obstacles, scene.grid, scene.goal)
    A, B = quadric_rows(fp), quadric_rows(scene.obstacles)
    G = np.vstack([quadric_rows(scene.grid), quadric_rows(scene.goal[None])])
    guesses = ([0, 0, 0, 0, 0, 50.0], [1, 0, 1, 0, 0, -1.0], [1, 0, 1, -40.0, 0, 399.0])
    for guess in map(np.array, guesses):
        active = _initial_subset(fp, scene.obstacles, 8)
        res = _generate(fp, scene.obstacles, A, B, G, active, guess, 5e-8, 0, time.perf_counter())
        assert res.status == full.status == "optimal"
        assert res.rounds > 1
        assert abs(res.objective - full.objective) <= 1e-7 * abs(full.objective)


def test_warm_start_must_be_an_ellipse():
    from rawsafe import InvalidArgument

    with pytest.raises(InvalidArgument, match="warm_start"):
        safety_filter(LocalScene.build([], goal=[1.0, 0.0]), backend="structured", warm_start=[1.0, 0.0])


def test_unbounded_scenes_take_the_reference_rule_with_the_same_value():
    """Empty clouds: the structured back-end detects the unbounded program and solves the same rule as the
    reference (min trace P, or min trace P + nu where the goal is too far for r >= -100) to the same value."""
    rng = np.random.default_rng(7)
    programs = set()
    for _ in range(10):
        scene = random_scene(rng, 0)
        st, ref = safety_filter(scene, backend="structured"), safety_filter(scene)
        assert st.report.attempts[-1].solver == "STRUCTURED" and st.report.attempts[0].status == "unbounded"
        assert st.report.program == ref.report.program and not st.report.paper_optimum
        soft = "nu" in st.report.program
        value = [np.trace(r.ellipse.P) + (r.nu if soft else 0.0) for r in (st, ref)]
        assert abs(value[0] - value[1]) <= 1e-7 * value[1]
        programs.add(st.report.program)
    assert programs == {"unbounded scene: min trace P", "unbounded scene: min trace P + nu"}
