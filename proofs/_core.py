"""What a proof module is: a claim in words and symbols, and a check() that raises when sympy cannot establish it."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import sympy as sp


class ProofFailed(AssertionError):
    """sympy could not establish a step of a claim."""


@dataclass(frozen=True)
class Claim:
    """One machine-checked claim.

    ``assumptions`` lists the hypotheses the check encodes (as sympy assumptions or
    explicit hypotheses); ``conditional_on`` names hypotheses about the world that
    the claim needs but sympy cannot check (the claim is then reported "conditional").
    """

    name: str
    statement: str
    symbols: str
    check: Callable[[], None]
    assumptions: tuple[str, ...] = ()
    conditional_on: tuple[str, ...] = field(default_factory=tuple)


def require_zero(expr: sp.Expr, what: str) -> None:
    """Raise unless ``expr`` simplifies to 0 identically."""
    simplified = sp.simplify(sp.expand(expr))
    if simplified != 0:
        raise ProofFailed(f"{what}: expected 0, sympy reduces it to {sp.sstr(simplified)[:200]}")


def require_identity(lhs: sp.Expr, rhs: sp.Expr, what: str) -> None:
    require_zero(lhs - rhs, what)


def require_nonnegative(expr: sp.Expr, what: str) -> None:
    """Raise unless sympy derives expr >= 0 from the symbols' assumptions (after expansion)."""
    for form in (expr, sp.expand(expr), sp.factor(expr)):
        if form.is_nonnegative is True:
            return
    raise ProofFailed(f"{what}: sympy cannot show {sp.sstr(sp.expand(expr))[:200]} >= 0")


def require_positive(expr: sp.Expr, what: str) -> None:
    for form in (expr, sp.expand(expr), sp.factor(expr)):
        if form.is_positive is True:
            return
    raise ProofFailed(f"{what}: sympy cannot show {sp.sstr(sp.expand(expr))[:200]} > 0")


def require(condition: bool, what: str) -> None:
    if condition is not True:
        raise ProofFailed(what)
