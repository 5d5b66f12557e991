"""Claim 4: P > 0 iff u11 > 0 and S(u11) > 0; in the robot frame r <= -1, hence Lambda <= -1, R1 >= 1, R2 >= 0.

(i) x^T P x = u11 (x1 + u2 x2 / u11)^2 + S x2^2 (completing the square), so u11 > 0
and S > 0 give P > 0; conversely u11 = e1^T P e1 and S = det P / u11.
(ii) The reference point (the origin) is a convex combination sum w_k X_k of the
corners (w >= 0, sum w = 1) and f is convex (claim 6), so r = f(0) <= sum w_k f(X_k)
<= -1.  (iii) Lambda = r - q^T P^{-1} q / 4 and q^T P^{-1} q = y1^2/u11 + y2^2/S >= 0
(y = L^{-1} q, P = L diag(u11, S) L^T), so Lambda <= r <= -1: R1^2 = -Lambda >= 1
and R2^2 = -Lambda - 1 >= 0.
"""

from __future__ import annotations

import sympy as sp

from ._core import Claim, require_identity, require_nonnegative, require_positive


def check(assume_schur_positive: bool = True) -> None:
    u11 = sp.Symbol("u11", positive=True)
    S = sp.Symbol("S", positive=True) if assume_schur_positive else sp.Symbol("S", real=True)
    u2, x1, x2, q1, q2 = sp.symbols("u2 x1 x2 q1 q2", real=True)
    u22 = S + u2**2 / u11
    quad = u11 * x1**2 + 2 * u2 * x1 * x2 + u22 * x2**2
    square_form = u11 * (x1 + u2 * x2 / u11) ** 2 + S * x2**2
    require_identity(quad, square_form, "x^T P x = u11 (x1 + u2 x2/u11)^2 + S x2^2")
    require_nonnegative(square_form, "x^T P x >= 0")
    require_identity(u11 * u22 - u2**2, u11 * S, "det P = u11 S")
    require_positive(u11 * S, "det P > 0")
    # (iii) q^T P^{-1} q >= 0 through the LDL^T factorisation
    P = sp.Matrix([[u11, u2], [u2, u22]])
    qPq = sp.simplify((sp.Matrix([q1, q2]).T * P.inv() * sp.Matrix([q1, q2]))[0])
    y2 = q2 - u2 * q1 / u11
    require_identity(qPq, q1**2 / u11 + y2**2 / S, "q^T P^-1 q = y1^2/u11 + y2^2/S")
    # (ii)+(iii): r = -1 - delta with delta >= 0 (from the corner constraints and convexity)
    delta = sp.Symbol("delta", nonnegative=True)
    lam = (-1 - delta) - (q1**2 / u11 + y2**2 / S) / 4
    require_nonnegative(-lam - 1, "R2^2 = -Lambda - 1 >= 0, i.e. R1^2 = -Lambda >= 1")
    # the origin is a convex combination of the square's corners (weights 1/4): r is f there
    corners = [(sp.Rational(1, 2), sp.Rational(1, 2)), (-sp.Rational(1, 2), sp.Rational(1, 2)),
               (-sp.Rational(1, 2), -sp.Rational(1, 2)), (sp.Rational(1, 2), -sp.Rational(1, 2))]
    require_identity(sum(c[0] for c in corners) / 4, 0, "origin = mean of the corners (x)")
    require_identity(sum(c[1] for c in corners) / 4, 0, "origin = mean of the corners (y)")


CLAIM = Claim(
    name="positive_radius",
    statement="P > 0 iff u11 > 0 and S(u11) > 0; corners at f <= -1 around the origin give r <= -1, "
              "hence Lambda <= -1, R1 >= 1, R2 >= 0.",
    symbols="x^T P x = u11 (x1 + u2 x2/u11)^2 + S x2^2;  Lambda = r - q^T P^-1 q/4 <= r <= -1",
    check=check,
    assumptions=("u11 > 0", "S(u11) > 0", "the reference point lies in the convex footprint",
                 "r <= -1 from claim 6 (convexity) and the corner constraints"),
)
