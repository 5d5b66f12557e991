"""Claim 8: unseen space behind a seen obstacle point is harmless.

If the sensor origin s has f(s) < 0 and a seen point p has f(p) >= 1, every point
x = s + t (p - s), t >= 1, behind p on the ray from s has f(x) >= 1.  With
g(t) = f(s + t (p - s)) = a t^2 + b t + c, a = (p - s)^T P (p - s) >= 0:
g(t) - [t g(1) - (t - 1) g(0)] = a t (t - 1) >= 0, and t g(1) - (t - 1) g(0) >= t >= 1.
"""

from __future__ import annotations

import sympy as sp

from ._core import Claim, require_identity, require_nonnegative


def check(sensor_inside: bool = True) -> None:
    a = sp.Symbol("a", nonnegative=True)   # (p - s)^T P (p - s) >= 0 for P > 0
    b = sp.Symbol("b", real=True)
    tau, beta = sp.symbols("tau beta", nonnegative=True)   # t = 1 + tau, g(1) = 1 + beta
    gamma = sp.Symbol("gamma", positive=True) if sensor_inside else sp.Symbol("gamma", real=True)  # g(0) = -gamma
    t = 1 + tau
    c = -gamma
    g1 = 1 + beta
    b_val = g1 - a - c      # g(1) = a + b + c fixes b
    g = a * t**2 + b_val * t + c
    require_identity(g - (t * g1 - (t - 1) * c), a * t * (t - 1), "g(t) - chord = a t (t - 1)")
    require_nonnegative(g - 1, "g(t) >= 1 for t >= 1")
    _ = b


CLAIM = Claim(
    name="occlusion",
    statement="If f(s) < 0 at the sensor and f(p) >= 1 at a seen point, then f >= 1 on the ray beyond p.",
    symbols="g(t) = f(s + t(p - s)): g(0) < 0, g(1) >= 1, t >= 1  =>  g(t) >= 1",
    check=check,
    assumptions=("P > 0 (a >= 0)", "f(s) < 0", "f(p) >= 1", "t >= 1"),
)
