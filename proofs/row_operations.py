"""Claim 1: the paper's row operations reduce Q to diag(1, 1, Lambda) — and why that alone proves nothing.

Paper §IV-C, proof of Lemma 2: Q = [[u11, u2, u3], [u2, u22, u4], [u3, u4, r]] with
[x; 1]^T Q [x; 1] = f(x).  Replaying the paper's exact sequence of elementary row
operations yields diag(1, 1, Lambda) with

    Lambda = r - u3^2/u11 - (u4 - u2 u3/u11)^2 / S(u11),   S(u11) = u22 - u2^2/u11.

What row operations alone do NOT justify: a quadric is transformed by congruence,
E^T Q E, not by pre-multiplication E Q.  The matrix E Q (here diag(1, 1, Lambda))
defines a *different* quadratic function: [x;1]^T (E Q) [x;1] = x1^2 + x2^2 + Lambda
is not f(x) (checked below), so "the 0 level set is a circle of radius sqrt(-Lambda)"
does not follow from the row reduction.  It is true in whitened coordinates, which
congruence proves (proofs/congruence.py).
"""

from __future__ import annotations

import sympy as sp

from ._core import Claim, ProofFailed, require_identity

u11, u22 = sp.symbols("u11 u22", positive=True)
u2, u3, u4, r = sp.symbols("u2 u3 u4 r", real=True)
x1, x2 = sp.symbols("x1 x2", real=True)


def paper_lambda() -> sp.Expr:
    S = u22 - u2**2 / u11
    return r - u3**2 / u11 - (u4 - u2 * u3 / u11) ** 2 / S


def replay(ops: list | None = None) -> sp.Matrix:
    """Apply the paper's row operations (or ``ops``: (i, j, beta) meaning R_i <- R_i - beta R_j,
    (i, None, d) meaning R_i <- R_i / d) to Q."""
    Q = sp.Matrix([[u11, u2, u3], [u2, u22, u4], [u3, u4, r]])
    S = u22 - u2**2 / u11
    w = u4 - u2 * u3 / u11
    lam = r - u3**2 / u11 - w**2 / S
    ops = ops if ops is not None else [
        (2, 0, u3 / u11), (1, 0, u2 / u11),
        (2, 1, w / S), (0, 1, u2 / S),
        (1, 2, w / lam), (0, 2, (u3 - w * u2 / S) / lam),
        (0, None, u11), (1, None, S),
    ]
    for i, j, beta in ops:
        if j is None:
            Q[i, :] = Q[i, :] / beta
        else:
            Q[i, :] = Q[i, :] - beta * Q[j, :]
    return Q.applyfunc(sp.simplify)


def check(ops: list | None = None) -> None:
    Qbar = replay(ops)
    target = sp.diag(1, 1, paper_lambda())
    for a in range(3):
        for b in range(3):
            require_identity(Qbar[a, b], target[a, b], f"row-reduced Q[{a},{b}]")
    # Row operations alone change the quadratic function: [x;1]^T Qbar [x;1] != f(x).
    X = sp.Matrix([x1, x2, 1])
    Q = sp.Matrix([[u11, u2, u3], [u2, u22, u4], [u3, u4, r]])
    difference = sp.simplify((X.T * Qbar * X)[0] - (X.T * Q * X)[0])
    if difference == 0:
        raise ProofFailed("row reduction preserved the quadric; the stated limitation would be wrong")


CLAIM = Claim(
    name="row_operations",
    statement="The paper's row operations turn Q into diag(1, 1, Lambda) with the paper's Lambda; "
              "pre-multiplication alone does not preserve f (congruence is needed).",
    symbols="E Q = diag(1, 1, r - u3^2/u11 - (u4 - u2 u3/u11)^2/S),  [x;1]^T E Q [x;1] != f(x)",
    check=check,
    assumptions=("u11 > 0", "u22 > 0", "S(u11) != 0 and Lambda != 0 (pivots)"),
)
