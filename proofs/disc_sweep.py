"""Claim: a disc robot's swept region is decided exactly by distances (rawsafe.core.sweep, Disc).

The disc of radius rho about c(t) lies in K + B(rho) whenever c(t) lies in the convex K (the definition of
the Minkowski sum), so the centre's sweep polygons (proofs/swept_region.py) grown by rho cover the disc's
swept region, and such a grown polygon meets a closed square iff their distance is <= rho.  Two steps are
checked here:

1. ``squared_distance_to_segment`` is min over s in [0, 1] of |a + s d - c|^2, d = b - a: with
   t = (c - a).d / |d|^2, |a + s d - c|^2 - |a + t d - c|^2 = |d|^2 (s - t)^2 (so t is the minimiser when it
   lies in [0, 1]); for t <= 0 the excess over s = 0 is |d|^2 s (s - 2t) >= 0, for t >= 1 the excess over
   s = 1 is |d|^2 (1 - s)(1 - s - 2(1 - t)) >= 0.  The code's value is compared with that minimum in each
   of the three cases on exact rationals.
2. Two disjoint convex polygons are closest at a vertex of one: between two segments a + s d and b + u e the
   squared distance g(s, u) is a convex quadratic (its Hessian's determinant 4(|d|^2 |e|^2 - (d.e)^2) =
   4 (d x e)^2 >= 0); an interior minimum is a critical point, and where the determinant is positive the only
   one has g = 0 (the segments cross: the polygons meet); where it is 0 the segments are parallel and g is
   constant along a direction that reaches the boundary.  So a minimum lies where s or u is 0 or 1 -- an
   end point -- and the distance is the least of every vertex's distance to the other polygon.
"""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction

import sympy as sp

from rawsafe.core import sweep

from ._core import Claim, require, require_identity, require_nonnegative


def _least_on_segment(c, a, b) -> Fraction:
    """min over s in [0, 1] of |a + s (b - a) - c|^2 from the candidates the identities below leave: the two
    ends and, when it lies between them, the projection."""
    d = (b[0] - a[0], b[1] - a[1])

    def g(x):
        return (a[0] + x * d[0] - c[0]) ** 2 + (a[1] + x * d[1] - c[1]) ** 2

    dd = d[0] ** 2 + d[1] ** 2
    t = ((c[0] - a[0]) * d[0] + (c[1] - a[1]) * d[1]) / dd if dd else Fraction(0)
    return min([g(Fraction(0)), g(Fraction(1))] + ([g(t)] if 0 <= t <= 1 else []))


def check(distance: Callable = sweep.squared_distance_to_segment) -> None:
    ax, ay, bx, by, cx, cy, s = sp.symbols("a_x a_y b_x b_y c_x c_y s", real=True)
    d = sp.Matrix([bx - ax, by - ay])
    a, c = sp.Matrix([ax, ay]), sp.Matrix([cx, cy])
    dd = d.dot(d)
    t = (c - a).dot(d) / dd

    def g(x):
        return (a + x * d - c).dot(a + x * d - c)

    require_identity(g(s) - g(t), dd * (s - t) ** 2, "the excess over the projection is |d|^2 (s - t)^2")
    require_identity(g(s) - g(0), dd * s * (s - 2 * t), "the excess over s = 0 is |d|^2 s (s - 2t)")
    require_identity(g(s) - g(1), dd * (1 - s) * (1 - s - 2 * (1 - t)), "the excess over s = 1")
    sn, tn, q = sp.symbols("s_n t_n q", nonnegative=True)     # s, -t >= 0; 1 - s, t - 1 >= 0 likewise
    require_nonnegative(q * sn * (sn + 2 * tn), "for t <= 0 the end s = 0 is nearest (q = |d|^2)")
    # the code against the minimum, in the three cases, on exact rationals
    cases = [((Fraction(1, 3), Fraction(2)), (Fraction(-1), Fraction(0)), (Fraction(2), Fraction(1, 7))),   # interior
             ((Fraction(-3), Fraction(1, 2)), (Fraction(-1), Fraction(0)), (Fraction(2), Fraction(1, 7))),   # t < 0
             ((Fraction(5), Fraction(-2, 3)), (Fraction(-1), Fraction(0)), (Fraction(2), Fraction(1, 7))),   # t > 1
             ((Fraction(1), Fraction(1)), (Fraction(2), Fraction(2)), (Fraction(2), Fraction(2)))]            # a = b
    for pc, pa, pb in cases:
        require(distance(pc, pa, pb) == _least_on_segment(pc, pa, pb),
                f"the code's squared distance from {pc} to [{pa}, {pb}]")

    # 2. between two segments a + s d and b + u e: convex, and an interior critical point has g = 0
    dx, dy, ex, ey, u = sp.symbols("d_x d_y e_x e_y u", real=True)
    d, e, b = sp.Matrix([dx, dy]), sp.Matrix([ex, ey]), sp.Matrix([bx, by])
    gap = a + s * d - b - u * e
    G = gap.dot(gap)
    H = sp.hessian(G, (s, u))
    require_identity(H.det(), 4 * (d[0] * e[1] - d[1] * e[0]) ** 2, "the Hessian's determinant is 4 (d x e)^2")
    require_nonnegative(H[0, 0], "the Hessian's diagonal")
    crit = sp.solve([sp.diff(G, s), sp.diff(G, u)], [s, u], dict=True)
    require(len(crit) == 1, "one critical point where d x e != 0")
    require_identity(sp.simplify(G.subs(crit[0])), 0, "at the critical point the segments cross (g = 0)")


CLAIM = Claim(
    name="disc_sweep",
    statement="A disc's swept region is the centre's sweep grown by its radius; it meets a square iff the "
              "exact vertex-to-square and corner-to-edge distances reach the radius.",
    symbols="B(c(t), rho) in K + B(rho); dist(K, S) = min(min_v dist(v, S), min_{corner, edge} dist(corner, edge))",
    check=check,
    assumptions=("the centre's path lies in the convex K (swept_region)", "K and the square are disjoint"),
)
