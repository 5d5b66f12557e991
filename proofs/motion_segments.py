"""Claim 7: along a line f is a quadratic with positive leading coefficient; along an arc a
trigonometric polynomial of degree 2 — with exactly the coefficients the monitor computes.

Imports the monitor's coefficient functions (rawsafe.exact.line_coefficients,
arc_coefficients, arc_quartic) and checks them symbolically against the expansion
of f(w + s d), f(centre + R(sigma psi) d), and (1 + u^2)^2 f with u = tan(psi/2).
"""

from __future__ import annotations

import sympy as sp

from rawsafe.core import exact

from ._core import Claim, require_identity, require_nonnegative


def check(coefficients=None, quartic=None) -> None:
    arc_coefficients = coefficients or exact.arc_coefficients
    arc_quartic = quartic or exact.arc_quartic
    u11, S = sp.symbols("u11 S", positive=True)
    u2, q1, q2, r, w1, w2, d1, d2, s, c1, c2, psi, u = sp.symbols("u2 q1 q2 r w1 w2 d1 d2 s c1 c2 psi u",
                                                                   real=True)
    u22 = S + u2**2 / u11
    P = ((u11, u2), (u2, u22))
    q = (q1, q2)

    def f(x, y):
        return exact.quadric_value(u11, u2, u22, q1, q2, r, x, y)

    a, b, c = exact.line_coefficients(P, q, r, (w1, w2), (d1, d2))
    require_identity(f(w1 + s * d1, w2 + s * d2), a * s**2 + b * s + c, "line: f(w + s d) = a s^2 + b s + c")
    require_identity(a, u11 * (d1 + u2 * d2 / u11) ** 2 + S * d2**2, "line: a = d^T P d")
    require_nonnegative(u11 * (d1 + u2 * d2 / u11) ** 2 + S * d2**2, "line: a >= 0 (> 0 for d != 0)")
    for sigma in (1, -1):
        rot = (sp.cos(sigma * psi) * d1 - sp.sin(sigma * psi) * d2, sp.sin(sigma * psi) * d1 + sp.cos(sigma * psi) * d2)
        along = f(c1 + rot[0], c2 + rot[1])
        A0, A1, B1, A2, B2 = arc_coefficients(P, q, r, (c1, c2), (d1, d2), sigma)
        trig = A0 + A1 * sp.cos(psi) + B1 * sp.sin(psi) + A2 * sp.cos(2 * psi) + B2 * sp.sin(2 * psi)
        require_zero_trig(along - trig, f"arc (sigma={sigma}): trigonometric polynomial of degree 2")
        form = exact.arc_quadratic_form(P, q, r, (c1, c2), (d1, d2), sigma)
        k = arc_quartic(form)
        half = {sp.cos(psi): (1 - u**2) / (1 + u**2), sp.sin(psi): 2 * u / (1 + u**2)}
        cs, sn = half[sp.cos(psi)], half[sp.sin(psi)]
        a11, a12, a22, b1, b2, c0 = form
        f_u = a11 * cs**2 + 2 * a12 * cs * sn + a22 * sn**2 + b1 * cs + b2 * sn + c0
        require_identity((1 + u**2) ** 2 * f_u, sum(k[i] * u**i for i in range(5)),
                         f"arc (sigma={sigma}): quartic in tan(psi/2)")
        along_u = along.subs({psi: 2 * sp.atan(u)})
        require_identity(sp.simplify(sp.expand_trig(along_u)), f_u, f"arc (sigma={sigma}): half-angle form")


def require_zero_trig(expr, what):
    require_identity(sp.expand(sp.expand_trig(expr)), 0, what)


CLAIM = Claim(
    name="motion_segments",
    statement="Along a line f = a s^2 + b s + c with a = d^T P d > 0 (max at an endpoint); along an arc f is a "
              "degree-2 trigonometric polynomial with the monitor's coefficients, and (1+u^2)^2 f its quartic.",
    symbols="f(c + R(sigma psi) d) = A0 + A1 cos psi + B1 sin psi + A2 cos 2psi + B2 sin 2psi",
    check=check,
    assumptions=("P > 0", "sigma in {+1, -1}", "the code's coefficient functions as imported"),
)
