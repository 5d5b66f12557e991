import math

import numpy as np
import pytest

from rawsafe import Ellipse, InvalidArgument


def test_disc_radii_and_gap(disc9):
    assert disc9.R1 == 3.0
    assert disc9.R2 == pytest.approx(math.sqrt(8.0), rel=1e-15)
    assert disc9.R1**2 - disc9.R2**2 == pytest.approx(1.0, abs=1e-12)
    assert disc9.metric_gap() == pytest.approx(3.0 - math.sqrt(8.0), rel=1e-12)
    np.testing.assert_allclose(disc9.centre, [0.0, 0.0])


def test_vectorised_evaluation(tilted):
    pts = np.array([[0.0, 0.0], [1.0, 2.0], [-3.0, 0.5]])
    expected = [p @ tilted.P @ p + tilted.q @ p + tilted.r for p in pts]
    np.testing.assert_allclose(tilted(pts), expected, rtol=1e-14)
    assert tilted(pts[1]) == pytest.approx(expected[1], rel=1e-14)


def test_centre_minimises_f_and_schur(tilted):
    c = tilted.centre
    assert tilted(c) == pytest.approx(tilted.schur, rel=1e-12)
    grad = 2 * tilted.P @ c + tilted.q
    np.testing.assert_allclose(grad, 0.0, atol=1e-12)


def test_semi_axes_lie_on_boundary(tilted):
    for level in (-1.0, 0.0, 2.0):
        axes = tilted.semi_axes(level)
        dirs = tilted.axes_directions
        for k in range(2):
            p = tilted.centre + axes[k] * dirs[:, k]
            assert tilted(p) == pytest.approx(level, abs=1e-9)


@pytest.mark.parametrize("low,high", [(-1.0, 0.0), (-3.0, -1.0), (0.0, 5.0)])
def test_metric_gap_matches_brute_force(tilted, low, high):
    inner = tilted.boundary(low, n=4000)
    outer = tilted.boundary(high, n=4000)
    d = np.min(np.linalg.norm(inner[:, None, :] - outer[None, ::4, :], axis=2))
    gap = tilted.metric_gap(low, high)
    assert gap <= d + 1e-9  # it is a lower bound ...
    assert d <= gap * 1.001 + 1e-4  # ... and attained (minor axis), up to the sampling


def test_metric_gap_formula_paper_levels(tilted):
    lam_max = tilted.eigenvalues[-1]
    assert tilted.metric_gap() == pytest.approx(1 / ((tilted.R1 + tilted.R2) * math.sqrt(lam_max)), rel=1e-12)


def test_metric_gap_rejects_bad_levels(tilted):
    with pytest.raises(InvalidArgument, match="low"):
        tilted.metric_gap(0.0, -1.0)


def test_empty_level_set_gives_nan():
    e = Ellipse(np.eye(2), [0.0, 0.0], 1.0)  # f >= 1 everywhere
    assert math.isnan(e.R1)
    assert len(e.boundary(0.0)) == 0


@pytest.mark.parametrize(
    "P,q,r,field",
    [
        ([[1.0, 0.5], [0.4, 1.0]], [0, 0], -1, "P"),  # not symmetric
        ([[1.0, 2.0], [2.0, 1.0]], [0, 0], -1, "P"),  # indefinite
        ([[0.0, 0.0], [0.0, 1.0]], [0, 0], -1, "P"),  # singular
        ([[-1.0, 0.0], [0.0, -1.0]], [0, 0], -1, "P"),  # negative definite
        ([[math.nan, 0.0], [0.0, 1.0]], [0, 0], -1, "P"),
        ([[1.0, 0.0], [0.0, 1.0]], [math.inf, 0], -1, "q"),
        ([[1.0, 0.0], [0.0, 1.0]], [0, 0], math.nan, "r"),
        ([[1.0, 0.0], [0.0, 1.0]], [0, 0, 0], -1, "q"),
        ([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], [0, 0], -1, "P"),
        ([[1e13, 0.0], [0.0, 1.0]], [0, 0], -1, "P"),
    ],
)
def test_bad_coefficients_raise_naming_field(P, q, r, field):
    with pytest.raises(InvalidArgument) as info:
        Ellipse(P, q, r)
    assert info.value.field == field


def test_nearly_singular_but_positive_definite_is_decided_exactly():
    # det = 1*1 - (1 - 2^-52)^2 > 0 exactly, although tiny.
    a = 1.0 - 2.0**-52
    Ellipse([[1.0, a], [a, 1.0]], [0, 0], -1.0)
    with pytest.raises(InvalidArgument):
        Ellipse([[1.0, 1.0], [1.0, 1.0]], [0, 0], -1.0)


def test_transformed_matches_change_of_frame(tilted):
    moved = tilted.transformed(3.0, -1.0, 0.7)
    c, s = np.cos(0.7), np.sin(0.7)
    R = np.array([[c, -s], [s, c]])
    local = np.random.default_rng(0).normal(size=(50, 2)) * 3
    world = local @ R.T + [3.0, -1.0]
    np.testing.assert_allclose(moved(world), tilted(local), rtol=1e-12, atol=1e-10)
    assert moved.metric_gap() == pytest.approx(tilted.metric_gap(), rel=1e-12)
