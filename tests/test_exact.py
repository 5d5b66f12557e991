"""Rigorous arithmetic: the float filter never decides a sign wrongly; adversarial points near a level set."""

from fractions import Fraction

import numpy as np

from rawsafe.core import exact


def exact_f(P, q, r, x, y):
    F = [Fraction(float(v)) for v in (P[0, 0], P[0, 1], P[1, 1], q[0], q[1], r)]
    return exact.quadric_value(*F, Fraction(float(x)), Fraction(float(y)))


def adversarial_case():
    """f(x, 0) = (x - a)^2 - 1 expanded: x^2 - 2 a x + a^2 - 1, with a = 9999.

    Near x = a + 1 the terms are ~1e8 while f is ~1e-12: plain float evaluation
    has an error of ~1e-8 and gets the sign wrong on many consecutive doubles.
    """
    a = 9999.0
    P = np.eye(2)
    q = np.array([-2 * a, 0.0])
    r = a * a - 1.0  # exact in double
    x0 = a + 1.0
    xs = [x0]
    for _ in range(200):
        xs.append(np.nextafter(xs[-1], np.inf))
    x = x0
    for _ in range(200):
        x = np.nextafter(x, -np.inf)
        xs.append(x)
    pts = np.array([[x, 0.0] for x in xs])
    return P, q, r, pts


def test_plain_float_gets_signs_wrong_here():
    P, q, r, pts = adversarial_case()
    plain = np.sign(pts[:, 0] ** 2 * P[0, 0] + q[0] * pts[:, 0] + r)
    truth = np.array([np.sign(float(exact_f(P, q, r, x, y))) for x, y in pts])
    assert (plain != truth).sum() > 50  # the case is really adversarial


def test_filtered_sign_is_always_exact_and_says_so():
    P, q, r, pts = adversarial_case()
    values, signs, exact_used = exact.quadric_sign(P, q, r, pts, 0.0)
    truth = np.array([np.sign(exact_f(P, q, r, x, y)) for x, y in pts])
    np.testing.assert_array_equal(signs, truth)
    assert exact_used.sum() > 50
    assert (truth == 0).sum() == 1  # x = a + 1 lies exactly on the level set


def test_filter_decides_easy_points_without_fallback():
    P, q, r = np.eye(2), np.zeros(2), -1.0
    pts = np.array([[0.0, 0.0], [2.0, 0.0], [0.5, 0.5]])
    _, signs, exact_used = exact.quadric_sign(P, q, r, pts, 0.0)
    np.testing.assert_array_equal(signs, [-1, 1, -1])
    assert not exact_used.any()


def test_levels_other_than_zero():
    P, q, r = np.eye(2), np.zeros(2), -1.0
    pts = np.array([[1.0, 0.0], [0.0, 0.0]])
    _, signs, _ = exact.quadric_sign(P, q, r, pts, -1.0)
    np.testing.assert_array_equal(signs, [1, 0])  # f = 0 > -1; f = -1 == -1 exactly


def test_polynomial_decisions():
    half = Fraction(1, 2)
    # p(u) = u - 1 <= 0 on [0, 1/2]
    assert exact.polynomial_nonpositive([Fraction(-1), Fraction(1)], half)
    # p(u) = -(u - 1/4)^2 touches 0 at a dyadic point: subdivision lands on it, p <= 0 holds
    c = [Fraction(-1, 16), Fraction(1, 2), Fraction(-1)]
    assert exact._bernstein_nonpositive(c, half) is True
    # p(u) = -(u - 1/3)^2 touches 0 where no subdivision lands: Bernstein cannot decide, Sturm does
    c = [Fraction(-1, 9), Fraction(2, 3), Fraction(-1)]
    assert exact._bernstein_nonpositive(c, half) is None
    assert exact.polynomial_nonpositive(c, half) and exact._sturm_nonpositive(c, half)
    # the same touching maximum raised by 2^-200 is > 0 there: unsafe, by both
    c2 = [c[0] + Fraction(1, 2**200), c[1], c[2]]
    assert not exact.polynomial_nonpositive(c2, half) and not exact._sturm_nonpositive(c2, half)
    # p(u) = -(u - 1/4)^2 + 1/1000 > 0 near 1/4 while both endpoints are < 0
    c = [Fraction(-1, 16) + Fraction(1, 1000), Fraction(1, 2), Fraction(-1)]
    assert exact._bernstein_nonpositive(c, half) is False and not exact._sturm_nonpositive(c, half)
    # strictly negative quartic with a positive-looking power basis
    c = [Fraction(-1), Fraction(3), Fraction(-3), Fraction(0), Fraction(0)]
    assert exact.polynomial_nonpositive(c, Fraction(1))  # -1 + 3u - 3u^2 < 0 for all u
    # a quartic touching 0 twice, -(u - 1/3)^2 (u - 2/3)^2, and the zero polynomial
    t1, t2 = Fraction(1, 3), Fraction(2, 3)
    quartic = [-(t1 * t2) ** 2, 2 * t1 * t2 * (t1 + t2), -((t1 + t2) ** 2 + 2 * t1 * t2), 2 * (t1 + t2), Fraction(-1)]
    assert exact._bernstein_nonpositive(quartic, Fraction(1)) is None
    assert exact.polynomial_nonpositive(quartic, Fraction(1))
    assert exact.polynomial_nonpositive([Fraction(0)] * 5, Fraction(1))


def test_filtered_matrix_and_gap_checks_fall_back_on_the_boundary():
    """P = I (det(P - I) = 0) and Lambda = -1 exactly: the float bound cannot decide, rationals do."""
    import math

    from rawsafe import Ellipse
    from rawsafe.core.checks import _ellipse_check, _gap_check

    on = Ellipse([[1.0, 0.0], [0.0, 1.0]], [0.0, 0.0], -1.0)
    assert _ellipse_check(on).passed and _ellipse_check(on).exact
    assert _gap_check(on).passed and _gap_check(on).exact
    above = Ellipse([[1.0, 0.0], [0.0, 1.0]], [0.0, 0.0], math.nextafter(-1.0, 0.0))  # Lambda just above -1
    assert not _gap_check(above).passed
    skew = Ellipse([[2.0, 1.0], [1.0, 2.0]], [0.0, 0.0], -5.0)   # det(P - I) = 0 with P != I
    assert _ellipse_check(skew).passed and _ellipse_check(skew).exact
    tilt = Ellipse([[2.0, math.nextafter(1.0, 2.0)], [math.nextafter(1.0, 2.0), 2.0]], [0.0, 0.0], -5.0)
    assert not _ellipse_check(tilt).passed                           # det(P - I) < 0 by ~2e-16
    easy = Ellipse([[3.0, 0.5], [0.5, 2.0]], [0.1, -0.2], -9.0)
    assert _ellipse_check(easy).passed and not _ellipse_check(easy).exact and not _gap_check(easy).exact


def test_schur_gap_has_the_sign_of_lambda_minus_level():
    rng = np.random.default_rng(3)
    for _ in range(300):
        A = rng.normal(size=(2, 2))
        P = A @ A.T + 0.1 * np.eye(2)
        q, r, level = rng.normal(size=2) * 3, float(rng.normal() * 5), float(rng.choice([-1.0, 0.0, 2.5]))
        F = [Fraction(float(v)) for v in (P[0, 0], P[0, 1], P[1, 1], q[0], q[1], r)]
        lam = exact.schur_offset(*F)
        assert np.sign(exact.schur_gap(*F, Fraction(level))) == np.sign(lam - Fraction(level))


def test_ellipse_positive_definiteness_is_decided_exactly_near_singular():
    import math

    import pytest

    from rawsafe import Ellipse, InvalidArgument

    with pytest.raises(InvalidArgument, match="positive definite"):
        Ellipse([[1.0, 1.0], [1.0, 1.0]], [0.0, 0.0], -1.0)               # det = 0
    Ellipse([[1.0, 1.0], [1.0, math.nextafter(1.0, 2.0)]], [0.0, 0.0], -1.0)  # det = 2^-52 > 0
    with pytest.raises(InvalidArgument, match="positive definite"):
        Ellipse([[1.0, math.nextafter(1.0, 2.0)], [math.nextafter(1.0, 2.0), 1.0]], [0.0, 0.0], -1.0)


class Counted:
    """A formula evaluated on max(|input|, 1): ``m`` is its value M, ``products`` its multiplications
    (the quantities of the underflow bound in rawsafe.core.exact's docstring)."""

    def __init__(self, m, products=0):
        self.m, self.products = m, products

    @staticmethod
    def lift(v):
        return v if isinstance(v, Counted) else Counted(max(abs(Fraction(v)), Fraction(1)))

    def __add__(self, other):
        other = Counted.lift(other)
        return Counted(self.m + other.m, self.products + other.products)

    __radd__ = __sub__ = __rsub__ = __add__

    def __mul__(self, other):
        other = Counted.lift(other)
        return Counted(self.m * other.m, self.products + other.products + 1)

    __rmul__ = __mul__

    def __neg__(self):
        return self

    __abs__ = __neg__


def test_every_filtered_formula_keeps_the_underflow_bound_on_the_input_domain():
    """2 n UNDERFLOW_UNIT M <= UNDERFLOW_SLACK for each formula the filters evaluate, with every input at the
    extreme of the trusted core's domain: coordinates (world vertices, arc centres, offsets from them) up
    to 5 MAX_COORDINATE_M, coefficients up to MAX_COEFFICIENT, half-angle tangents and directions up to 1."""
    from rawsafe.tolerances import MAX_COEFFICIENT, MAX_COORDINATE_M

    c, x, one = Counted.lift(MAX_COEFFICIENT), Counted.lift(5 * MAX_COORDINATE_M), Counted.lift(1.0)
    P, q = ((c, c), (None, c)), (c, c)
    formulas = {
        "quadric - level": exact.quadric_value(c, c, c, c, c, c, x, x) + one,
        "det(P - shift I)": (c + one) * (c + one) + c * c,
        "schur gap": exact.schur_gap(c, c, c, c, c, c, one),
        "schur gap magnitude": exact.schur_gap_magnitude(c, c, c, c, c, c, one),
        "line end": (lambda a, b, k: a * x * x + b * x + k)(*exact.line_coefficients(P, q, c, (x, x), (one, one))),
    }
    for name, k in enumerate(exact.bernstein12(exact.arc_quartic(exact.arc_quadratic_form(P, q, c, (x, x), (x, x),
                                                                                             one)), one)):
        formulas[f"arc Bernstein coefficient {name}"] = k
    for name, k in enumerate(exact.bernstein12(exact.arc_quartic_magnitude(P, q, c, (x, x), (x, x)), one)):
        formulas[f"arc Bernstein magnitude {name}"] = k
    for name, f in formulas.items():
        assert f.m <= Fraction(exact.MAX_FILTER_MAGNITUDE), name
        assert f.products <= exact.MAX_FILTER_PRODUCTS, name
    bound = 2 * exact.MAX_FILTER_PRODUCTS * Fraction(exact.UNDERFLOW_UNIT) * Fraction(exact.MAX_FILTER_MAGNITUDE)
    assert bound < Fraction(exact.UNDERFLOW_SLACK)


def test_subnormal_coefficients_are_decided_in_rationals():
    """Issue reproducer: with P = 3 * 2^-1074 I the products underflow; the float bound alone said 'safe'."""
    from rawsafe import Ellipse, Footprint, Pose, check_step, check_transition

    t, x = 2.0**-1074, 9999.75
    e = Ellipse([[3 * t, 0], [0, 3 * t]], [0, 0], -(3 * t * x * x) - 2500 * t)
    fp = Footprint([[x, 0], [x - 1, 0.5], [x - 1, -0.5]])
    v = check_transition(e, e, fp, Pose(0, 0, 0))
    truth = [exact_f(e.P, e.q, e.r, *p) for p in fp.vertices]
    assert not v.safe and truth[0] > 0
    current = v.check("next_footprint_in_current")
    assert current.exact and "decided exactly" in current.detail
    tiny = Ellipse([[1e-170, 0], [0, 1e-170]], [0, 0], -1)   # det P underflows to 0 in floats
    verdict = check_step(tiny, Footprint.square(1.0), Pose(0, 0, 0), [])
    assert not verdict.safe and not verdict.check("ellipse_well_formed").passed


def test_tan_upper_is_the_smallest_double_above_the_series_bound():
    """tan_upper against its specification evaluated in Fractions: U is the smallest double >= S(x) / C(x),
    x the double at or just above the argument; and U >= tan x."""
    import math
    from fractions import Fraction
    from math import factorial

    rng = np.random.default_rng(8)
    n = exact.SERIES_TERMS
    args = [Fraction(float(v)) * Fraction(1, int(d)) for v, d in zip(rng.uniform(0, 1, 300),
                                                                      rng.choice([1, 3, 20, 10**9], 300), strict=True)]
    for x_exact in args + [Fraction(1), Fraction(1, 2**60)]:
        x = Fraction(float(x_exact)) if Fraction(float(x_exact)) >= x_exact else \
            Fraction(math.nextafter(float(x_exact), math.inf))
        S = sum(Fraction((-1) ** i, factorial(2 * i + 1)) * x ** (2 * i + 1) for i in range(n))
        C = sum(Fraction((-1) ** i, factorial(2 * i)) * x ** (2 * i) for i in range(n + 1))
        u = exact.tan_upper(x_exact)
        assert Fraction(u) >= S / C > Fraction(math.nextafter(u, 0.0)), x_exact
        assert u >= math.tan(float(x))
