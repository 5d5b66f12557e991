import functools
from fractions import Fraction

import numpy as np
import pytest

from rawsafe import FieldOfView, Footprint, InfeasibleScene, LocalScene, safety_filter
from rawsafe.core import exact
from rawsafe.experiments.scenes import corpus, random_scene
from rawsafe.filter import ChainLink
from rawsafe.io import default_scene_path, load_scene

#: this module tests the reference back-end (cvxpy + Clarabel)
reference = functools.partial(safety_filter, backend="reference")


def exact_f(e, p):
    F = e.exact_coefficients()
    return exact.quadric_value(*F, Fraction(float(p[0])), Fraction(float(p[1])))


def test_default_scene_is_the_paper_optimum_and_certified():
    scene, _ = load_scene(default_scene_path())
    res = reference(scene)
    assert res.verdict.safe
    assert res.report.status == "optimal" and res.report.paper_optimum
    assert 0 < res.n_feasible < len(scene.grid)
    # slacks are the hinge of f: lambda_j = max(0, f + 1), and the mask is lambda < 1
    np.testing.assert_allclose(res.lam, np.maximum(0, res.ellipse(scene.grid) + 1))
    np.testing.assert_array_equal(res.feasible, res.lam < 1)


def test_feasible_mask_is_exact_sign_of_f():
    scene = random_scene(np.random.default_rng(3), 300)
    res = reference(scene)
    for j in np.random.default_rng(0).choice(len(scene.grid), 300, replace=False):
        assert res.feasible[j] == (exact_f(res.ellipse, scene.grid[j]) < 0)


def test_kkt_stationarity_in_log_det_direction():
    """At the optimum no small change of scale of P alone (with q, r fixed) improves the objective
    without breaking a hard constraint: a cheap, solver-independent optimality probe."""
    scene = random_scene(np.random.default_rng(11), 200)
    res = reference(scene)
    e = res.ellipse

    def objective(P, q, r):
        f = lambda X: np.einsum("ij,jk,ik->i", X, P, X) + X @ q + r  # noqa: E731
        if f(scene.footprint.vertices).max() > -1 or (len(scene.obstacles) and f(scene.obstacles).min() < 1):
            return np.inf
        if np.linalg.eigvalsh(P)[0] < 1:
            return np.inf
        return max(0, f(scene.goal[None])[0] + 1) + np.maximum(0, f(scene.grid) + 1).sum() - np.log(np.linalg.det(P))

    base = objective(e.P, e.q, e.r)
    assert base == pytest.approx(res.objective, rel=1e-9)
    rng = np.random.default_rng(1)
    for _ in range(200):
        d = rng.normal(size=6) * 1e-4
        P = e.P + np.array([[d[0], d[1]], [d[1], d[2]]])
        assert objective(P, e.q + d[3:5], e.r + d[5]) >= base - 1e-6 * abs(base)


def test_empty_cloud_is_valid_and_flagged_unbounded():
    res = reference(LocalScene.build(np.zeros((0, 2)), goal=[30.0, 0.0]))
    assert res.verdict.safe
    assert res.report.program.startswith("unbounded") and not res.report.paper_optimum
    assert res.feasible.all() and res.nu == 0


def test_obstacle_inside_body_is_infeasible():
    with pytest.raises(InfeasibleScene, match=r"obstacles\[1\]"):
        reference(LocalScene.build([[3.0, 0.0], [0.2, -0.1]], goal=[10.0, 0.0]))


def test_obstacles_hugging_two_sides_are_infeasible():
    hug = [[0.3, 0.55], [0.55, 0.3], [0.55, -0.3], [-0.3, 0.55]]
    with pytest.raises(InfeasibleScene):
        reference(LocalScene.build(hug, goal=[10.0, 0.0]))


def test_other_footprint_and_fov():
    fp = Footprint.rectangle(1.6, 0.8, rear_overhang=0.3)
    fov = FieldOfView.from_degrees(4.0, 0.25, 45.0, 3.0)
    scene = LocalScene.build([[2.5, 0.0], [2.5, 0.5], [3.0, -1.0]], goal=[8, 3], footprint=fp, fov=fov)
    res = reference(scene)
    assert res.verdict.safe and len(res.feasible) == fov.n_angles * fov.n_radii == 31 * 16


def test_a_solver_answer_the_monitor_rejects_is_not_returned(monkeypatch):
    """Feed the certifier a corrupted answer: it must move on to the next back-end, never return it."""
    import rawsafe.filter.reference as sdp

    real = sdp.certify
    calls = []

    def corrupt_first(scene, theta):
        calls.append(1)
        if len(calls) == 1:
            theta = theta.copy()
            theta[5] += 50.0  # r pushed up: the body leaves the ellipse
        return real(scene, theta)

    monkeypatch.setattr(sdp, "certify", corrupt_first)
    scene = random_scene(np.random.default_rng(5), 100)
    res = reference(scene)
    assert res.verdict.safe
    assert not res.report.attempts[0].accepted and "beyond repair" in res.report.attempts[0].reason
    assert len(res.report.attempts) >= 2


def test_chain_failure_is_a_typed_error():
    from rawsafe import SolverFailed

    scene = random_scene(np.random.default_rng(5), 100)
    with pytest.raises(SolverFailed) as info:
        reference(scene, chain=[ChainLink("CLARABEL", (("max_iter", 1),))])
    assert info.value.attempts


@pytest.mark.slow
def test_corpus_of_200_scenes_solves_completely():
    """The reference path solves every scene of the seeded corpus (20–1000 points) to optimality."""
    failures = []
    for k, scene in enumerate(corpus(2026, 200)):
        res = reference(scene)
        if not (res.verdict.safe and res.report.status == "optimal"):
            failures.append(k)
    assert failures == []
