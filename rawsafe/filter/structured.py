"""A structured solver for exactly the paper's SDP, with a 6 x 6 Newton system per iteration.

The program (see :mod:`rawsafe.sdp`) has six unknowns theta = (p11, p12, p22, q1, q2, r) and a
slack lambda_j per grid point (the goal's nu is the last one):

    minimise   sum_j lambda_j - log det P
    subject to A theta <= -1 (corners), B theta >= 1 (obstacles), G theta + 1 <= lambda, lambda >= 0,
               S = P - I >= 0.

A primal-dual interior-point method (Mehrotra predictor-corrector; multipliers z, u, w for the
linear rows and a 2 x 2 Z for the cone, HKM direction) solves it.  Every per-row block of its
Newton system is 2 x 2 and diagonal, so the step in (lambda_j, u_j, w_j) is closed-form given
dtheta, which leaves a 6 x 6 system per iteration.  ``optimal`` means the surrogate duality gap
z.s + u.sigma + w.lambda + <Z, S> is below ``gap_tol`` relative to the objective and the dual
residual (gradient of the Lagrangian) below 1e-9 relative to its largest term: the reported gap
is the optimality certificate.

Exact row generation keeps the iterations small (a few hundred rows of the ~3000 + m):

* obstacles: solve with a subset (the nearest point per angular sector, plus every point a guess
  puts below f = WARM_LEVEL), add every point with f <= 1, repeat until none;
* grid: a guess of theta splits the grid rows by the sign of c_j = f(gamma_j) + 1: rows near 0
  stay hinges, rows guessed inside are dropped, rows guessed outside merge into one hinge
  (see :class:`_Reduced`, a lower bound of the objective that is tight where the signs hold);
  rows whose sign was wrong at the answer become hinges, repeat until every sign holds.
The guess is the optimum on every COARSE-th grid row (weighted), started from ``warm`` (the previous
cycle's ellipse moved into this frame) when one is given.  Unbounded scenes (every grid point and
the goal strictly at f < -1) are detected on the way; their rules of :mod:`rawsafe.sdp` (min trace P,
or min trace P + nu for a goal too far for r >= -rb) are solved by the same method with a linear
cost and no log det term (``solve_min_trace``), started where the scaled ray cannot reach r >= -rb by a
phase one of LPs (HiGHS) with cutting planes for P >= I.

Degenerate scenes (where the normal equations run out of digits, tests/test_degenerate.py):

* an iterate that met the gap while the dual residual stalled below PD_INACCURATE_RESIDUAL is returned
  as INACCURATE (a huge, thin optimal ellipse, e.g. one point near a grid point), still certified by the
  monitor like every answer;
* an iteration that fails is checked for a direction of unboundedness by an LP (``_recession_direction``):
  a program without a minimiser whose iterates never showed the ray (a hinge row stays at f >= -1,
  e.g. obstacle points on grid points) is reported UNBOUNDED, and its rules apply;
* a Newton system singular to rounding is solved with NEWTON_REGULARISATION on its unit diagonal.
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass

import numpy as np

from ..core.geometry import convex_hull_indices
from . import _compiled
from .result import SolveStatus
from .scene import quadric_rows

#: run the iteration compiled (rawsafe.filter._compiled) when numba is there; False: the numpy iteration below
COMPILED = True
PD_MAX_ITER = 60
PD_RESIDUAL_TOL = 1e-9   # dual residual relative to its largest term
#: an iterate that met the gap with a dual residual below this is INACCURATE (Clarabel's reduced_tol_feas,
#: the bound of its almost-solved answers), taken once the residual has not improved for PD_STALL iterations
PD_INACCURATE_RESIDUAL = 1e-4
PD_STALL = 5
WARM_STEP = 0.9         # a start moves this fraction of the feasible way towards a guess
WARM_LEVEL = 3.0        # obstacle rows seeded from a guess: f_guess below this,
WARM_ROWS = 128         # at most this many of the lowest
HINGE_BAND = 1.0        # grid rows kept as hinges: |f_guess + 1| below this
COARSE = 7              # the cold guess keeps every COARSE-th grid row
COARSE_TOL = 1e-4       # its relative duality gap
GAP_TOL = 5e-8          # relative duality gap of an "optimal" answer
OBSTACLE_SECTORS = 64   # obstacle rows seeded first: the nearest point per angular sector
NEWTON_REGULARISATION = 1e-13   # added to the unit diagonal of the scaled 6 x 6 system where it is singular
STEP_FRACTION = 0.99    # of the largest step keeping every pair strictly positive
LP_MIN_MARGIN = 1e-9    # a separating LP margin below this is no strictly feasible start
START_ASPECTS = (1.0, 0.5, 2.0, 0.25, 4.0, 0.1, 10.0, 0.03, 30.0)   # axis ratios tried for a first ellipse
LP_BOX = 1e3            # |theta_i| bound of the separating LP
PHASE_ONE_DIRECTIONS = 8       # its first cuts u^T P u >= 1, u every 180 / 8 degrees
PHASE_ONE_MAX_CUTS = 60        # LPs at most
RECESSION_TOL = 1e-6           # a direction of unboundedness may break a normalised row, or P >= 0, by this
R_BOUND_MARGIN = 1e-3   # phase one needs r > -rb (1 - this) to use the hard rule


#: Statuses whose theta is offered to the monitor: met the gap, and the dual residual (INACCURATE: to 1e-4).
ANSWERED = (SolveStatus.OPTIMAL, SolveStatus.INACCURATE)


@dataclass(frozen=True)
class StructuredResult:
    """theta, the objective of the program solved (the paper's, or an unbounded-scene rule's), the
    duality-gap bound, and work done."""

    theta: np.ndarray
    objective: float
    gap_bound: float
    iterations: int
    rounds: int
    n_constraints: int
    n_hinges: int
    seconds: float
    status: SolveStatus
    detail: str = ""


def _psd_step(th: np.ndarray, d: np.ndarray) -> float:
    """Largest s keeping P - I + s dP positive definite."""
    return _pd_step((th[0] - 1.0, th[1], th[2] - 1.0), d)


def _pd_step(X, dX) -> float:
    """Largest s keeping the 2 x 2 matrix X + s dX positive definite (exact), both as (x11, x12, x22)."""
    a, b, c = X[0], X[1], X[2]
    da, db, dc = dX[0], dX[1], dX[2]
    # det(X + s dX) = (a + s da)(c + s dc) - (b + s db)^2 = k2 s^2 + k1 s + k0 > 0
    k2, k1, k0 = da * dc - db * db, a * dc + c * da - 2 * b * db, a * c - b * b
    step = _compiled.first_positive_root(k2, k1, k0)
    for x, dx in ((a, da), (c, dc)):
        if dx < 0:
            step = min(step, -x / dx)
    return step


def _start(corners: np.ndarray, obstacles: np.ndarray) -> np.ndarray | None:
    """A strictly feasible theta: a separating ellipse about the body, scaled until the margins hold."""
    c = corners.mean(axis=0)
    half = np.abs(corners - c).max(axis=0)
    for aspect in START_ASPECTS:
        P = np.diag([1.0 / half[0] ** 2, aspect / half[1] ** 2])
        q = -2 * P @ c
        th = np.array([P[0, 0], 0.0, P[1, 1], q[0], q[1], float(c @ P @ c)])
        fc = quadric_rows(corners) @ th
        fo = quadric_rows(obstacles) @ th if len(obstacles) else np.array([fc.max() + 2.0])
        if fo.min() <= fc.max():
            continue
        shift = 0.5 * (fc.max() + fo.min())
        th[5] -= shift
        fc, fo = fc - shift, fo - shift  # now f0 < 0 at the corners and > 0 at the obstacles
        return th * 2.0 * max(1.0 / -fc.max(), 1.0 / fo.min(), 1.0 / min(P[0, 0], P[1, 1]))
    return _start_lp(corners, obstacles)


def _start_lp(corners: np.ndarray, obstacles: np.ndarray) -> np.ndarray | None:
    """The largest margin s of a separating quadric with P diagonally dominant by s (an LP, HiGHS):
    corners at f <= -s, obstacles at f >= s, p11 - |p12| >= s, p22 - |p12| >= s (so P >= s I);
    for s > 0, theta scaled by 2 / s meets every margin of the program with room to spare."""
    from scipy.optimize import linprog

    A, B = quadric_rows(corners), quadric_rows(obstacles) if len(obstacles) else np.zeros((0, 6))
    dd = np.array([[-1, 1, 0, 0, 0, 0], [-1, -1, 0, 0, 0, 0], [0, 1, -1, 0, 0, 0], [0, -1, -1, 0, 0, 0]], float)
    rows = np.vstack([A, -B, dd])
    res = linprog(np.r_[np.zeros(6), -1.0], A_ub=np.hstack([rows, np.ones((len(rows), 1))]), b_ub=np.zeros(len(rows)),
                  bounds=[(-LP_BOX, LP_BOX)] * 6 + [(None, 1.0)], method="highs")
    if res.status != 0 or res.x[6] <= LP_MIN_MARGIN:
        return None
    return res.x[:6] * (2.0 / res.x[6])


@dataclass(frozen=True)
class _Reduced:
    """The program with the grid rows split by a guessed sign of c_j = f(gamma_j) + 1: rows kept as
    hinges lambda_j >= max(0, c_j), rows guessed inside (c_j <= 0) dropped, and rows guessed outside
    (c_j >= 0) merged into one hinge max(0, sum_j c_j), i.e. the mean row with weight |outside|.

    Since max(0, c) >= 0 and sum_j max(0, c_j) >= max(0, sum_j c_j), the reduced objective is a lower
    bound of the paper's at every theta, equal to it where the guessed signs hold.  So a reduced
    optimum at which the guessed signs hold is an optimum of the paper's program, and the reduced
    duality gap bounds the paper's (exact grid generation).
    """

    M: np.ndarray        # hard rows M theta <= h (corners, -obstacles)
    G: np.ndarray        # hinge rows, c = G theta + 1
    weight: np.ndarray   # their weights in the objective
    h: np.ndarray | None = None             # None: all -1
    cost: np.ndarray | None = None          # a linear term cost . theta (the unbounded-scene rules)
    log_det: bool = True                    # the -log det P term

    def bounds(self) -> np.ndarray:
        return np.full(len(self.M), -1.0) if self.h is None else self.h

    def objective(self, th: np.ndarray) -> float:
        value = float(self.weight @ np.maximum(0.0, self.G @ th + 1.0))
        if self.cost is not None:
            value += float(self.cost @ th)
        return value - math.log(th[0] * th[2] - th[1] ** 2) if self.log_det else value


def _solve_reduced(corners: np.ndarray, prob: _Reduced, gap_tol: float, obstacles: np.ndarray,
                   guess: np.ndarray | None = None, start: np.ndarray | None = None):
    """Primal-dual interior point with Mehrotra's predictor-corrector on a reduced program, started
    from a strictly feasible theta (``start``, or a separating ellipse) moved towards ``guess``
    (WARM_STEP of the way, at most)."""
    th = _start(corners, obstacles) if start is None else start
    if th is None:
        return None, 0, SolveStatus.NO_START, math.inf, ""
    if guess is not None:
        d = guess - th
        rate = prob.M @ d
        room = prob.bounds() - prob.M @ th
        up = rate > 0
        t = min(1.0, _psd_step(th, d), float((room[up] / rate[up]).min()) if up.any() else 1.0)
        th = th + WARM_STEP * t * d
    if _compiled.AVAILABLE and COMPILED:
        return _mehrotra_compiled(prob, th, gap_tol)
    best: list = []     # [residual, theta, iteration, gap] of the best iterate that met the gap
    try:
        with np.errstate(divide="raise", invalid="raise", over="raise"):
            return _mehrotra(prob, th, gap_tol, best)
    except (FloatingPointError, np.linalg.LinAlgError, ZeroDivisionError, ValueError) as exc:
        return _best_or(best, (None, 0, SolveStatus.BREAKDOWN, math.inf, str(exc)))


def compiled_iteration_available() -> bool:
    """Whether the iteration runs compiled (numba installed, RAWSAFE_PURE_NUMPY not set)."""
    return _compiled.AVAILABLE


_STATUS = {_compiled.OPTIMAL: SolveStatus.OPTIMAL, _compiled.UNBOUNDED: SolveStatus.UNBOUNDED,
           _compiled.ITERATION_LIMIT: SolveStatus.ITERATION_LIMIT, _compiled.BREAKDOWN: SolveStatus.BREAKDOWN,
           _compiled.INACCURATE: SolveStatus.INACCURATE}


def _mehrotra_compiled(prob: _Reduced, th: np.ndarray, gap_tol: float):
    """``_mehrotra`` compiled (:mod:`rawsafe.filter._compiled`), returning what ``_solve_reduced`` returns."""
    cost = np.zeros(6) if prob.cost is None else np.asarray(prob.cost, dtype=float)
    x, it, code, eta, residual = _compiled.mehrotra(
        np.ascontiguousarray(prob.M, dtype=float), np.ascontiguousarray(prob.G, dtype=float).reshape(-1, 6),
        np.asarray(prob.weight, dtype=float), np.asarray(prob.bounds(), dtype=float), cost,
        1.0 if prob.log_det else 0.0, np.asarray(th, dtype=float), gap_tol, PD_MAX_ITER, PD_RESIDUAL_TOL,
        PD_INACCURATE_RESIDUAL, PD_STALL, STEP_FRACTION, NEWTON_REGULARISATION)
    status = _STATUS[code]
    if status == SolveStatus.BREAKDOWN:
        return None, it, status, math.inf, "a non-positive slack, cone or step (compiled iteration)"
    detail = f"dual residual {residual:.1e} (relative)" if status == SolveStatus.INACCURATE else ""
    return x, it, status, eta, detail


def _mehrotra(prob: _Reduced, th: np.ndarray, gap_tol: float, best: list):
    """The iterations.  Complementary pairs: slacks X = (s, sigma, lambda) of the hard rows
    (s = h - M theta), the hinge rows (sigma = lambda - c) and lambda >= 0, with multipliers
    Y = (z, u, w); and the cone pair S = P - I, Z.  Every per-row block of the Newton system is
    closed-form given dtheta (a = u / sigma, b = w / lambda, D = a + b), the cone's is HKM
    (dZ = S^-1 T - Z - sym(S^-1 dS Z)), leaving

        [H(-log det P) + K_HKM(S, Z) + M^T diag(z/s) M + G^T diag(ab/D) G] dtheta = rhs   (6 x 6).

    2 x 2 matrices are tuples (x11, x12, x22) of Python floats: numpy's per-call cost dominates here.
    The iterate is x = theta - (1, 0, 1, 0, 0, 0), so S = P - I is x[:3] itself: computed as P - I it
    would lose every digit once the cone is active (P -> I, as in the min-trace rule).
    """
    M, G, wt = prob.M, prob.G, prob.weight
    m, n = len(M), len(G)
    MG = np.vstack([M, G])
    MGt = np.ascontiguousarray(MG.T)
    cost = np.zeros(6) if prob.cost is None else prob.cost
    ld = 1.0 if prob.log_det else 0.0
    h = prob.bounds() - M @ _IDENTITY           # rows in x: M x <= h - M e, c = G x + (G e + 1)
    c0 = G @ _IDENTITY + 1.0
    x = th - _IDENTITY
    f = MG @ x
    Z = _inv2(*x[:3].tolist())
    lam = np.maximum(f[m:] + c0, 0.0) + 1.0
    Y = np.concatenate([1.0 / (h - f[:m]), 0.5 * wt, 0.5 * wt])
    n_pairs = m + 2 * n + 2                # the 2 x 2 cone counted as 2
    tv0 = np.zeros(m + 2 * n)
    for it in range(1, PD_MAX_ITER + 1):
        f = MG @ x
        c = f[m:] + c0
        if prob.log_det and (n == 0 or c.max() < -1.0):
            # every hinge row at f < -1 with the hard constraints strict: t theta stays feasible for
            # every t > 1 with lambda = 0 while -log det(t P) -> -inf (the caller checks the other rows)
            return x + _IDENTITY, it, SolveStatus.UNBOUNDED, math.inf, ""
        X = np.concatenate([h - f[:m], lam - c, lam])
        S = tuple(x[:3].tolist())
        Si, Pi = _inv2(*S), tuple(ld * v for v in _inv2(S[0] + 1.0, S[1], S[2] + 1.0))
        eta = float(X @ Y) + _dot2(S, Z)
        Mz, Gu = MGt[:, :m] @ Y[:m], MGt[:, m:] @ Y[m:m + n]
        r_th = Mz + Gu + cost
        r_th[:3] -= _pvec(Pi) + _pvec(Z)
        r_lam = wt - Y[m:m + n] - Y[m + n:]
        if eta <= gap_tol * max(1.0, abs(prob.objective(x + _IDENTITY))):
            scale = 1.0 + max(np.abs(Mz).max(), np.abs(Gu).max(), np.abs(_pvec(Pi)).max(), np.abs(_pvec(Z)).max(),
                              np.abs(cost).max())
            residual = max(np.abs(r_th).max(), np.abs(r_lam).max() if n else 0.0) / scale
            if residual <= PD_RESIDUAL_TOL:
                return x + _IDENTITY, it, SolveStatus.OPTIMAL, eta, ""
            if not best or residual < best[0]:
                best[:] = [residual, x + _IDENTITY, it, eta]
            elif it - best[2] >= PD_STALL:
                break
        R = Y / X                              # (z/s, a, b)
        D = R[m:m + n] + R[m + n:]
        W = R[:m + n].copy()
        W[m:] *= R[m + n:] / D                 # (z/s, ab/D)
        H = (MGt * W) @ MG
        H[:3, :3] += _cone_hessian(Si, Z, Pi)       # Pi is 0 without the log det term
        dsc = 1.0 / np.sqrt(np.abs(np.diag(H)))   # H spans many orders of magnitude near the optimum
        nt = _Newton(MG, MGt, m, X, Y, R, D, r_th, r_lam, S, Si, Z, dsc, H * np.outer(dsc, dsc))
        aff = nt.step(tv0, (0.0, 0.0, 0.0, 0.0))
        al = nt.max_step(*aff[1:])
        gap_aff = float((X + al * aff[1]) @ (Y + al * aff[2])) + _dot2(_axpy2(al, aff[3], S), _axpy2(al, aff[4], Z))
        target = eta / n_pairs * min(1.0, (gap_aff / eta) ** 3)
        dSdZ = _prod(aff[3], aff[4])
        dth, dX, dY, dS, dZ = nt.step(target - aff[1] * aff[2],
                                      (target - dSdZ[0], -dSdZ[1], -dSdZ[2], target - dSdZ[3]))
        al = STEP_FRACTION * nt.max_step(dX, dY, dS, dZ)
        x = x + al * dth
        Y = Y + al * dY
        lam = lam + al * dX[m + n:]
        Z = _axpy2(al, dZ, Z)
    return _best_or(best, (x + _IDENTITY, it, SolveStatus.ITERATION_LIMIT, math.inf, ""))


def _best_or(best: list, failed: tuple) -> tuple:
    """The best iterate that met the gap with a dual residual below PD_INACCURATE_RESIDUAL, as INACCURATE
    (the normal equations cannot reduce the residual further), else ``failed``."""
    if best and best[0] <= PD_INACCURATE_RESIDUAL:
        residual, th, _, eta = best
        return th, failed[1], SolveStatus.INACCURATE, eta, f"dual residual {residual:.1e} (relative)"
    return failed


_IDENTITY = np.array([1.0, 0.0, 1.0, 0.0, 0.0, 0.0])   # theta of f = |x|^2, i.e. P = I


class _Newton:
    """The Newton system at one iterate, factored once for the predictor and the corrector."""

    def __init__(self, MG, MGt, m, X, Y, R, D, r_th, r_lam, S, Si, Z, dsc, Hs) -> None:
        self.MG, self.MGt, self.m, self.n = MG, MGt, m, len(MG) - m
        self.X, self.Y, self.R, self.D, self.r_th, self.r_lam = X, Y, R, D, r_th, r_lam
        self.S, self.Si, self.Z, self.dsc, self.Hs = S, Si, Z, dsc, Hs
        self.a = R[m:m + self.n]
        self.aD = self.a / D

    def step(self, tv: np.ndarray, T: tuple):
        """Direction for X Y = tv (elementwise) and S Z = T (t11, t12, t21, t22): (dtheta, dX, dY, dS, dZ)."""
        m, n = self.m, self.n
        q = tv / self.X - self.Y               # (tau/s - z, kappa/sigma - u, omega/lambda - w)
        rho = q[m:m + n] + q[m + n:] - self.r_lam
        v = q[:m + n].copy()
        v[m:] -= self.aD * rho
        SiT = _sym_mul(self.Si, T)
        rhs = -self.r_th - self.MGt @ v
        rhs[:3] += _pvec(_sub2(SiT, self.Z))
        try:
            dth = self.dsc * np.linalg.solve(self.Hs, self.dsc * rhs)
        except np.linalg.LinAlgError:      # singular to rounding: the direction it cannot see stays put
            dth = self.dsc * np.linalg.solve(self.Hs + NEWTON_REGULARISATION * np.eye(6), self.dsc * rhs)
        fd = self.MG @ dth
        Gd = fd[m:]
        dlam = (rho + self.a * Gd) / self.D
        dX = np.concatenate([-fd[:m], dlam - Gd, dlam])
        dS = tuple(dth[:3].tolist())
        dZ = _sub2(_sub2(SiT, self.Z), _sym_mul3(self.Si, dS, self.Z))
        return dth, dX, q - self.R * dX, dS, dZ

    def max_step(self, dX, dY, dS, dZ) -> float:
        """Largest step (at most 1 / STEP_FRACTION) keeping X, Y, S and Z strictly positive."""
        return min(1.0 / STEP_FRACTION, _ratio(self.X, dX), _ratio(self.Y, dY), _pd_step(self.S, dS),
                   _pd_step(self.Z, dZ))


def _inv2(a: float, b: float, c: float) -> tuple[float, float, float]:
    det = a * c - b * b
    if not det > 0:
        raise np.linalg.LinAlgError(f"2 x 2 block not positive definite (det {det:.3g})")
    return (c / det, -b / det, a / det)


def _pvec(X: tuple) -> np.ndarray:
    """d/d(p11, p12, p22) of <X, P> for symmetric X."""
    return np.array([X[0], 2.0 * X[1], X[2]])


def _dot2(A: tuple, B: tuple) -> float:
    """<A, B> = tr(A B) for symmetric A, B."""
    return A[0] * B[0] + 2.0 * A[1] * B[1] + A[2] * B[2]


def _sub2(A: tuple, B: tuple) -> tuple:
    return (A[0] - B[0], A[1] - B[1], A[2] - B[2])


def _axpy2(t: float, A: tuple, B: tuple) -> tuple:
    return (B[0] + t * A[0], B[1] + t * A[1], B[2] + t * A[2])


def _prod(A: tuple, B: tuple) -> tuple[float, float, float, float]:
    """A B as (x11, x12, x21, x22) (not symmetric in general)."""
    return (A[0] * B[0] + A[1] * B[1], A[0] * B[1] + A[1] * B[2], A[1] * B[0] + A[2] * B[1], A[1] * B[1] + A[2] * B[2])


def _sym_mul(Si: tuple, T: tuple) -> tuple:
    """sym(S^-1 T) for T = (t11, t12, t21, t22), not necessarily symmetric."""
    x11, x12 = Si[0] * T[0] + Si[1] * T[2], Si[0] * T[1] + Si[1] * T[3]
    x21, x22 = Si[1] * T[0] + Si[2] * T[2], Si[1] * T[1] + Si[2] * T[3]
    return (x11, 0.5 * (x12 + x21), x22)


def _sym_mul3(Si: tuple, dS: tuple, Z: tuple) -> tuple:
    """sym(S^-1 dS Z)."""
    x = _prod(Si, dS)
    x11 = x[0] * Z[0] + x[1] * Z[1]
    x12 = x[0] * Z[1] + x[1] * Z[2]
    x21 = x[2] * Z[0] + x[3] * Z[1]
    x22 = x[2] * Z[1] + x[3] * Z[2]
    return (x11, 0.5 * (x12 + x21), x22)


def _cone_hessian(Si: tuple, Z: tuple, Pi: tuple) -> np.ndarray:
    """The (p11, p12, p22) block K_HKM + H(-log det P): entry (k, l) is
    <E_k, sym(S^-1 E_l Z)> + tr(P^-1 E_k P^-1 E_l), with E_k = dP / dp_k (see ``_trace_form``)."""
    return np.array(_trace_form(Si, Z)) + np.array(_trace_form(Pi, Pi))


def _trace_form(A: tuple, B: tuple) -> list:
    """T_kl = tr(E_k A E_l B) for symmetric 2 x 2 A = (a0, a1, a2), B, and E_1 = e1 e1^T,
    E_2 = e1 e2^T + e2 e1^T, E_3 = e2 e2^T (symmetric in k, l and in A, B)."""
    a0, a1, a2 = A
    b0, b1, b2 = B
    t12, t23 = a0 * b1 + a1 * b0, a2 * b1 + a1 * b2
    return [[a0 * b0, t12, a1 * b1], [t12, 2.0 * a1 * b1 + a0 * b2 + a2 * b0, t23], [a1 * b1, t23, a2 * b2]]


def _ratio(x: np.ndarray, dx: np.ndarray) -> float:
    """Largest step keeping x + step dx > 0, for x > 0: -1 / min(dx / x) if that is negative."""
    if not len(x):
        return math.inf
    lo = float((dx / x).min())
    return -1.0 / lo if lo < 0 else math.inf


def solve_structured(corners: np.ndarray, obstacles: np.ndarray, grid: np.ndarray, goal: np.ndarray, *,
                     gap_tol: float = GAP_TOL, subset: int | None = OBSTACLE_SECTORS, warm: np.ndarray | None = None
                     ) -> StructuredResult:
    """The paper's SDP by exact constraint and grid generation around reduced programs.

    ``warm`` is a guess of theta (the previous cycle's ellipse in this frame): it seeds the obstacle
    rows (every point it puts below f = WARM_LEVEL) and starts the coarse solve whose optimum guesses
    the signs of the grid rows.  ``subset`` sectors seed the obstacle rows too (None = all points).
    Neither changes the answer, only the work done.
    """
    t0 = time.perf_counter()
    G = np.vstack([quadric_rows(grid), quadric_rows(np.asarray(goal, dtype=float)[None])])
    obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 2)
    B_all = quadric_rows(obstacles) if len(obstacles) else np.zeros((0, 6))
    A = quadric_rows(corners)
    active = _initial_subset(corners, obstacles, subset)
    warm = None if warm is None or not np.all(np.isfinite(warm)) else np.asarray(warm, dtype=float)
    if warm is not None and len(obstacles):
        active |= _seed_rows(B_all, warm)
    guess, k = _coarse_guess(A, B_all, active, G, corners, obstacles, warm)
    if guess is not None and len(obstacles):
        active |= _seed_rows(B_all, guess)
    return _generate(corners, obstacles, A, B_all, G, active, guess, gap_tol, k, t0)


def _generate(corners, obstacles, A, B_all, G, active, guess, gap_tol, iters, t0) -> StructuredResult:
    """Row generation from a guess of theta: solve the reduced program, add the obstacle rows it violates
    and the grid rows whose guessed sign is wrong, repeat until none (see the module docstring)."""
    c = G @ guess + 1.0 if guess is not None else np.zeros(len(G))
    hinge = np.abs(c) < HINGE_BAND
    outside = ~hinge & (c > 0)
    rounds = 0

    def result(th, status, objective=math.nan, gap=math.inf, detail=""):
        return StructuredResult(th, objective, gap, iters, rounds, int(active.sum()), int(hinge.sum()),
                                time.perf_counter() - t0, status, detail)

    while True:
        rounds += 1
        prob = _reduced(A, B_all[active], G, hinge, outside)
        th, k, status, gap, detail = _solve_reduced(corners, prob, gap_tol, obstacles[active], guess)
        iters += k
        if status not in (SolveStatus.OPTIMAL, SolveStatus.UNBOUNDED) and _recession_direction(A, B_all, G) is not None:
            # no minimiser although some hinge row stays at f >= -1 (so no iterate showed the ray):
            # a feasible point is the start the unbounded-scene rules need
            th = th if th is not None else _start(corners, obstacles)
            if th is not None:
                return result(th, SolveStatus.UNBOUNDED, detail="a direction of unboundedness (LP)")
        if th is None or status not in (*ANSWERED, SolveStatus.UNBOUNDED):
            return result(np.full(6, np.nan) if th is None else th, status, detail=detail)
        c = G @ th + 1.0
        f_all = B_all @ th
        violated = (f_all <= 1.0) & ~active
        if status == SolveStatus.UNBOUNDED:
            wrong = ~hinge & (c >= -1.0)
        else:
            wrong = ~hinge & np.where(outside, c < 0.0, c > 0.0)
        if not violated.any() and not wrong.any():
            # every point left out is strictly feasible at theta and every guessed sign holds, so the
            # reduced program's certificate holds for the paper's: theta and its multipliers (zero for
            # the rows left out) give the same duality gap; an unbounded ray stays one
            if status == SolveStatus.UNBOUNDED:
                return result(th, status)
            return result(th, status, _Reduced(A, G, np.ones(len(G))).objective(th), gap, detail)   # every row
        hinge |= wrong | (np.abs(c) < HINGE_BAND)
        outside &= ~hinge
        if violated.any():
            worst = np.argsort(np.where(violated, f_all, np.inf))[: max(16, int(violated.sum() // 4))]
            active[worst[violated[worst]]] = True


def _reduced(A: np.ndarray, B: np.ndarray, G: np.ndarray, hinge: np.ndarray, outside: np.ndarray) -> _Reduced:
    rows, weight = G[hinge], np.ones(int(hinge.sum()))
    if outside.any():
        rows, weight = np.vstack([rows, G[outside].mean(axis=0)]), np.r_[weight, float(outside.sum())]
    return _Reduced(np.vstack([A, -B]), rows, weight)


def _coarse_guess(A, B_all, active, G, corners, obstacles, warm):
    """theta optimal for a weighted subsample of the grid (every COARSE-th row), the seeded obstacle rows
    and the goal at full weight: a guess of the signs of the grid rows, nothing more."""
    n = len(G) - 1
    pick = np.r_[np.arange(0, n, COARSE), n]
    weight = np.r_[np.full(len(pick) - 1, n / (len(pick) - 1)), 1.0]
    prob = _Reduced(np.vstack([A, -B_all[active]]), G[pick], weight)
    th, k, _, _, _ = _solve_reduced(corners, prob, COARSE_TOL, obstacles[active], warm)
    return (th if th is not None and np.all(np.isfinite(th)) else None), k


def _initial_subset(corners: np.ndarray, obstacles: np.ndarray, subset: int | None) -> np.ndarray:
    """The nearest obstacle point in each of ``subset`` angular sectors about the body (all if None)."""
    m = len(obstacles)
    if subset is None or m <= subset:
        return np.ones(m, dtype=bool)
    rel = obstacles - corners.mean(axis=0)
    dist = np.hypot(rel[:, 0], rel[:, 1])
    sector = ((np.arctan2(rel[:, 1], rel[:, 0]) + math.pi) / (2 * math.pi) * subset).astype(int) % subset
    nearest = np.full(subset, np.inf)
    np.minimum.at(nearest, sector, dist)
    return dist == nearest[sector]


def _seed_rows(B_all: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Obstacle rows a guess puts below f = WARM_LEVEL, at most WARM_ROWS of the lowest."""
    f = B_all @ theta
    low = np.flatnonzero(f < WARM_LEVEL)
    if len(low) > WARM_ROWS:
        low = low[np.argpartition(f[low], WARM_ROWS)[:WARM_ROWS]]
    seed = np.zeros(len(B_all), dtype=bool)
    seed[low] = True
    return seed


def solve_min_trace(corners: np.ndarray, obstacles: np.ndarray, grid: np.ndarray, goal: np.ndarray,
                    start: np.ndarray, r_lower_bound: float, *, soft_goal: bool = False,
                    gap_tol: float = GAP_TOL) -> StructuredResult:
    """The unbounded-scene programs of ``rawsafe.sdp``: min trace P with every grid point, the goal and the
    corners at f <= -1, the obstacles at f >= 1, r >= -r_lower_bound, P >= I; with ``soft_goal``,
    min trace P + nu with the goal at f <= -1 + nu, nu >= 0 instead (a goal too far for r >= -rb).

    ``start`` is the unbounded ray found by ``solve_structured`` (every grid point and the goal
    strictly inside); scaled, or pushed up in r by a phase one (max r), it starts the same
    primal-dual method (without the log det term, with a linear cost), whose gap certifies the optimum.
    """
    t0 = time.perf_counter()
    obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 2)
    goal_row = quadric_rows(np.asarray(goal, float)[None])
    G_all = quadric_rows(np.asarray(grid, dtype=float))
    rows = [quadric_rows(corners)] + ([] if soft_goal else [goal_row]) + [-quadric_rows(obstacles)]
    fixed = np.vstack(rows + [-np.eye(6)[5:6]])
    h_fixed = np.concatenate([-np.ones(len(fixed) - 1), [r_lower_bound]])
    hard = np.vstack([fixed, G_all])
    h_hard = np.concatenate([h_fixed, -np.ones(len(G_all))])
    # {f <= -1} is convex: it holds the grid iff it holds the grid's hull vertices; rows the float hull
    # missed (points within rounding of a facet) are added below when they are violated
    active = np.zeros(len(G_all), dtype=bool)
    active[_hull_vertices(np.asarray(grid, dtype=float))] = True
    ray = np.array(start, dtype=float)
    th, iters = _scaled_start(ray, hard, h_hard), 0
    why, detail = SolveStatus.NO_START, ""
    if th is None:   # raise r above -rb: max r over the other rows
        th, iters, why, detail = _highest_r(np.vstack([fixed[:-1], G_all[active]]), r_lower_bound)
    if th is None or not _strictly_feasible(th, hard, h_hard):
        return StructuredResult(np.full(6, np.nan), math.nan, math.inf, iters, 1, len(obstacles), int(active.sum()),
                                time.perf_counter() - t0, why, detail)
    rounds = 0
    while True:
        rounds += 1
        prob = _Reduced(np.vstack([fixed, G_all[active]]), goal_row if soft_goal else np.zeros((0, 6)),
                        np.ones(1 if soft_goal else 0), np.concatenate([h_fixed, -np.ones(int(active.sum()))]),
                        _IDENTITY, False)                      # cost: trace P = <I, P>
        sol, k, status, gap, detail = _solve_reduced(corners, prob, gap_tol, obstacles, start=th)
        iters += k
        ok = sol is not None and status in ANSWERED
        violated = ~active & (G_all @ sol > -1.0) if ok else np.zeros(len(G_all), dtype=bool)
        if not violated.any():
            return StructuredResult(sol if sol is not None else np.full(6, np.nan),
                                    prob.objective(sol) if ok else math.nan, gap if ok else math.inf, iters, rounds,
                                    len(obstacles), int(active.sum()), time.perf_counter() - t0, status, detail)
        active |= violated


@functools.lru_cache(maxsize=8)
def _hull_vertices_cached(key: bytes, n: int) -> np.ndarray:
    hull = convex_hull_indices(np.frombuffer(key, dtype=float).reshape(n, 2))
    hull.setflags(write=False)   # shared through the cache
    return hull


def _hull_vertices(points: np.ndarray) -> np.ndarray:
    """Indices of the convex-hull vertices of ``points`` (cached: the FOV grid rarely changes).  Points on
    an edge are dropped; rows missed through rounding are added back by the caller's check."""
    return _hull_vertices_cached(np.ascontiguousarray(points, dtype=float).tobytes(), len(points))


def _strictly_feasible(th: np.ndarray, M: np.ndarray, h: np.ndarray) -> bool:
    return bool((M @ th < h).all()) and th[0] > 1.0 and (th[0] - 1.0) * (th[2] - 1.0) > th[1] ** 2


def _scaled_start(ray: np.ndarray, M: np.ndarray, h: np.ndarray) -> np.ndarray | None:
    """t ray strictly inside {M theta < h, P > I} for some t > 0, or None.  Rows with h < 0 need
    t > h / (M ray) (M ray < 0 on the ray), rows with h > 0 and M ray > 0 need t < h / (M ray),
    P > I needs t > 1 / lambda_min(P); the geometric mean of the bounds, with margin, is taken."""
    f = M @ ray
    lam_min = 0.5 * (ray[0] + ray[2]) - math.hypot(0.5 * (ray[0] - ray[2]), ray[1])
    neg = h < 0
    if lam_min <= 0 or (f[neg] >= 0).any():
        return None
    lo = max(float(np.max(h[neg] / f[neg])), 1.0 / lam_min)
    up = (~neg) & (f > 0)
    hi = float(np.min(h[up] / f[up])) if up.any() else math.inf
    if not hi > 4.0 * lo:
        return None
    th = ray * (2.0 * lo if math.isinf(hi) else math.sqrt(lo * hi))
    return th if _strictly_feasible(th, M, h) else None


def _cut_rows(U: np.ndarray) -> np.ndarray:
    """Rows -u^T P u in theta, one per unit direction u (a row of U): cut <= -1 is u^T P u >= 1."""
    return np.hstack([-np.stack([U[:, 0] ** 2, 2 * U[:, 0] * U[:, 1], U[:, 1] ** 2], axis=1), np.zeros((len(U), 3))])


def _first_cuts() -> list[np.ndarray]:
    return [np.array([math.cos(a), math.sin(a)]) for a in np.linspace(0.0, math.pi, PHASE_ONE_DIRECTIONS,
                                                                      endpoint=False)]


def _recession_direction(A: np.ndarray, B: np.ndarray, G: np.ndarray) -> np.ndarray | None:
    """A direction d of unboundedness of the paper's program, or None: A d <= 0 (corners), B d >= 0
    (obstacles), G d <= 0 (every grid row, the goal last), d_P >= 0 with trace d_P = 1.  Along
    theta + t d every constraint keeps holding, lambda stays put and -log det(P + t d_P) -> -inf, so the
    program has no minimiser.  An LP (HiGHS) with Kelley's cuts u^T d_P u >= 0 for P >= 0, rows normalised;
    d is returned once d_P's smallest eigenvalue is >= -RECESSION_TOL."""
    from scipy.optimize import linprog

    every = np.vstack([A, -B, G])
    every = every / np.linalg.norm(every, axis=1)[:, None]
    # f_d is convex (d_P >= 0): it is <= 0 on the grid iff on the grid's hull vertices (all rows checked below)
    hull = _hull_vertices(G[:-1, 3:5])
    rows = np.vstack([every[:len(A) + len(B)], every[len(A) + len(B) + hull], every[-1:]])
    cuts = _first_cuts()
    for _ in range(PHASE_ONE_MAX_CUTS):
        A_ub = np.vstack([rows, _cut_rows(np.array(cuts))])
        res = linprog(np.zeros(6), A_ub=A_ub, b_ub=np.zeros(len(A_ub)), A_eq=np.array([[1.0, 0, 1.0, 0, 0, 0]]),
                      b_eq=[1.0], bounds=[(-LP_BOX, LP_BOX)] * 6, method="highs")
        if res.status != 0:
            return None
        d = res.x
        eig, vec = np.linalg.eigh(np.array([[d[0], d[1]], [d[1], d[2]]]))
        if eig[0] >= -RECESSION_TOL:
            return d if float((every @ d).max()) <= RECESSION_TOL else None
        cuts.append(vec[:, 0])
    return None


def _highest_r(M: np.ndarray, rb: float):
    """Phase one: a central strictly feasible theta of M theta <= -1, P >= I, r >= -rb (1 - R_BOUND_MARGIN),
    or the proof that there is none, by Kelley's cutting planes on P >= I (LPs, HiGHS).

    The LP maximises a margin t <= 1 by which every row (normalised), r's bound and the cuts
    u^T P u >= 1 hold; P >= I iff every such cut holds, so each LP relaxes the program and t <= 0 proves
    it has no strictly feasible point.  The LP starts with PHASE_ONE_DIRECTIONS cuts and adds the
    eigenvector of P's smallest eigenvalue until that eigenvalue is >= 1 + t / 2.

    Returns (theta, LPs solved, OPTIMAL, "") or (None, LPs solved, status, detail), the status
    R_BOUND_INFEASIBLE when no margin t > LP_MIN_MARGIN exists."""
    from scipy.optimize import linprog

    norms = np.linalg.norm(M, axis=1)
    rows = np.vstack([M / norms[:, None], -np.eye(6)[5:6]])
    h = np.r_[-1.0 / norms, rb * (1 - R_BOUND_MARGIN)]
    cuts = _first_cuts()
    for k in range(1, PHASE_ONE_MAX_CUTS + 1):
        U = np.array(cuts)
        A = np.vstack([rows, _cut_rows(U)])
        res = linprog(-np.eye(7)[6], A_ub=np.hstack([A, np.ones((len(A), 1))]), b_ub=np.r_[h, -np.ones(len(U))],
                      bounds=[(None, None)] * 6 + [(None, 1.0)], method="highs")
        if res.status != 0:
            return None, k, SolveStatus.ERROR, f"phase one: {res.message}"
        th, t = res.x[:6], res.x[6]
        if t <= LP_MIN_MARGIN:                         # a relaxation: no strictly feasible point
            return None, k, SolveStatus.R_BOUND_INFEASIBLE, "phase one: no r above -rb"
        eig, vec = np.linalg.eigh(np.array([[th[0], th[1]], [th[1], th[2]]]))
        if eig[0] >= 1.0 + 0.5 * t:
            return th, k, SolveStatus.OPTIMAL, ""
        cuts.append(vec[:, 0])
    return None, PHASE_ONE_MAX_CUTS, SolveStatus.ITERATION_LIMIT, "phase one: cut limit"
