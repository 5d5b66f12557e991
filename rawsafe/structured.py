"""A structured solver for exactly the paper's SDP, with a 6 x 6 Newton system per iteration.

The program (see :mod:`rawsafe.sdp`) has six unknowns theta = (p11, p12, p22, q1, q2, r) and a
slack lambda_j per grid point (the goal's nu is the last one):

    minimise   sum_j lambda_j - log det P
    subject to A theta <= -1 (corners), B theta >= 1 (obstacles), G theta + 1 <= lambda, lambda >= 0,
               S = P - I >= 0.

A primal-dual interior-point method (Mehrotra predictor-corrector; multipliers z, u, w for the
linear rows and a 2 x 2 Z for the cone, HKM direction) solves it.  The Newton system is
(6 + N) + 2N + m + 3 square, but every per-point block is 2 x 2 and diagonal: with
sigma_j = lambda_j - c_j, a = u/sigma, b = w/lambda, the step in (lambda_j, u_j, w_j) is
closed-form given dtheta, which leaves

    [H(-log det P) + K_HKM(S, Z) + M^T diag(z/s) M + G^T diag(ab/(a+b)) G] dtheta = rhs

(6 x 6, O(N + m) vectorised work per iteration).  ``optimal`` means the surrogate duality gap
z.s + u.sigma + w.lambda + <Z, S> is below ``gap_tol`` relative to the objective and the dual
residual (gradient of the Lagrangian) below 1e-9 relative to its largest term: the reported
gap is the optimality certificate.

Exact constraint generation: solve with a subset of the obstacle points (the nearest per
angular sector around the body), add every point with f < 1, repeat until none violates.
Unbounded scenes (every grid point and the goal strictly at f < -1) are detected on the way;
their min-trace-P rule is solved by log-barrier path following (``solve_min_trace``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .sdp import quadric_rows

MU = 40.0            # barrier parameter growth per outer iteration
NEWTON_TOL = 1e-5    # centring stops at Newton decrement^2 / 2 below this (objective error ~ this / t)
MAX_NEWTON = 200
PD_MAX_ITER = 60
PD_RESIDUAL_TOL = 1e-9   # dual residual relative to its largest term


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


def _logdet3(a: float, b: float, c: float):
    D = a * c - b * b
    gD = np.array([c, -2.0 * b, a])
    HD = np.array([[0.0, 0.0, 1.0], [0.0, -2.0, 0.0], [1.0, 0.0, 0.0]])
    return math.log(D), gD / D, HD / D - np.outer(gD, gD) / (D * D)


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


def _centre(bar: _LinearBarrier, th: np.ndarray, t: float) -> tuple[np.ndarray, int, bool]:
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
                  bounds=[(-1e3, 1e3)] * 6 + [(None, 1.0)], method="highs")
    if res.status != 0 or res.x[6] <= 1e-9:
        return None
    return res.x[:6] * (2.0 / res.x[6])


def hinge_objective(th: np.ndarray, G: np.ndarray) -> float:
    return float(np.maximum(0.0, G @ th + 1.0).sum() - math.log(th[0] * th[2] - th[1] ** 2))


def _solve_subset(corners, obstacles, G, gap_tol):
    """Primal-dual interior point with Mehrotra's predictor-corrector on the paper's program."""
    A = quadric_rows(corners)
    B = quadric_rows(obstacles) if len(obstacles) else np.zeros((0, 6))
    M = np.vstack([A, -B])                      # hard rows M theta <= -1
    th = _start(corners, obstacles)
    if th is None:
        return None, 0, "no strictly feasible start", math.inf
    n = len(G)
    y = _PDPoint(th, np.maximum(G @ th + 1.0, 0.0) + 1.0, 1.0 / (-1.0 - M @ th), np.full(n, 0.5), np.full(n, 0.5),
                 np.linalg.inv(_mat(th) - np.eye(2)))
    try:
        with np.errstate(divide="raise", invalid="raise", over="raise"):
            return _mehrotra(M, G, y, gap_tol)
    except (FloatingPointError, np.linalg.LinAlgError) as exc:
        return None, 0, f"numerical breakdown ({exc})", math.inf


def _mehrotra(M: np.ndarray, G: np.ndarray, y: _PDPoint, gap_tol: float):
    n_pairs = len(M) + 2 * len(G) + 2                # the 2 x 2 cone counted as 2
    for it in range(1, PD_MAX_ITER + 1):
        kkt = _KKT(M, G, y)
        if (kkt.c < -1.0).all():
            # every grid point and the goal at f < -1 with the hard constraints strict: t theta stays
            # feasible for every t > 1 with lambda = nu = 0 while -log det(t P) -> -inf
            return y.th, it, "unbounded", math.inf
        eta = kkt.gap(y)
        small_gap = eta <= gap_tol * max(1.0, abs(hinge_objective(y.th, G)))
        if small_gap and np.abs(kkt.r_dual).max() <= PD_RESIDUAL_TOL * kkt.r_scale:
            return y.th, it, "optimal", eta
        mu = eta / n_pairs
        zeros_h, zeros_n = np.zeros(len(M)), np.zeros(len(G))
        aff, ds, dsig = kkt.step(zeros_h, zeros_n, zeros_n, np.zeros((2, 2)))
        a_aff = kkt.max_step(aff, ds, dsig)
        gap_aff = kkt.gap(y.moved(aff, a_aff), ds * a_aff, dsig * a_aff, aff.th * a_aff)
        target = mu * min(1.0, (gap_aff / eta) ** 3)
        d, ds, dsig = kkt.step(target - ds * aff.z, target - dsig * aff.u, target - aff.lam * aff.w,
                               target * np.eye(2) - _mat(aff.th) @ aff.Z)
        y = y.moved(d, 0.99 * kkt.max_step(d, ds, dsig))
    return y.th, PD_MAX_ITER, "iteration limit", math.inf


def _mat(v: np.ndarray) -> np.ndarray:
    return np.array([[v[0], v[1]], [v[1], v[2]]])


def _pvec(X: np.ndarray) -> np.ndarray:
    """d/d(p11, p12, p22) of <X, P> for symmetric X."""
    return np.array([X[0, 0], 2.0 * X[0, 1], X[1, 1]])


_BASIS = (np.array([[1.0, 0.0], [0.0, 0.0]]), np.array([[0.0, 1.0], [1.0, 0.0]]), np.array([[0.0, 0.0], [0.0, 1.0]]))


@dataclass(frozen=True)
class _PDPoint:
    th: np.ndarray    # (p11, p12, p22, q1, q2, r)
    lam: np.ndarray   # slacks of the grid points and the goal
    z: np.ndarray     # multipliers of the hard rows M theta <= -1
    u: np.ndarray     # multipliers of G theta + 1 <= lambda
    w: np.ndarray     # multipliers of lambda >= 0
    Z: np.ndarray     # 2 x 2 multiplier of P - I >= 0

    def moved(self, d: _PDPoint, step: float) -> _PDPoint:
        return _PDPoint(*(a + step * b for a, b in zip(
            (self.th, self.lam, self.z, self.u, self.w, self.Z), (d.th, d.lam, d.z, d.u, d.w, d.Z), strict=True)))


class _KKT:
    """The KKT system at a point, linearised once per iteration (predictor and corrector share it).

    Per grid point the step in (lambda, u, w) is solved for in closed form (sigma = lambda - c,
    a = u / sigma, b = w / lambda), the cone's by dZ = S^-1 T - Z - sym(S^-1 dS Z) (HKM), leaving

        [H(-log det P) + K_HKM + M^T (Z/S) M + G^T diag(ab/(a+b)) G] dtheta = rhs   (6 x 6).
    """

    def __init__(self, M: np.ndarray, G: np.ndarray, y: _PDPoint) -> None:
        self.M, self.G, self.y = M, G, y
        self.c = G @ y.th + 1.0
        self.s, self.sig, self.S = -1.0 - M @ y.th, y.lam - self.c, _mat(y.th) - np.eye(2)
        self.Si = np.linalg.inv(self.S)
        self.a, self.b = y.u / self.sig, y.w / y.lam
        self.D = self.a + self.b
        _, _, HP = _logdet3(y.th[0], y.th[1], y.th[2])
        K = np.stack([_pvec(0.5 * (self.Si @ E @ y.Z + y.Z @ E @ self.Si)) for E in _BASIS], axis=1)
        self.H = (M.T * (y.z / self.s)) @ M + (G.T * (self.a * self.b / self.D)) @ G
        self.H[:3, :3] += K - HP
        parts = (M.T @ y.z, G.T @ y.u, _pvec(np.linalg.inv(_mat(y.th))), _pvec(y.Z))
        self.r_th = parts[0] + parts[1]
        self.r_th[:3] -= parts[2] + parts[3]
        self.r_lam = 1.0 - y.u - y.w
        self.r_dual = np.concatenate([self.r_th, self.r_lam])   # gradient of the Lagrangian
        self.r_scale = 1.0 + max(float(np.abs(p).max()) for p in parts)

    def gap(self, y: _PDPoint, ds: float | np.ndarray = 0.0, dsig: float | np.ndarray = 0.0,
            dth: np.ndarray | None = None) -> float:
        """z.s + u.sigma + w.lambda + <Z, S> at ``y``, the slacks moved by (ds, dsig, dS(dth))."""
        S = self.S if dth is None else self.S + _mat(dth)
        return float((self.s + ds) @ y.z + (self.sig + dsig) @ y.u + y.lam @ y.w + np.trace(S @ y.Z))

    def step(self, tau, kappa, omega, T) -> tuple[_PDPoint, np.ndarray, np.ndarray]:
        """Newton direction for complementarity targets z s = tau, u sigma = kappa, w lambda = omega,
        S Z = T; also returns the slack steps ds, dsig."""
        y, s, sig, Si, a, b, D = self.y, self.s, self.sig, self.Si, self.a, self.b, self.D
        rho = kappa / sig - y.u + omega / y.lam - y.w - self.r_lam
        SiT = 0.5 * (Si @ T + T.T @ Si)
        rhs = -self.r_th - self.M.T @ (tau / s - y.z) - self.G.T @ ((kappa / sig - y.u) - a * rho / D)
        rhs[:3] += _pvec(SiT - y.Z)
        dth = _solve_scaled(self.H, rhs)
        Md, Gd = self.M @ dth, self.G @ dth
        dS = _mat(dth)
        dlam = (rho + a * Gd) / D
        dsig = dlam - Gd
        d = _PDPoint(dth, dlam, (tau - y.z * s + y.z * Md) / s, (kappa / sig - y.u) - a * dsig,
                     (omega / y.lam - y.w) - b * dlam, SiT - y.Z - 0.5 * (Si @ dS @ y.Z + y.Z @ dS @ Si))
        return d, -Md, dsig

    def max_step(self, d: _PDPoint, ds: np.ndarray, dsig: np.ndarray) -> float:
        """Largest step (at most 1 / 0.99) keeping every slack, multiplier, S and Z strictly positive."""
        y = self.y
        return min(1.0 / 0.99, _ratio(y.z, d.z), _ratio(y.u, d.u), _ratio(y.w, d.w), _psd_ratio(y.Z, d.Z),
                   _ratio(self.s, ds), _ratio(self.sig, dsig), _ratio(y.lam, d.lam), _psd_step(y.th, d.th))


def _ratio(x: np.ndarray, dx: np.ndarray) -> float:
    """Largest step keeping x + step dx > 0."""
    neg = dx < 0
    return float(np.min(-x[neg] / dx[neg])) if neg.any() else math.inf


def _psd_ratio(X: np.ndarray, dX: np.ndarray) -> float:
    """Largest step keeping the 2 x 2 matrix X + step dX positive definite."""
    return _psd_step(np.array([X[0, 0] + 1.0, X[0, 1], X[1, 1] + 1.0]), np.array([dX[0, 0], dX[0, 1], dX[1, 1]]))


def _solve_scaled(H: np.ndarray, g: np.ndarray) -> np.ndarray:
    """H^-1 g with symmetric diagonal scaling (H spans many orders of magnitude near the optimum)."""
    d = 1.0 / np.sqrt(np.abs(np.diag(H)))
    return d * np.linalg.solve(H * np.outer(d, d), d * g)


def solve_structured(corners: np.ndarray, obstacles: np.ndarray, grid: np.ndarray, goal: np.ndarray, *,
                     gap_tol: float = 5e-8, subset: int | None = 512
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
        if th is None or status != "optimal":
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
