"""Claim 3: the level-set gap R1^2 - R2^2 equals the body margin: 1 with the code's margins.

With body corners at level -a and the safe set at level 0, R(0)^2 - R(-a)^2 = a
(R(level)^2 = level - Lambda, proofs/congruence.py).  The check takes the margins
from the code (rawsafe.core.BODY_LEVEL, SAFE_LEVEL) and demands the paper's
value 1, so it fails if the code's margins change.  The obstacle margin b > 0
separates obstacles from the safe set: R(b)^2 - R(0)^2 = b > 0.
"""

from __future__ import annotations

import sympy as sp

from rawsafe import core as monitor

from ._core import Claim, require_identity, require_positive

Lam = sp.Symbol("Lambda", real=True)


def radius_squared(level: sp.Expr) -> sp.Expr:
    return level - Lam


def check(body_level: float | None = None, safe_level: float | None = None, obstacle_level: float | None = None,
          paper_gap: int = 1) -> None:
    body = sp.nsimplify(monitor.BODY_LEVEL if body_level is None else body_level)
    safe = sp.nsimplify(monitor.SAFE_LEVEL if safe_level is None else safe_level)
    obst = sp.nsimplify(monitor.OBSTACLE_LEVEL if obstacle_level is None else obstacle_level)
    a = sp.Symbol("a", positive=True)
    require_identity(radius_squared(0) - radius_squared(-a), a, "R(0)^2 - R(-a)^2 = a for a general margin a")
    require_identity(radius_squared(safe) - radius_squared(body), paper_gap,
                     "R1^2 - R2^2 = 1 with the code's margins")
    require_positive(radius_squared(obst) - radius_squared(safe), "obstacle level strictly above the safe level")


CLAIM = Claim(
    name="level_gap",
    statement="R1^2 - R2^2 = (safe level) - (body level) = 1 for the code's margins (general margin a gives a).",
    symbols="R(l)^2 = l - Lambda;  R(0)^2 - R(-1)^2 = 1",
    check=check,
    assumptions=("levels taken from rawsafe.core",),
)
