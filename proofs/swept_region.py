"""Claim: the polygons of rawsafe.core.sweep cover the region the body sweeps.

A point p rotated about c by psi in [0, phi], 0 < phi < pi, stays in the triangle (p, p', t) with
p' its rotation by phi and t = c + (p + p' - 2c) / (1 + cos phi) (``sweep.tangent_point``), where
the tangents at p and p' meet.  By rotation, scaling and translation take c = 0, p = (1, 0); with
u = tan(psi / 2) and v = tan(phi / 2) the arc point is ((1 - u^2), 2u) / (1 + u^2), p' =
((1 - v^2), 2v) / (1 + v^2) and t = (1, v).  Solving for its barycentric weights (a, b, g) and
writing u = v w / (1 + w), w >= 0 (so 0 <= u <= v), each weight is a quotient of polynomials with
nonnegative coefficients in v > 0, w >= 0.  A convex body at any angle is the hull of its vertices
there, so it lies in the hull of the vertices' triangles; a translated body sweeps exactly the
hull of its two copies (Minkowski sum with a segment).
"""

from __future__ import annotations

from collections.abc import Callable

import sympy as sp

from rawsafe.core import sweep

from ._core import Claim, require_identity, require_nonnegative


def check(tangent: Callable = sweep.tangent_point) -> None:
    v = sp.Symbol("v", positive=True)
    w = sp.Symbol("w", nonnegative=True)
    u = v * w / (1 + w)                                   # 0 <= u <= v: psi in [0, phi]
    point = sp.Matrix([(1 - u**2) / (1 + u**2), 2 * u / (1 + u**2)])
    cos_phi, sin_phi = (1 - v**2) / (1 + v**2), 2 * v / (1 + v**2)
    p0, p1 = sp.Matrix([1, 0]), sp.Matrix([cos_phi, sin_phi])
    t = sp.Matrix(tangent((0, 0), (1, 0), (cos_phi, sin_phi), cos_phi))
    require_identity(sp.simplify(t[0]), 1, "the tangents at p and p' meet at x = 1")
    require_identity(sp.simplify(t[1]), v, "... and y = tan(phi / 2)")
    a, b, g = sp.symbols("a b g")
    sol = sp.solve([a * p0[i] + b * p1[i] + g * t[i] - point[i] for i in range(2)] + [a + b + g - 1], [a, b, g],
                   dict=True)[0]
    for name, weight in (("a", sol[a]), ("b", sol[b]), ("g", sol[g])):
        require_nonnegative(sp.factor(sp.simplify(weight)), f"barycentric weight {name} of the arc point")


CLAIM = Claim(
    name="swept_region",
    statement="A rotating point stays in the triangle of its two positions and their tangents' meeting point, "
              "so the sweep polygons cover the swept body.",
    symbols="c + R(psi) d in conv{p, p', c + (p + p' - 2c)/(1 + cos phi)} for 0 <= psi <= phi < pi",
    check=check,
    assumptions=("0 < phi < pi", "the body is convex (the hull of its vertices)"),
)
