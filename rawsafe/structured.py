"""A structured solver for exactly the paper's SDP, with a 6 x 6 Newton system per iteration.

The program (see :mod:`rawsafe.sdp`) has six unknowns theta = (p11, p12, p22, q1, q2, r) and a
slack per grid point.  Log-barrier path following (Boyd & Vandenberghe, §11.3) on

    Phi_t(theta, lambda, nu) = t (nu + sum_j lambda_j - log det P) - sum_k log(-1 - f(corner_k))
        - sum_i log(f(z_i) - 1) - sum_j [log(lambda_j - c_j) + log lambda_j] - [same for nu]
        - log det(P - I),          c_j = f(gamma_j) + 1,

eliminates every slack *exactly*: for fixed theta the minimising lambda_j solves
t = 1/(lambda - c) + 1/lambda, a quadratic with the positive root
lambda* = ((t c + 2) + sqrt(t^2 c^2 + 4)) / (2 t) (evaluated in a cancellation-free form), and by
the envelope theorem d/dc [t lambda* - log(lambda* - c) - log lambda*] = 1/(lambda* - c).  What is
left is a smooth self-concordant function of six variables: Newton's method on it needs one
6 x 6 solve per step and O(N + m) vectorised work.  At the central point of parameter t the
barrier multipliers are dual feasible with duality gap theta_bar / t (theta_bar = K + m + 2N + 4,
the barrier parameter), which is the optimality certificate reported; the hinge objective
nu + sum max(0, c_j) - log det P of the returned theta is never above the barrier objective.

Exact constraint generation: solve with a subset of the obstacle points (the nearest per
angular sector around the body), add every point with f < 1, repeat until none violates.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .sdp import quadric_rows

MU = 40.0            # barrier parameter growth per outer iteration
T0 = 1e-3            # initial barrier parameter
NEWTON_TOL = 1e-5    # centring stops at Newton decrement^2 / 2 below this (objective error ~ this / t)
MAX_NEWTON = 200
NEAR_OPTIMAL_GAP = 1e-4   # relative gap bound accepted when the path cannot be followed to gap_tol


@dataclass(frozen=True)
class StructuredResult:
    """theta, its hinge objective, the duality-gap bound, and work done."""

    theta: np.ndarray
    objective: float
    gap_bound: float
    iterations: int
    rounds: int
    n_constraints: int
    seconds: float
    status: str


def _lambda_terms(c: np.ndarray, t: float):
    """lambda*(c), lambda* - c, d/dc of the eliminated term (1/(lambda* - c)) and its derivative (> 0)."""
    tc = t * c
    s = np.sqrt(tc * tc + 4.0)
    big = s + np.abs(tc)
    small = 4.0 / big
    pos = tc >= 0
    s_minus_tc = np.where(pos, small, big)    # s - tc without cancellation
    lam = (2.0 + np.where(pos, big, small)) / (2.0 * t)
    gap = (2.0 + s_minus_tc) / (2.0 * t)      # lambda* - c
    d1 = 1.0 / gap
    d2 = (0.5 * s_minus_tc / s) * d1 * d1
    return lam, gap, d1, d2


def _logdet3(a: float, b: float, c: float):
    D = a * c - b * b
    gD = np.array([c, -2.0 * b, a])
    HD = np.array([[0.0, 0.0, 1.0], [0.0, -2.0, 0.0], [1.0, 0.0, 0.0]])
    return math.log(D), gD / D, HD / D - np.outer(gD, gD) / (D * D)


class _Barrier:
    def __init__(self, A: np.ndarray, B: np.ndarray, G: np.ndarray) -> None:
        self.A, self.B, self.G = A, B, G   # corners, obstacles, grid + goal rows
        self.GG = (G[:, :, None] * G[:, None, :]).reshape(len(G), 36)  # rows g g^T, for the Hessian
        self.nbar = len(A) + len(B) + 2 * len(G) + 2

    def inside(self, th: np.ndarray) -> bool:
        if (self.A @ th >= -1.0).any() or (len(self.B) and (self.B @ th <= 1.0).any()):
            return False
        a, b, c = th[0] - 1.0, th[1], th[2] - 1.0
        return a > 0 and a * c - b * b > 0

    def value(self, th: np.ndarray, t: float) -> float:
        lam, gap, _, _ = _lambda_terms(self.G @ th + 1.0, t)
        sc = -1.0 - self.A @ th
        so = self.B @ th - 1.0
        return float(t * (lam.sum() - math.log(th[0] * th[2] - th[1] ** 2)) - np.log(sc).sum() - np.log(so).sum()
                     - np.log(gap).sum() - np.log(lam).sum()
                     - math.log((th[0] - 1.0) * (th[2] - 1.0) - th[1] ** 2))

    def derivatives(self, th: np.ndarray, t: float):
        _, _, d1, d2 = _lambda_terms(self.G @ th + 1.0, t)
        sc = -1.0 - self.A @ th
        so = self.B @ th - 1.0
        _, gP, HP = _logdet3(th[0], th[1], th[2])
        _, gS, HS = _logdet3(th[0] - 1.0, th[1], th[2] - 1.0)
        g = self.A.T @ (1.0 / sc) - self.B.T @ (1.0 / so) + self.G.T @ d1
        H = (self.A.T * sc**-2) @ self.A + (self.B.T * so**-2) @ self.B + (d2 @ self.GG).reshape(6, 6)
        g[:3] += -t * gP - gS
        H[:3, :3] += -t * HP - HS
        return g, H

    def max_step(self, th: np.ndarray, d: np.ndarray) -> float:
        """Largest step keeping the linear hard constraints and P - I > 0 strict (ratio test, exact)."""
        step = math.inf
        for M, sign in ((self.A, -1.0), (self.B, 1.0)):
            if len(M) == 0:
                continue
            slack = sign * (M @ th) - 1.0 * 1.0 if sign > 0 else -1.0 - M @ th
            rate = sign * (M @ d)
            neg = rate < 0
            if neg.any():
                step = min(step, float(np.min(slack[neg] / -rate[neg])))
        return min(step, _psd_step(th, d))


class _LinearBarrier:
    """Barrier for min cost . theta s.t. M theta < h, P - I > 0 (the unbounded-scene rule of ``rawsafe.sdp``)."""

    def __init__(self, M: np.ndarray, h: np.ndarray, cost: np.ndarray) -> None:
        self.M, self.h, self.cost = M, h, cost
        self.nbar = len(M) + 2

    def inside(self, th: np.ndarray) -> bool:
        a, b, c = th[0] - 1.0, th[1], th[2] - 1.0
        return bool((self.M @ th < self.h).all()) and a > 0 and a * c - b * b > 0

    def value(self, th: np.ndarray, t: float) -> float:
        return float(t * (self.cost @ th) - np.log(self.h - self.M @ th).sum()
                     - math.log((th[0] - 1.0) * (th[2] - 1.0) - th[1] ** 2))

    def derivatives(self, th: np.ndarray, t: float):
        sl = self.h - self.M @ th
        _, gS, HS = _logdet3(th[0] - 1.0, th[1], th[2] - 1.0)
        g = self.M.T @ (1.0 / sl)
        H = (self.M.T * sl**-2) @ self.M
        g += t * self.cost
        g[:3] -= gS
        H[:3, :3] -= HS
        return g, H

    def max_step(self, th: np.ndarray, d: np.ndarray) -> float:
        rate = self.M @ d
        pos = rate > 0
        step = float(np.min((self.h - self.M @ th)[pos] / rate[pos])) if pos.any() else math.inf
        return min(step, _psd_step(th, d))


def _psd_step(th: np.ndarray, d: np.ndarray) -> float:
    """Largest s keeping P - I + s dP positive definite (exact for 2 x 2)."""
    a, b, c = th[0] - 1.0, th[1], th[2] - 1.0
    da, db, dc = d[0], d[1], d[2]
    # det(S + s dS) = (a + s da)(c + s dc) - (b + s db)^2 = k2 s^2 + k1 s + k0 > 0
    k2, k1, k0 = da * dc - db * db, a * dc + c * da - 2 * b * db, a * c - b * b
    step = _first_positive_root(k2, k1, k0)
    for x, dx in ((a, da), (c, dc)):
        if dx < 0:
            step = min(step, -x / dx)
    return step


def _first_positive_root(a: float, b: float, c: float) -> float:
    """Smallest s > 0 with a s^2 + b s + c = 0 (c > 0), or inf."""
    if a == 0.0:
        return -c / b if b < 0 else math.inf
    disc = b * b - 4 * a * c
    if disc < 0:
        return math.inf
    q = -0.5 * (b + math.copysign(math.sqrt(disc), b))
    roots = [r for r in (q / a, c / q if q != 0 else math.inf) if r > 0]
    return min(roots, default=math.inf)


def _centre(bar: _Barrier | _LinearBarrier, th: np.ndarray, t: float) -> tuple[np.ndarray, int, bool]:
    for k in range(1, MAX_NEWTON + 1):
        g, H = bar.derivatives(th, t)
        try:
            d = -np.linalg.solve(H, g)
        except np.linalg.LinAlgError:
            return th, k, False
        dec2 = float(-(g @ d))
        if dec2 / 2 <= NEWTON_TOL:
            return th, k, True
        step = min(1.0, 0.99 * bar.max_step(th, d))
        f0 = bar.value(th, t)
        while step > 1e-12:
            cand = th + step * d
            if bar.inside(cand):
                f1 = bar.value(cand, t)
                if f1 <= f0 - 0.01 * step * dec2 or abs(f1 - f0) <= 1e-13 * abs(f0):
                    break
            step *= 0.5
        else:
            return th, k, dec2 / 2 <= 1e-6
        th = cand
        if np.abs(th).max() > 1e12:
            return th, k, False
    return th, MAX_NEWTON, False


def _start(corners: np.ndarray, obstacles: np.ndarray) -> np.ndarray | None:
    """A strictly feasible theta: a separating ellipse about the body, scaled until the margins hold."""
    c = corners.mean(axis=0)
    half = np.abs(corners - c).max(axis=0)
    for aspect in (1.0, 0.5, 2.0, 0.25, 4.0, 0.1, 10.0, 0.03, 30.0):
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
    return None


def hinge_objective(th: np.ndarray, G: np.ndarray) -> float:
    return float(np.maximum(0.0, G @ th + 1.0).sum() - math.log(th[0] * th[2] - th[1] ** 2))


def _solve_subset(corners, obstacles, G, gap_tol):
    A = quadric_rows(corners)
    B = quadric_rows(obstacles) if len(obstacles) else np.zeros((0, 6))
    bar = _Barrier(A, B, G)
    th = _start(corners, obstacles)
    if th is None:
        return None, 0, "no strictly feasible start", math.inf
    t, iters = T0, 0
    last: tuple[np.ndarray, float] | None = None   # the last central point and its gap bound
    while True:
        th, k, ok = _centre(bar, th, t)
        iters += k
        if (bar.G @ th < -1.0).all() and bar.inside(th):
            # every grid point and the goal at f < -1 with the hard constraints strict: t theta stays
            # feasible for every t > 1 with lambda = nu = 0 while -log det(t P) -> -inf
            return th, iters, "unbounded", math.inf
        if not ok:
            # Late in the path a few slacks near 0 make the Newton system numerically singular;
            # the last central point is still a certified answer, with its (larger) gap bound.
            if last is not None and last[1] <= NEAR_OPTIMAL_GAP * max(1.0, abs(hinge_objective(last[0], G))):
                return last[0], iters, "near-optimal", last[1]
            return th, iters, "centring failed", math.inf
        last = (th, bar.nbar / t)
        obj = hinge_objective(th, G)
        if bar.nbar / t <= gap_tol * max(1.0, abs(obj)):
            return th, iters, "optimal", bar.nbar / t
        t *= MU
        if t > 1e16:
            return th, iters, "barrier parameter overflow", math.inf


def solve_structured(corners: np.ndarray, obstacles: np.ndarray, grid: np.ndarray, goal: np.ndarray, *,
                     gap_tol: float = 5e-8, subset: int | None = 48
                     ) -> StructuredResult:
    """The paper's SDP; ``subset`` obstacle points to start constraint generation (None = all)."""
    t0 = time.perf_counter()
    G = np.vstack([quadric_rows(grid), quadric_rows(np.asarray(goal, dtype=float)[None])])
    obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 2)
    active = _initial_subset(corners, obstacles, subset)
    iters = rounds = 0
    while True:
        rounds += 1
        th, k, status, gap = _solve_subset(corners, obstacles[active], G, gap_tol)
        iters += k
        if th is None or status not in ("optimal", "near-optimal"):
            return StructuredResult(np.full(6, np.nan) if th is None else th, math.nan, math.inf, iters, rounds,
                                    int(active.sum()), time.perf_counter() - t0, status)
        f_all = quadric_rows(obstacles) @ th if len(obstacles) else np.zeros(0)
        violated = (f_all <= 1.0) & ~active
        if not violated.any():
            # the points left out are strictly feasible at theta, so theta and the multipliers of the
            # subset problem (zero for the others) certify the same gap for the full problem
            return StructuredResult(th, hinge_objective(th, G), gap, iters, rounds, int(active.sum()),
                                    time.perf_counter() - t0, status)
        worst = np.argsort(np.where(violated, f_all, np.inf))[: max(16, int(violated.sum() // 4))]
        active[worst[violated[worst]]] = True


def _initial_subset(corners: np.ndarray, obstacles: np.ndarray, subset: int | None) -> np.ndarray:
    m = len(obstacles)
    if subset is None or m <= subset:
        return np.ones(m, dtype=bool)
    c = corners.mean(axis=0)
    rel = obstacles - c
    dist = np.hypot(rel[:, 0], rel[:, 1])
    sector = ((np.arctan2(rel[:, 1], rel[:, 0]) + math.pi) / (2 * math.pi) * subset).astype(int) % subset
    active = np.zeros(m, dtype=bool)
    order = np.lexsort((dist, sector))
    first = np.ones(m, dtype=bool)
    first[1:] = sector[order][1:] != sector[order][:-1]
    active[order[first]] = True
    return active


def solve_min_trace(corners: np.ndarray, obstacles: np.ndarray, grid: np.ndarray, goal: np.ndarray,
                    start: np.ndarray, r_lower_bound: float, *, gap_tol: float = 5e-8) -> StructuredResult:
    """The unbounded-scene program of ``rawsafe.sdp``: min trace P with every grid point, the goal and the
    corners at f <= -1, the obstacles at f >= 1, r >= -r_lower_bound, P >= I.

    ``start`` must be strictly feasible (the unbounded ray found by ``solve_structured``); the
    duality-gap bound theta_bar / t certifies the optimum as for the paper's program.
    """
    t0 = time.perf_counter()
    obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 2)
    rows = [quadric_rows(corners), quadric_rows(grid), quadric_rows(np.asarray(goal, float)[None]),
            -quadric_rows(obstacles), -np.eye(6)[5:6]]
    M = np.vstack(rows)
    h = np.concatenate([-np.ones(len(M) - 1), [r_lower_bound]])
    bar = _LinearBarrier(M, h, np.array([1.0, 0.0, 1.0, 0.0, 0.0, 0.0]))
    th, iters = _phase_one(np.array(start, dtype=float), M[:-1], h[:-1], r_lower_bound)
    if th is None or not bar.inside(th):
        return StructuredResult(np.full(6, np.nan), math.nan, math.inf, iters, 1, len(obstacles),
                                time.perf_counter() - t0, "no strictly feasible start with r > -rb")
    t, status = bar.nbar / (th[0] + th[2]), "barrier parameter overflow"
    while t < 1e16:
        th, k, ok = _centre(bar, th, t)
        iters += k
        if not ok:
            status = "centring failed"
            break
        if bar.nbar / t <= gap_tol * (th[0] + th[2]):
            status = "optimal"
            break
        t *= MU
    return StructuredResult(th, float(th[0] + th[2]), bar.nbar / t if status == "optimal" else math.inf, iters, 1,
                            len(obstacles), time.perf_counter() - t0, status)


def _phase_one(th: np.ndarray, M: np.ndarray, h: np.ndarray, rb: float) -> tuple[np.ndarray | None, int]:
    """From a strictly feasible ray point, maximise r (same barrier) until r > -rb holds strictly."""
    f = M @ th
    lam_min = 0.5 * (th[0] + th[2]) - math.hypot(0.5 * (th[0] - th[2]), th[1])
    if (f >= h).any() or lam_min <= 0:
        return None, 0
    # scale to margins of about 2 (f scales with theta, and so do the margins and P)
    th = th * 2.0 * max(float(np.max(h / f)), 1.0 / lam_min)
    bar = _LinearBarrier(M, h, -np.eye(6)[5])
    t, iters = 1.0, 0
    while th[5] <= -rb * (1 - 1e-3) and t < 1e12:
        th, k, _ = _centre(bar, th, t)
        iters += k
        t *= MU
    return (th if th[5] > -rb * (1 - 1e-3) else None), iters
