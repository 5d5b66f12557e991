"""Exact formulas and filtered exact predicates (the rigorous-arithmetic core).

Formulas are written once with ``+ - * /`` only, so the same function runs on
floats, numpy arrays, :class:`fractions.Fraction` and sympy symbols; the proofs
in ``proofs/`` import these very functions.

Filtered predicates decide the sign of a polynomial expression of doubles.  The fast path
evaluates it in floating point with a proven error bound, and where the bound cannot decide
the sign the expression is re-evaluated exactly on Fractions (every double is a rational).

**The error model** (Higham, *Accuracy and Stability of Numerical Algorithms*, §2.2 with
gradual underflow): fl(a + b) = (a + b)(1 + d) and fl(a * b) = a b (1 + d) + e with
|d| <= u = 2**-53 and |e| <= UNDERFLOW_UNIT = 2**-1075 (sums of doubles are exact when they
underflow, products are not).  For an expression tree of + and * (subtraction counts as
addition) with at most k rounded operations on any path, n products, value E, float value
fl(E), value A on the absolute values of the inputs and value M on max(|input|, 1):

    |fl(E) - E| <= gamma_k * A + 2 n * UNDERFLOW_UNIT * M,        gamma_k = k u / (1 - k u).

(Induction over the tree: a sum adds its children's errors and one relative rounding; a
product's underflow terms are multiplied by the other factor, bounded by its M >= 1, and
a new one of at most UNDERFLOW_UNIT <= UNDERFLOW_UNIT * M is added; the factor 2 covers the
(1 + u)^k growth of these terms.)  On the input domain of the trusted core (|coordinates| <=
MAX_COORDINATE_M, |coefficients| <= MAX_COEFFICIENT, half-angle tangents <= 1) every formula
filtered here has M <= MAX_FILTER_MAGNITUDE and n <= MAX_FILTER_PRODUCTS, so the underflow
term is below UNDERFLOW_SLACK; ``tests/test_exact.py`` evaluates each formula on counting
numbers at the domain's extremes and checks both bounds.  No overflow can occur there.
Callers learn which path decided.

**Arcs** need a rigorous tangent: :func:`half_angle_upper` returns a double U >= tan(theta /
(2 n)) for the exact rational theta = L / rho of two doubles, from the alternating sine and
cosine series (proofs/arc_cover.py), so n rotations by 2 atan(U) cover the driven arc.  And an
exact decision that never gives up: :func:`polynomial_nonpositive` (Bernstein subdivision,
then Sturm sequences where a maximum touches 0).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from fractions import Fraction
from math import comb, factorial
from typing import Any

import numpy as np

UNIT_ROUNDOFF = 2.0**-53
#: largest absolute error of one rounded product in gradual underflow: half the smallest subnormal
UNDERFLOW_UNIT = 2.0**-1075
#: absolute slack of every filtered sign: values this small are decided in rationals instead
UNDERFLOW_SLACK = 2.0**-900
#: what the domain bounds give for the filtered formulas (checked by tests/test_exact.py), and the
#: bound they must keep: 2 * MAX_FILTER_PRODUCTS * UNDERFLOW_UNIT * MAX_FILTER_MAGNITUDE < UNDERFLOW_SLACK
MAX_FILTER_MAGNITUDE = 2.0**140
MAX_FILTER_PRODUCTS = 256
#: Bernstein subdivision depth before an undecided arc goes to the Sturm decision (a maximum of f
#: that touches 0 is never decided by subdivision)
BERNSTEIN_DEPTH = 24
#: Terms of the sine and cosine series behind :func:`half_angle_upper`: sin up to x^(2 SERIES_TERMS - 1)
#: (a + term), cos up to x^(2 SERIES_TERMS) (a - term); the next term is < 1e-22 for x <= 1
SERIES_TERMS = 11


def gamma(k: int) -> float:
    """Higham's gamma_k = k u / (1 - k u), rounded up generously."""
    return (k * UNIT_ROUNDOFF / (1.0 - k * UNIT_ROUNDOFF)) * (1.0 + 8 * UNIT_ROUNDOFF)


# --------------------------------------------------------------------------- formulas
def quadric_value(p11: Any, p12: Any, p22: Any, q1: Any, q2: Any, r: Any, x: Any, y: Any) -> Any:
    """f(x, y) = p11 x^2 + 2 p12 x y + p22 y^2 + q1 x + q2 y + r (paper §IV-B).

    Only + and *: the absolute-value evaluation bounds the rounding error; at most
    9 rounded operations lie on any path (3 products, 6 sums).
    """
    return p11 * x * x + 2 * p12 * x * y + p22 * y * y + q1 * x + q2 * y + r


QUADRIC_DEPTH = 12  # >= 9 rounded operations per path, plus the subtracted level


def det2(p11: Any, p12: Any, p22: Any) -> Any:
    """det P for P = [[p11, p12], [p12, p22]]."""
    return p11 * p22 - p12 * p12


def schur_offset(p11: Any, p12: Any, p22: Any, q1: Any, q2: Any, r: Any) -> Any:
    """Lambda = r - q^T P^{-1} q / 4, the value of f at its centre (paper eq. (lambda)).

    f(x) = (x - c)^T P (x - c) + Lambda with c = -P^{-1} q / 2 (proofs/congruence).
    """
    adj = p22 * q1 * q1 - 2 * p12 * q1 * q2 + p11 * q2 * q2  # q^T adj(P) q
    return r - adj / (4 * det2(p11, p12, p22))


def line_coefficients(P: Any, q: Any, r: Any, w: Any, d: Any) -> tuple[Any, Any, Any]:
    """(a, b, c) with f(w + s d) = a s^2 + b s + c along a straight motion.

    a = d^T P d,  b = (2 P w + q) . d,  c = f(w).  For P > 0 and d != 0, a > 0:
    f is convex in s and its maximum over an interval sits at an endpoint.
    """
    (p11, p12), (_, p22) = P
    a = p11 * d[0] * d[0] + 2 * p12 * d[0] * d[1] + p22 * d[1] * d[1]
    g0 = 2 * (p11 * w[0] + p12 * w[1]) + q[0]
    g1 = 2 * (p12 * w[0] + p22 * w[1]) + q[1]
    b = g0 * d[0] + g1 * d[1]
    c = quadric_value(p11, p12, p22, q[0], q[1], r, w[0], w[1])
    return a, b, c


def arc_quadratic_form(P: Any, q: Any, r: Any, centre: Any, d: Any, sigma: Any) -> tuple[Any, ...]:
    """(a11, a12, a22, b1, b2, c0) of f along a rotation about ``centre``.

    A point at ``centre + d`` rotated by the angle sigma*psi (sigma = +1
    counter-clockwise, -1 clockwise) is centre + cos(psi) e1 + sin(psi) e2 with
    e1 = d, e2 = sigma J d, J = rotation by +90 deg.  Then
    f = a11 cos^2 + 2 a12 cos sin + a22 sin^2 + b1 cos + b2 sin + c0 with
    a_ij = e_i^T P e_j, b_i = (2 P centre + q) . e_i, c0 = f(centre).
    """
    (p11, p12), (_, p22) = P
    e1 = (d[0], d[1])
    e2 = (-sigma * d[1], sigma * d[0])

    def form(u: Sequence[Any], v: Sequence[Any]) -> Any:
        return p11 * u[0] * v[0] + p12 * (u[0] * v[1] + u[1] * v[0]) + p22 * u[1] * v[1]

    g0 = 2 * (p11 * centre[0] + p12 * centre[1]) + q[0]
    g1 = 2 * (p12 * centre[0] + p22 * centre[1]) + q[1]
    c0 = quadric_value(p11, p12, p22, q[0], q[1], r, centre[0], centre[1])
    return (form(e1, e1), form(e1, e2), form(e2, e2),
            g0 * e1[0] + g1 * e1[1], g0 * e2[0] + g1 * e2[1], c0)


def arc_coefficients(P: Any, q: Any, r: Any, centre: Any, d: Any, sigma: Any) -> tuple[Any, ...]:
    """(A0, A1, B1, A2, B2): f(psi) = A0 + A1 cos psi + B1 sin psi + A2 cos 2psi + B2 sin 2psi.

    The trigonometric polynomial of degree 2 that f follows along an arc
    (monitor check f; proved in proofs/motion_segments.py).
    """
    a11, a12, a22, b1, b2, c0 = arc_quadratic_form(P, q, r, centre, d, sigma)
    return ((a11 + a22) / 2 + c0, b1, b2, (a11 - a22) / 2, a12)


def arc_quartic(form: Sequence[Any]) -> tuple[Any, Any, Any, Any, Any]:
    """Power-basis coefficients (k0..k4) of (1 + u^2)^2 f with u = tan(psi / 2).

    cos psi = (1 - u^2)/(1 + u^2), sin psi = 2u/(1 + u^2); (1 + u^2)^2 > 0, so
    the quartic has the sign of f for every psi in (-pi, pi).
    """
    a11, a12, a22, b1, b2, c0 = form
    return (a11 + b1 + c0, 4 * a12 + 2 * b2, -2 * a11 + 4 * a22 + 2 * c0, -4 * a12 + 2 * b2, a11 - b1 + c0)


def bernstein12(k: Sequence[Any], U: Any) -> tuple[Any, Any, Any, Any, Any]:
    """12 x the Bernstein coefficients on [0, U] of the quartic sum_i k_i u^i (weights C(j,i)/C(4,i)
    times 12 are integers, so floats carry no rounded constant).  All <= 0 => the quartic is <= 0 on
    [0, U] (convex-hull property) - the first test of ``bernstein_max_nonpositive``."""
    s0, s1, s2, s3, s4 = k[0], k[1] * U, k[2] * U * U, k[3] * U * U * U, k[4] * U * U * U * U
    return (12 * s0, 12 * s0 + 3 * s1, 12 * s0 + 6 * s1 + 2 * s2, 12 * s0 + 9 * s1 + 6 * s2 + 3 * s3,
            12 * (s0 + s1 + s2 + s3 + s4))


def arc_quartic_magnitude(P: Any, q: Any, r: Any, centre: Any, w: Any) -> tuple[Any, ...]:
    """``arc_quartic(arc_quadratic_form(P, q, r, centre, w - centre, sigma))`` with every input replaced by
    its absolute value and every subtraction by an addition: the rounding-error scale of its float
    evaluation (Higham §3.1).  Depth: d = w - c 1, e2 = sigma d 2, forms 7, b 6, c0 9, quartic 11."""
    (p11, p12), (_, p22) = P
    a11_, a12_, a22_ = abs(p11), abs(p12), abs(p22)
    d0, d1 = abs(w[0]) + abs(centre[0]), abs(w[1]) + abs(centre[1])     # |e1| = (d0, d1), |e2| = (d1, d0)
    c0, c1 = abs(centre[0]), abs(centre[1])

    def form(u0: Any, u1: Any, v0: Any, v1: Any) -> Any:
        return a11_ * u0 * v0 + a12_ * (u0 * v1 + u1 * v0) + a22_ * u1 * v1

    g0 = 2 * (a11_ * c0 + a12_ * c1) + abs(q[0])
    g1 = 2 * (a12_ * c0 + a22_ * c1) + abs(q[1])
    f0 = quadric_value(a11_, a12_, a22_, abs(q[0]), abs(q[1]), abs(r), c0, c1)
    a11, a12, a22 = form(d0, d1, d0, d1), form(d0, d1, d1, d0), form(d1, d0, d1, d0)
    b1, b2 = g0 * d0 + g1 * d1, g0 * d1 + g1 * d0
    return (a11 + b1 + f0, 4 * a12 + 2 * b2, 2 * a11 + 4 * a22 + 2 * f0, 4 * a12 + 2 * b2, a11 + b1 + f0)


ARC_BERNSTEIN_DEPTH = 24   # quartic 11, k_i U U U U left to right 15, integer combination 17, + slack


# --------------------------------------------------------------------------- predicates
def quadric_sign(P: np.ndarray, q: np.ndarray, r: float, points: np.ndarray, level: float
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact sign of f(x) - level at each point, float-filtered.

    Returns ``(values, signs, exact_used)``: values of f (for margins; the exact value rounded to a
    double where rationals decided, so a margin never contradicts its sign), the exact signs of
    f - level in {-1, 0, +1}, and a mask of the points the float filter could not decide.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    x, y = pts[:, 0], pts[:, 1]
    p11, p12, p22 = float(P[0, 0]), float(P[0, 1]), float(P[1, 1])
    q1, q2 = float(q[0]), float(q[1])
    values = quadric_value(p11, p12, p22, q1, q2, float(r), x, y)
    shifted = values - level
    ax, ay = np.abs(x), np.abs(y)
    mag = quadric_value(abs(p11), abs(p12), abs(p22), abs(q1), abs(q2), abs(float(r)), ax, ay) + abs(level)
    signs = filtered_sign(shifted, mag, QUADRIC_DEPTH).astype(np.int8)
    undecided = signs == 0
    if undecided.any():
        F = [Fraction(v) for v in (p11, p12, p22, q1, q2, float(r))]
        lv = Fraction(level)
        values = np.array(values, dtype=float)
        for i in np.flatnonzero(undecided):
            v = quadric_value(*F, Fraction(float(x[i])), Fraction(float(y[i])))
            signs[i] = fraction_sign(v - lv)
            values[i] = float(v)
    return values, signs, undecided


def filtered_sign(value: Any, magnitude: Any, depth: int) -> Any:
    """Sign of an expression from its float value and its absolute-value evaluation: +1 / -1 where the
    error bound gamma_depth * magnitude cannot reach the value, 0 where the caller must decide exactly.
    ``depth`` must be at least the rounded operations on any path (+1 for rounding the magnitude)."""
    err = gamma(depth) * magnitude + UNDERFLOW_SLACK
    return np.where(value > err, 1, np.where(value < -err, -1, 0))


#: rounded operations per path, counted in the formulas below, plus slack
DET2_DEPTH = 8           # (p11 - s)(p22 - s) - p12^2: 3
SCHUR_GAP_DEPTH = 10     # 4 det(P)(r - level) - q^T adj(P) q: 6
LINE_END_DEPTH = 14      # a L^2 + b L + c with line_coefficients: 10


def det2_sign(p11: float, p12: float, p22: float, shift: float = 0.0) -> tuple[int, bool]:
    """Sign of det(P - shift I) for doubles p11, p12, p22 (shift 0 or 1), and whether rationals decided it."""
    value = (p11 - shift) * (p22 - shift) - p12 * p12
    sign = int(filtered_sign(value, (abs(p11) + shift) * (abs(p22) + shift) + p12 * p12, DET2_DEPTH))
    if sign:
        return sign, False
    F11, F12, F22, S = (Fraction(v) for v in (p11, p12, p22, shift))
    return fraction_sign(det2(F11 - S, F12, F22 - S)), True


def schur_gap(p11: Any, p12: Any, p22: Any, q1: Any, q2: Any, r: Any, level: Any) -> Any:
    """4 det(P) (r - level) - q^T adj(P) q: for det P > 0 it has the sign of Lambda - level
    (Lambda = r - q^T P^-1 q / 4 = schur_offset), without a division."""
    return 4 * det2(p11, p12, p22) * (r - level) - (p22 * q1 * q1 - 2 * p12 * q1 * q2 + p11 * q2 * q2)


def schur_gap_magnitude(p11: Any, p12: Any, p22: Any, q1: Any, q2: Any, r: Any, level: Any) -> Any:
    """``schur_gap`` on absolute values (its rounding-error scale)."""
    a11, a12, a22, b1, b2 = abs(p11), abs(p12), abs(p22), abs(q1), abs(q2)
    return 4 * (a11 * a22 + a12 * a12) * (abs(r) + abs(level)) + (a22 * b1 * b1 + 2 * a12 * b1 * b2 + a11 * b2 * b2)


def fraction_sign(v: Fraction) -> int:
    return (v > 0) - (v < 0)


def polynomial_nonpositive(coeffs: Sequence[Fraction], upper: Fraction) -> bool:
    """Exactly: is p(u) = sum_i coeffs[i] u^i <= 0 for every u in [0, upper]?  (upper >= 0)

    Bernstein form on [0, upper] first (convex-hull property: min b_k <= p <= max b_k), halved by de
    Casteljau while undecided, up to BERNSTEIN_DEPTH; what that leaves (a maximum touching 0) is
    decided by Sturm sequences (:func:`_sturm_nonpositive`).
    """
    verdict = _bernstein_nonpositive(coeffs, Fraction(upper))
    return _sturm_nonpositive(coeffs, Fraction(upper)) if verdict is None else verdict


def _bernstein_nonpositive(coeffs: Sequence[Fraction], upper: Fraction) -> bool | None:
    """True (p <= 0 on [0, upper]), False (an endpoint of a sub-interval, an actual value of p, is > 0),
    or None (undecided at BERNSTEIN_DEPTH)."""
    n = len(coeffs) - 1
    scaled = [Fraction(c) * upper ** i for i, c in enumerate(coeffs)]
    first = [sum((Fraction(comb(k, i), comb(n, i)) * scaled[i] for i in range(k + 1)), Fraction(0))
             for k in range(n + 1)]
    stack = [(first, 0)]
    undecided = False
    while stack:
        b, depth = stack.pop()
        if b[0] > 0 or b[-1] > 0:
            return False
        if max(b) <= 0:
            continue
        if depth >= BERNSTEIN_DEPTH:
            undecided = True
            continue
        left, right = _de_casteljau_halves(b)
        stack.append((right, depth + 1))
        stack.append((left, depth + 1))
    return None if undecided else True


def _de_casteljau_halves(b: list[Fraction]) -> tuple[list[Fraction], list[Fraction]]:
    left, right = [b[0]], [b[-1]]
    row = list(b)
    while len(row) > 1:
        row = [(row[i] + row[i + 1]) / 2 for i in range(len(row) - 1)]
        left.append(row[0])
        right.append(row[-1])
    return left, right[::-1]


# --------------------------------------------------------------------------- Sturm sequences
def _trim(p: list[Fraction]) -> list[Fraction]:
    while p and p[-1] == 0:
        p = p[:-1]
    return p


def _evaluate(p: Sequence[Fraction], x: Fraction) -> Fraction:
    v = Fraction(0)
    for c in reversed(p):
        v = v * x + c
    return v


def _remainder(a: list[Fraction], b: list[Fraction]) -> list[Fraction]:
    """a mod b (coefficients low to high; b non-zero)."""
    a = list(a)
    while len(a) >= len(b):
        k, shift = a[-1] / b[-1], len(a) - len(b)
        for i, c in enumerate(b):
            a[shift + i] -= k * c
        a = _trim(a[:-1])
    return a


def _quotient(a: list[Fraction], b: list[Fraction]) -> list[Fraction]:
    """a / b for b dividing a exactly."""
    a, out = list(a), [Fraction(0)] * (len(a) - len(b) + 1)
    while len(a) >= len(b) and a:
        k, shift = a[-1] / b[-1], len(a) - len(b)
        out[shift] = k
        for i, c in enumerate(b):
            a[shift + i] -= k * c
        a = _trim(a[:-1])
    return out


def _derivative(p: list[Fraction]) -> list[Fraction]:
    return _trim([i * c for i, c in enumerate(p)][1:])


def _sturm_nonpositive(coeffs: Sequence[Fraction], upper: Fraction) -> bool:
    """p <= 0 on [0, upper], decided exactly: p is non-zero with one sign on each open interval between
    consecutive distinct real roots, so it suffices to find one sample point in each such interval.
    The distinct roots are those of the square-free part s = p / gcd(p, p'); Sturm's theorem counts
    them in (a, b] as V(a) - V(b) (sign variations of s's Sturm chain), and bisection isolates them."""
    p = _trim([Fraction(c) for c in coeffs])
    if not p:
        return True
    if _evaluate(p, Fraction(0)) > 0 or _evaluate(p, upper) > 0:
        return False
    g, h = p, _derivative(p)
    while h:
        g, h = h, _remainder(g, h)
    s = _quotient(p, g) if len(g) > 1 else p          # square-free part: the distinct roots of p
    chain = [s, _derivative(s)]
    while chain[-1] and len(chain[-1]) > 1:
        chain.append([-c for c in _remainder(chain[-2], chain[-1])])
    chain = [c for c in chain if c]

    def variations(x: Fraction) -> int:
        signs = [v for v in (_evaluate(c, x) for c in chain) if v != 0]
        return sum((a > 0) != (b > 0) for a, b in zip(signs, signs[1:], strict=False))

    def sample_left(a: Fraction, b: Fraction) -> Fraction:
        """A point in (a, r) for the one root r of s in (a, b]."""
        while True:
            mid = (a + b) / 2
            if _evaluate(s, mid) == 0:
                return (a + mid) / 2
            if variations(mid) - variations(b) == 1:   # r in (mid, b]: mid lies left of it
                return mid
            b = mid

    samples = []
    stack = [(Fraction(0), upper, variations(Fraction(0)) - variations(upper))]
    while stack:
        a, b, count = stack.pop()
        if count == 0:
            samples.append(b)                          # no root in (a, b]: b is in the interval's component
        elif count == 1:
            samples.append(sample_left(a, b))
            if _evaluate(s, b) != 0:
                samples.append(b)
        else:
            mid = (a + b) / 2
            left = variations(a) - variations(mid)
            stack += [(a, mid, left), (mid, b, count - left)]
    return all(_evaluate(p, x) <= 0 for x in samples)


# --------------------------------------------------------------------------- the arc's half-angle tangent
def half_angle_upper(length: float, radius: float, pieces: int) -> float:
    """The smallest double U >= ``tan_upper`` of the exact theta / (2 pieces), theta = length / radius (two
    doubles): then ``pieces`` rotations by 2 atan(U) cover the rotation by theta.  Requires
    0 <= theta / (2 pieces) <= 1."""
    return tan_upper(Fraction(length) / (Fraction(radius) * 2 * pieces))


def tan_upper(x_exact: Fraction) -> float:
    """A double U >= tan(x) for a rational 0 <= x <= 1, within a few ulps of it.

    With x the double just above x_exact (tan is increasing), sin x <= S(x) = sum_{i <= N-1} (-1)^i
    x^(2i+1) / (2i+1)! and cos x >= C(x) = sum_{i <= N} (-1)^i x^(2i) / (2i)! for 0 <= x <= 1
    (alternating series with decreasing terms, ending on a + and on a - term; proofs/arc_cover.py),
    C(x) > 0, so tan x = sin x / cos x <= S(x) / C(x); U is the smallest double >= that.  With
    x = m / 2^k both series are evaluated in integers (Horner's rule in m^2, the powers of 2^k as shifts),
    and U from Python's correctly rounded integer division, moved up one double if it lies below.
    """
    if x_exact == 0:
        return 0.0
    x = float(x_exact)
    if Fraction(x) < x_exact:
        x = math.nextafter(x, math.inf)
    if not 0 < x <= 1:
        raise ValueError(f"tan_upper needs 0 <= x <= 1, got {x!r}")
    m, two_k = x.as_integer_ratio()                 # x = m / 2^k exactly
    k, n, mm = two_k.bit_length() - 1, SERIES_TERMS, m * m
    sine = 0                                        # S(x) * (2n-1)! * 2^(k (2n-1))
    for i in range(n - 1, -1, -1):
        sine = sine * mm + (_SINE_COEFFICIENTS[i] << (2 * k * (n - 1 - i)))
    sine *= m
    cosine = 0                                      # C(x) * (2n)! * 2^(2nk)
    for i in range(n, -1, -1):
        cosine = cosine * mm + (_COSINE_COEFFICIENTS[i] << (2 * k * (n - i)))
    num = sine * 2 * n << k                         # S / C = num / cosine
    u = num / cosine
    a, b = u.as_integer_ratio()
    if a * cosine < num * b:
        u = math.nextafter(u, math.inf)
    return u


#: (-1)^i (2N-1)! / (2i+1)! and (-1)^i (2N)! / (2i)!: the series of tan_upper in integers
_SINE_COEFFICIENTS = [(-1) ** i * (factorial(2 * SERIES_TERMS - 1) // factorial(2 * i + 1))
                      for i in range(SERIES_TERMS)]
_COSINE_COEFFICIENTS = [(-1) ** i * (factorial(2 * SERIES_TERMS) // factorial(2 * i))
                        for i in range(SERIES_TERMS + 1)]


def fraction_pqr(coefficients: Sequence[float]) -> tuple[tuple, tuple, Fraction]:
    """(P rows, q, r) of (p11, p12, p22, q1, q2, r) as Fractions, in the shape the coefficient formulas
    above take."""
    p11, p12, p22, q1, q2, r = (Fraction(float(v)) for v in coefficients)
    return ((p11, p12), (None, p22)), (q1, q2), r


def to_fractions(values: Any) -> Any:
    """Map a float, a sequence or nested sequence (numpy arrays included) to Fractions, exactly."""
    if isinstance(values, (list, tuple, np.ndarray)):
        return tuple(to_fractions(v) for v in values)
    return Fraction(float(values))
