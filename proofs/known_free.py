"""Claim 10 (sound mode): how far an obstacle corner can reach between two free rays.

Two adjacent rays are free up to d; the chord joining their points at distance d has
length l.  An obstacle piece entering the wedge must cross the chord; its deepest point
v, at depth h below the chord, is a corner whose angle alpha must fit inside the angle
the chord subtends from v.  For v = (x, -h) and the chord from (-l/2, 0) to (l/2, 0)
that angle is theta(x) = atan((l/2 - x)/h) + atan((l/2 + x)/h), largest at x = 0
(d theta / dx = -2 h l x / (...) has the sign of -x), so alpha <= 2 atan(l / (2h)), i.e.
h <= l / (2 tan(alpha/2)) = ``SensorAssumption.penetration(l)``.  Moving the chord in by
that depth leaves the disc sector of radius d cos(dphi/2) - depth free, the radius
``KnownFree.add_scan`` uses ((d - depth / cos(dphi/2)) cos(dphi/2)).
"""

from __future__ import annotations

import math

import sympy as sp

from ._core import Claim, ProofFailed, require_identity, require_nonnegative, require_positive


def check(penetration=None) -> None:
    from rawsafe.core.known_free import SensorAssumption

    x = sp.Symbol("x", nonnegative=True)
    h, ell, d, depth = sp.symbols("h l d depth", positive=True)
    theta = sp.atan((ell / 2 - x) / h) + sp.atan((ell / 2 + x) / h)
    slope = sp.together(sp.diff(theta, x))
    num, den = sp.fraction(sp.factor(slope))
    require_nonnegative(-num, "d theta / dx <= 0 for x >= 0: the numerator is -2 h l x")
    left, right = 4 * h**2 + (ell - 2 * x) ** 2, 4 * h**2 + (ell + 2 * x) ** 2
    require_identity(den, left * right, "d theta / dx: the denominator is (4h^2 + (l - 2x)^2)(4h^2 + (l + 2x)^2)")
    require_positive(left, "4h^2 + (l - 2x)^2 > 0")
    require_positive(right, "4h^2 + (l + 2x)^2 > 0")
    # theta(0) = 2 atan(l / 2h) >= alpha  <=>  h <= l / (2 tan(alpha / 2)), at sample angles and chords
    for alpha_deg in (10.0, 20.0, 45.0, 90.0, 150.0):
        alpha = math.radians(alpha_deg)
        for chord in (0.01, 0.044, 0.3):
            bound = chord / (2 * math.tan(alpha / 2))
            deepest = 2 * math.atan(chord / (2 * bound))   # the angle subtended at that depth
            reach = (penetration or SensorAssumption(alpha).penetration)(chord)
            if not (abs(deepest - alpha) <= 1e-12 and abs(float(reach) - bound) <= 1e-12 * bound):
                raise ProofFailed(f"penetration({chord}) = {float(reach)} for alpha = {alpha_deg} deg, derived {bound}")
    phi = sp.Symbol("phi", positive=True)
    require_identity((d - depth / sp.cos(phi / 2)) * sp.cos(phi / 2), d * sp.cos(phi / 2) - depth,
                     "add_scan's radius is the chord's distance d cos(dphi/2) minus the depth")


CLAIM = Claim(
    name="known_free",
    statement="An obstacle corner of angle >= alpha reaches at most l / (2 tan(alpha/2)) past a free chord of "
              "length l between two rays; the sector add_scan marks lies before that.",
    symbols="theta(x) = atan((l/2 - x)/h) + atan((l/2 + x)/h) <= theta(0) = 2 atan(l/2h)",
    check=check,
    assumptions=("rays free up to d", "the piece enters the wedge through the chord", "h > 0"),
    conditional_on=("S(alpha, w): convex obstacle pieces, corner angles >= alpha, at least w wide "
                    "(no piece fits between two rays)",),
)
