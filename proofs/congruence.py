"""Claim 2: f(x) = (x - c)^T P (x - c) + Lambda with c = -P^{-1} q / 2 (congruence), Lambda = Schur complement.

Lambda equals the paper's expression and r - q^T P^{-1} q / 4, and the code's
``rawsafe.exact.schur_offset`` computes it.  Hence {f <= a} = {(x - c)^T P (x - c)
<= a - Lambda}: in whitened coordinates y = P^{1/2}(x - c) a disc of radius
R(a) = sqrt(a - Lambda); R1^2 = -Lambda (a = 0) and R2^2 = -Lambda - 1 (a = -1).
As a congruence: Q = M^T diag(P, Lambda) M with M = [[I, -c], [0, 1]].
"""

from __future__ import annotations

import sympy as sp

from rawsafe.core.exact import quadric_value, schur_offset

from ._core import Claim, require_identity
from .row_operations import paper_lambda, r, u2, u3, u4, u11, u22, x1, x2


def check(centre_sign: int = -1) -> None:
    P = sp.Matrix([[u11, u2], [u2, u22]])
    q = sp.Matrix([2 * u3, 2 * u4])
    c = centre_sign * P.inv() * q / 2
    X = sp.Matrix([x1, x2])
    lam = r - (q.T * P.inv() * q)[0] / 4
    f = quadric_value(u11, u2, u22, q[0], q[1], r, x1, x2)
    require_identity(f, ((X - c).T * P * (X - c))[0] + lam, "f(x) = (x - c)^T P (x - c) + Lambda")
    require_identity(lam, paper_lambda(), "Schur complement = the paper's Lambda")
    require_identity(schur_offset(u11, u2, u22, q[0], q[1], r), lam, "code's schur_offset = Lambda")
    M = sp.Matrix([[1, 0, -c[0]], [0, 1, -c[1]], [0, 0, 1]])
    D = sp.diag(P, sp.Matrix([[lam]]))
    Q = sp.Matrix([[u11, u2, u3], [u2, u22, u4], [u3, u4, r]])
    congruent = M.T * D * M
    for a in range(3):
        for b in range(3):
            require_identity(congruent[a, b], Q[a, b], f"Q = M^T diag(P, Lambda) M at [{a},{b}]")


CLAIM = Claim(
    name="congruence",
    statement="With c = -P^-1 q/2, f(x) = (x-c)^T P (x-c) + Lambda, Lambda = r - q^T P^-1 q/4 = the paper's "
              "expression = rawsafe's schur_offset; so R1^2 = -Lambda, R2^2 = -Lambda - 1.",
    symbols="Q = M^T diag(P, Lambda) M,  M = [[I, -c], [0, 1]]",
    check=check,
    assumptions=("u11 > 0", "u22 > 0", "det P != 0"),
)
