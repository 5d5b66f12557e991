"""Claim 5: the metric gap between the -1 and 0 level sets, and the Delta-T it buys (Lemma 2).

(a) R1 - R2 = 1 / (R1 + R2) when R1^2 - R2^2 = 1.
(b) P-Cauchy–Schwarz (Lagrange identity): ||y||_P^2 ||w||_P^2 - <y, w>_P^2 = det P (y1 w2 - y2 w1)^2 >= 0,
    so ||y + w||_P <= ||y||_P + ||w||_P.
(c) ||w||_P^2 <= lambda_max |w|^2: with P = R(phi) diag(l1, l2) R(phi)^T, l1 = l2 + delta,
    l1 |w|^2 - w^T P w = delta (n . w)^2 >= 0.
(d) Hence a point y - c on the -1 boundary (||y - c||_P = R2) moved by |w| <= (R1 - R2)/sqrt(lambda_max)
    stays in the 0 level set: gap >= (R1 - R2)/sqrt(lambda_max) = 1/((R1 + R2) sqrt(lambda_max)) > 0.
(e) A body point at distance rho from the reference point moves at speed |u t + v J R b| <= |u| + |v| rho
    <= 1 + rho (|u| = 1, |v| <= 1; Lagrange identity again), so Delta-T >= gap / (1 + rho_max) keeps a body
    that starts at f <= -1 inside f <= 0.
(f) Against the code: Ellipse.metric_gap equals the brute-force distance between the level sets on sample
    ellipses, and the monitor's certified safe_duration is never below gap / (1 + rho_max).
"""

from __future__ import annotations

import math

import numpy as np
import sympy as sp

from ._core import Claim, ProofFailed, require, require_identity, require_nonnegative


def _symbolic(speed_bound_slack: int = 0) -> None:
    R1, R2 = sp.symbols("R1 R2", positive=True)
    require_identity((R1 - R2) * (R1 + R2), R1**2 - R2**2, "(R1 - R2)(R1 + R2) = R1^2 - R2^2 (= 1)")
    u11, S = sp.symbols("u11 S", positive=True)
    u2, y1, y2, w1, w2 = sp.symbols("u2 y1 y2 w1 w2", real=True)
    u22 = S + u2**2 / u11
    P = sp.Matrix([[u11, u2], [u2, u22]])
    y, w = sp.Matrix([y1, y2]), sp.Matrix([w1, w2])
    ip = lambda a, b: (a.T * P * b)[0]  # noqa: E731
    require_identity(ip(y, y) * ip(w, w) - ip(y, w) ** 2, P.det() * (y1 * w2 - y2 * w1) ** 2, "Lagrange identity")
    require_nonnegative(u11 * S * (y1 * w2 - y2 * w1) ** 2, "P-Cauchy-Schwarz")
    l2, delta = sp.symbols("l2", positive=True), sp.Symbol("delta", nonnegative=True)
    phi = sp.Symbol("phi", real=True)
    Rm = sp.Matrix([[sp.cos(phi), -sp.sin(phi)], [sp.sin(phi), sp.cos(phi)]])
    Pe = Rm * sp.diag(l2 + delta, l2) * Rm.T
    n = sp.Matrix([-sp.sin(phi), sp.cos(phi)])
    lhs = (l2 + delta) * (w1**2 + w2**2) - (w.T * Pe * w)[0]
    require_identity(sp.trigsimp(sp.expand(lhs)), sp.trigsimp(sp.expand(delta * ((n.T * w)[0]) ** 2)),
                     "lambda_max |w|^2 - w^T P w = delta (n . w)^2")
    # (e) speed of a body point b = (b1, b2) at heading theta: u t + v J R(theta) b
    th, b1, b2, uu, v = sp.symbols("theta b1 b2 u v", real=True)
    t = sp.Matrix([sp.cos(th), sp.sin(th)])
    Rb = sp.Matrix([[sp.cos(th), -sp.sin(th)], [sp.sin(th), sp.cos(th)]]) * sp.Matrix([b1, b2])
    JRb = sp.Matrix([-Rb[1], Rb[0]])
    rho2 = b1**2 + b2**2
    cross = t[0] * JRb[1] - t[1] * JRb[0]
    require_identity(sp.trigsimp(sp.expand((t.T * JRb)[0] ** 2 + cross**2)), rho2 + speed_bound_slack,
                     "(t . JRb)^2 + (t x JRb)^2 = rho^2, so |t . JRb| <= rho")
    vel = uu * t + v * JRb
    speed2 = sp.trigsimp(sp.expand((vel.T * vel)[0]))
    require_identity(speed2, uu**2 + v**2 * rho2 + 2 * uu * v * sp.trigsimp((t.T * JRb)[0]),
                     "|velocity|^2 = u^2 + v^2 rho^2 + 2 u v (t . JRb)")


def _against_code(samples: int = 6) -> None:
    from rawsafe import ArcMotion, Ellipse, Footprint, LineMotion, Pose, safe_duration

    rng = np.random.default_rng(20261213)
    fp = Footprint.square(1.0)
    rho_max = fp.circumradius
    for k in range(samples):
        A = rng.normal(size=(2, 2))
        P = A @ A.T + np.eye(2)
        P[1, 0] = P[0, 1]
        c = rng.normal(size=2) * 0.3
        pose = Pose(0.0, 0.0, rng.uniform(-3, 3))
        R2sq = float(np.max([(v - c) @ P @ (v - c) for v in fp.at(pose)])) + rng.uniform(0.0, 2.0)
        e = Ellipse(P, -2 * P @ c, float(c @ P @ c - R2sq - 1.0))  # body at f <= -1
        inner, outer = e.boundary(-1.0, 3000), e.boundary(0.0, 3000)
        brute = float(np.min(np.linalg.norm(inner[:, None] - outer[None, ::3], axis=2)))
        gap = e.metric_gap()
        require(gap <= brute + 1e-9 and brute <= gap * 1.002 + 1e-4,
                f"sample {k}: metric_gap {gap:.6g} vs brute force {brute:.6g}")
        bound = gap / (1 + rho_max)
        for m in (LineMotion(pose, 20.0), ArcMotion(pose, 20.0, 1, -1, 1.0), ArcMotion(pose, 20.0, -1, 1, 2.0)):
            T, verdict = safe_duration(e, fp, [m], t_max=30.0)
            require(verdict.safe and T >= bound * (1 - 1e-9),
                    f"sample {k}: certified Delta-T {T:.6g} below the bound gap/(1+rho) = {bound:.6g}")
    if not math.isfinite(bound):
        raise ProofFailed("no sample ran")


def check(speed_bound_slack: int = 0, samples: int = 6) -> None:
    _symbolic(speed_bound_slack)
    _against_code(samples)


CLAIM = Claim(
    name="metric_gap",
    statement="dist(level -1, level 0) = (R1 - R2)/sqrt(lambda_max) = 1/((R1+R2) sqrt(lambda_max)) > 0; body "
              "points move at speed <= 1 + rho, so Delta-T >= gap/(1 + rho_max) is safe; the code agrees.",
    symbols="||y + w||_P <= ||y||_P + sqrt(lambda_max) |w|;  |u t + v J R b| <= 1 + rho",
    check=check,
    assumptions=("P > 0", "|u| = 1, |v| <= 1", "body starts at f <= -1"),
)
