"""Claim: the arc the monitor checks covers the arc the robot drives.

An arc of angle theta = L / rho is checked as n rotations, each by psi = 2 atan(U), with the exact
rational cos psi = (1 - U^2) / (1 + U^2), sin psi = 2 U / (1 + U^2).  They cover theta when
n psi >= theta, i.e. U >= tan(theta / (2 n)) (tan increases on [0, pi/2)); the code takes
U >= S(x) / C(x) for a double x >= theta / (2 n) <= 1, where

    S(x) = sum_{i=0}^{N-1} (-1)^i x^(2i+1) / (2i+1)!,    C(x) = sum_{i=0}^{N} (-1)^i x^(2i) / (2i)!.

For 0 <= x <= 1 the terms x^j / j! decrease in j (their ratio x^2 / ((j+1)(j+2)) <= 1), so by
Leibniz's criterion a partial sum of the alternating sine series ending on a + term is >= sin x and
one of the cosine series ending on a - term is <= cos x; pairing its terms after 1 - x^2/2 also gives
C(x) >= 1 - x^2/2 >= 1/2 > 0.  Hence tan x = sin x / cos x <= S(x) / C(x) <= U.  Checked here: the
rotation identities, the decreasing terms, that the code's N makes both series end on the right
sign, and the code's U against tan at sample points in 60-digit interval arithmetic.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import mpmath
import sympy as sp

from rawsafe.core import exact

from ._core import Claim, ProofFailed, require, require_identity, require_nonnegative

#: (length m, turning radius m, pieces) samples, including the half-angle tangent near 1 with 3..4 pieces
SAMPLES = [(1.0, 1.0, 1), (9.842325208315257, 2.088606277895137, 3), (9.842325208315257, 2.088606277895137, 4),
           (3.0 * math.pi / 2, 1.0, 3), (2.0 * math.pi - 1e-9, 1.0, 4), (1e-300, 1.0, 1), (0.3, 7.5, 1),
           (math.pi / 2, 1.0, 1), (2.5, 0.001 * 2600, 2)]


def check(series_terms: int = exact.SERIES_TERMS,
          half_angle: Callable[[float, float, int], float] = exact.half_angle_upper) -> None:
    U = sp.Symbol("U", nonnegative=True)
    psi = 2 * sp.atan(U)
    require_identity(sp.cos(psi), (1 - U**2) / (1 + U**2), "cos(2 atan U)")
    require_identity(sp.sin(psi), 2 * U / (1 + U**2), "sin(2 atan U)")
    j = sp.Symbol("j", integer=True, nonnegative=True)
    z = sp.Symbol("z", nonnegative=True)                    # x = 1 / (1 + z) ranges over (0, 1]
    numerator = sp.expand((j + 1) * (j + 2) * (1 + z) ** 2 - 1)
    require_nonnegative(numerator, "(j+1)(j+2) >= x^2 on (0, 1]: the series terms decrease")
    require((series_terms - 1) % 2 == 0, f"the sine series must end on a + term (N = {series_terms})")
    require(series_terms % 2 == 1, f"the cosine series must end on a - term (N = {series_terms})")
    mpmath.iv.dps = 60
    for length, radius, pieces in SAMPLES:
        u = half_angle(length, radius, pieces)
        x = mpmath.iv.mpf(length) / (mpmath.iv.mpf(radius) * 2 * pieces)   # exact: two doubles and an int
        t = mpmath.iv.tan(x)
        if not mpmath.iv.mpf(u) >= t.b:
            raise ProofFailed(f"U = {u!r} < tan({length!r} / (2 * {pieces} * {radius!r})) = {t.b}")
        if not mpmath.iv.mpf(u) - t.a <= mpmath.iv.mpf(2) ** -50 * t.b + mpmath.iv.mpf(2) ** -1070:
            raise ProofFailed(f"U = {u!r} is looser than a few ulps of tan = {t.a}")


CLAIM = Claim(
    name="arc_cover",
    statement="The n rotations by 2 atan(U) the monitor checks cover the driven rotation by theta = L / rho.",
    symbols="U >= S(x) / C(x) >= tan x >= tan(theta / 2n), x <= 1; cos 2atan U = (1-U^2)/(1+U^2)",
    check=check,
    assumptions=("0 <= theta / (2 n) <= 1", "Leibniz's criterion for alternating series"),
)
