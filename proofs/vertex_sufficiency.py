"""Claim 6: for convex f and a convex footprint, max f over the footprint is attained at a vertex.

For weights w_i >= 0 with sum w_i = 1 (any point of the polygon is such a
combination of its vertices), with f(x) = x^T P x + q^T x + r:

    sum_i w_i f(x_i) - f(sum_i w_i x_i) = sum_{i<j} w_i w_j (x_i - x_j)^T P (x_i - x_j) >= 0,

so f(point) <= max_i f(x_i).  Checked symbolically for 3 and 4 vertices (the
identity is the same for every n: both sides are sums over pairs).
"""

from __future__ import annotations

import itertools

import sympy as sp

from ._core import Claim, require_identity, require_nonnegative


def check(n_vertices: tuple[int, ...] = (3, 4), normalise_weights: bool = True) -> None:
    u11, S = sp.symbols("u11 S", positive=True)
    u2, q1, q2, r = sp.symbols("u2 q1 q2 r", real=True)
    u22 = S + u2**2 / u11
    P = sp.Matrix([[u11, u2], [u2, u22]])

    def f(x: sp.Matrix) -> sp.Expr:
        return (x.T * P * x)[0] + q1 * x[0] + q2 * x[1] + r

    for n in n_vertices:
        xs = [sp.Matrix(sp.symbols(f"a{i} b{i}", real=True)) for i in range(n)]
        w = list(sp.symbols(f"w0:{n}", nonnegative=True))
        if normalise_weights:
            w[-1] = 1 - sum(w[:-1])
        mix = sum((w[i] * xs[i] for i in range(n)), sp.zeros(2, 1))
        lhs = sum(w[i] * f(xs[i]) for i in range(n)) - f(mix)
        rhs = sum(w[i] * w[j] * ((xs[i] - xs[j]).T * P * (xs[i] - xs[j]))[0]
                  for i, j in itertools.combinations(range(n), 2))
        require_identity(lhs, rhs, f"Jensen gap identity, {n} vertices")
    d1, d2 = sp.symbols("d1 d2", real=True)
    d = sp.Matrix([d1, d2])
    require_nonnegative(u11 * (d1 + u2 * d2 / u11) ** 2 + S * d2**2, "(x_i - x_j)^T P (x_i - x_j) >= 0")
    require_identity((d.T * P * d)[0], u11 * (d1 + u2 * d2 / u11) ** 2 + S * d2**2, "completed square")


CLAIM = Claim(
    name="vertex_sufficiency",
    statement="For convex f and a convex polygon, f on the polygon is at most its maximum at the vertices.",
    symbols="sum w_i f(x_i) - f(sum w_i x_i) = sum_{i<j} w_i w_j (x_i-x_j)^T P (x_i-x_j) >= 0, sum w_i = 1",
    check=check,
    assumptions=("P > 0 (u11 > 0, S > 0)", "w_i >= 0", "sum w_i = 1"),
)
