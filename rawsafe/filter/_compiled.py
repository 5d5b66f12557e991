"""The structured solver's iteration compiled with numba (untrusted, like the whole solver: every answer is
certified by the monitor).  The same arithmetic as ``structured._mehrotra`` -- a transcription with loops
instead of numpy calls, since numpy's per-call cost, not arithmetic, is what an iteration spends -- and
tested to give the same answers (tests/test_compiled.py).  ``AVAILABLE`` is False without numba; then the
pure-numpy iteration runs.  RAWSAFE_PURE_NUMPY=1 in the environment forces it.
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import AVAILABLE, jit  # noqa: F401  (AVAILABLE: structured asks it)

#: status codes of ``mehrotra`` (structured maps them to SolveStatus)
OPTIMAL, UNBOUNDED, ITERATION_LIMIT, BREAKDOWN, INACCURATE = range(5)


def first_positive_root(a: float, b: float, c: float) -> float:
    """Smallest s > 0 with a s^2 + b s + c = 0 (c > 0), or inf (plain Python: the numpy iteration's too)."""
    if a == 0.0:
        return -c / b if b < 0 else math.inf
    disc = b * b - 4 * a * c
    if disc < 0:
        return math.inf
    q = -0.5 * (b + math.copysign(math.sqrt(disc), b))
    best = math.inf
    r1 = q / a
    if r1 > 0:
        best = r1
    if q != 0:
        r2 = c / q
        if 0 < r2 < best:
            best = r2
    return best


_first_positive_root = jit(first_positive_root)


@jit
def _pd_step(a, b, c, da, db, dc):
    k2, k1, k0 = da * dc - db * db, a * dc + c * da - 2 * b * db, a * c - b * b
    step = _first_positive_root(k2, k1, k0)
    if da < 0:
        step = min(step, -a / da)
    if dc < 0:
        step = min(step, -c / dc)
    return step


@jit
def _ratio(x, dx):
    if x.shape[0] == 0:
        return math.inf
    lo = math.inf
    for i in range(x.shape[0]):
        lo = min(lo, dx[i] / x[i])
    return -1.0 / lo if lo < 0 else math.inf


@jit
def _add_trace_form(H, a0, a1, a2, b0, b1, b2):
    t12, t23 = a0 * b1 + a1 * b0, a2 * b1 + a1 * b2
    H[0, 0] += a0 * b0
    H[0, 1] += t12
    H[0, 2] += a1 * b1
    H[1, 0] += t12
    H[1, 1] += 2.0 * a1 * b1 + a0 * b2 + a2 * b0
    H[1, 2] += t23
    H[2, 0] += a1 * b1
    H[2, 1] += t23
    H[2, 2] += a2 * b2


@jit
def _objective(G, wt, cost, ld, th):
    value = 0.0
    for j in range(G.shape[0]):
        c = 1.0
        for k in range(6):
            c += G[j, k] * th[k]
        if c > 0:
            value += wt[j] * c
    for k in range(6):
        value += cost[k] * th[k]
    if ld > 0:
        value -= math.log(th[0] * th[2] - th[1] ** 2)
    return value


@jit
def _newton(MG, m, n, X, Y, R, D, a, aD, r_th, r_lam, Si, Z, dsc, Hs, reg, tv, T):
    """One Newton direction (structured._Newton.step): (dth, dX, dY, dS, dZ)."""
    q = tv / X - Y
    rho = q[m:m + n] + q[m + n:] - r_lam
    v = q[:m + n].copy()
    for j in range(n):
        v[m + j] -= aD[j] * rho[j]
    s11 = Si[0] * T[0] + Si[1] * T[2]
    s12 = Si[0] * T[1] + Si[1] * T[3]
    s21 = Si[1] * T[0] + Si[2] * T[2]
    s22 = Si[1] * T[1] + Si[2] * T[3]
    C0, C1, C2 = s11 - Z[0], 0.5 * (s12 + s21) - Z[1], s22 - Z[2]
    rhs = -r_th - MG.T @ v
    rhs[0] += C0
    rhs[1] += 2.0 * C1
    rhs[2] += C2
    b = dsc * rhs
    try:
        y = np.linalg.solve(Hs, b)
    except Exception:    # singular to rounding (structured.NEWTON_REGULARISATION)
        y = np.linalg.solve(Hs + reg * np.eye(6), b)
    dth = dsc * y
    fd = MG @ dth
    dX = np.empty(m + 2 * n)
    for i in range(m):
        dX[i] = -fd[i]
    for j in range(n):
        gd = fd[m + j]
        dlam = (rho[j] + a[j] * gd) / D[j]
        dX[m + j] = dlam - gd
        dX[m + n + j] = dlam
    d0, d1, d2 = dth[0], dth[1], dth[2]
    # sym(S^-1 dS Z)
    p0, p1 = Si[0] * d0 + Si[1] * d1, Si[0] * d1 + Si[1] * d2
    p2, p3 = Si[1] * d0 + Si[2] * d1, Si[1] * d1 + Si[2] * d2
    x11 = p0 * Z[0] + p1 * Z[1]
    x12 = p0 * Z[1] + p1 * Z[2]
    x21 = p2 * Z[0] + p3 * Z[1]
    x22 = p2 * Z[1] + p3 * Z[2]
    dZ = np.array([C0 - x11, C1 - 0.5 * (x12 + x21), C2 - x22])
    dY = q - R * dX
    return dth, dX, dY, dZ


@jit
def mehrotra(M, G, wt, hb, cost, ld, th, gap_tol, max_iter, res_tol, inaccurate_tol, stall, step_fraction, reg):
    """structured._mehrotra: returns (theta, iterations, status code, gap, best residual)."""
    m, n = M.shape[0], G.shape[0]
    MG = np.empty((m + n, 6))
    MG[:m] = M
    MG[m:] = G
    e = np.array([1.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    h = hb - M @ e
    c0 = G @ e + 1.0
    x = th - e
    f = MG @ x
    det = x[0] * x[2] - x[1] * x[1]
    if not det > 0:
        return x + e, 0, BREAKDOWN, math.inf, math.inf
    Z = np.array([x[2] / det, -x[1] / det, x[0] / det])
    lam = np.maximum(f[m:] + c0, 0.0) + 1.0
    Y = np.empty(m + 2 * n)
    Y[:m] = 1.0 / (h - f[:m])
    Y[m:m + n] = 0.5 * wt
    Y[m + n:] = 0.5 * wt
    n_pairs = m + 2 * n + 2
    best_res, best_it, best_eta = math.inf, 0, math.inf
    best_x = x + e
    tv0 = np.zeros(m + 2 * n)
    it, broke_down = 0, False
    for it in range(1, max_iter + 1):
        f = MG @ x
        c = f[m:] + c0
        if ld > 0 and (n == 0 or c.max() < -1.0):
            return x + e, it, UNBOUNDED, math.inf, math.inf
        X = np.empty(m + 2 * n)
        X[:m] = h - f[:m]
        X[m:m + n] = lam - c
        X[m + n:] = lam
        det = x[0] * x[2] - x[1] * x[1]
        detp = (x[0] + 1.0) * (x[2] + 1.0) - x[1] * x[1]
        if not (det > 0 and detp > 0):
            broke_down = True
            break
        Si = np.array([x[2] / det, -x[1] / det, x[0] / det])
        Pi = np.array([ld * (x[2] + 1.0) / detp, -ld * x[1] / detp, ld * (x[0] + 1.0) / detp])
        eta = X @ Y + x[0] * Z[0] + 2.0 * x[1] * Z[1] + x[2] * Z[2]
        Mz = M.T @ Y[:m]
        Gu = G.T @ Y[m:m + n]
        r_th = Mz + Gu + cost
        r_th[0] -= Pi[0] + Z[0]
        r_th[1] -= 2.0 * (Pi[1] + Z[1])
        r_th[2] -= Pi[2] + Z[2]
        r_lam = wt - Y[m:m + n] - Y[m + n:]
        if eta <= gap_tol * max(1.0, abs(_objective(G, wt, cost, ld, x + e))):
            scale = 1.0 + max(np.abs(Mz).max(), np.abs(Gu).max(),
                              max(abs(Pi[0]), 2.0 * abs(Pi[1]), abs(Pi[2])),
                              max(abs(Z[0]), 2.0 * abs(Z[1]), abs(Z[2])), np.abs(cost).max())
            residual = np.abs(r_th).max()
            if n:
                residual = max(residual, np.abs(r_lam).max())
            residual /= scale
            if residual <= res_tol:
                return x + e, it, OPTIMAL, eta, residual
            if residual < best_res:
                best_res, best_it, best_eta, best_x = residual, it, eta, x + e
            elif it - best_it >= stall:
                break
        if (X == 0.0).any():
            broke_down = True
            break
        R = Y / X
        a = R[m:m + n]
        D = a + R[m + n:]
        aD = a / D
        W = R[:m + n].copy()
        for j in range(n):
            W[m + j] *= R[m + n + j] / D[j]
        H = np.zeros((6, 6))
        for i in range(m + n):
            wi = W[i]
            for k in range(6):
                gk = wi * MG[i, k]
                for j in range(6):
                    H[k, j] += gk * MG[i, j]
        _add_trace_form(H, Si[0], Si[1], Si[2], Z[0], Z[1], Z[2])
        _add_trace_form(H, Pi[0], Pi[1], Pi[2], Pi[0], Pi[1], Pi[2])
        dsc = 1.0 / np.sqrt(np.abs(np.diag(H)))
        if not np.isfinite(dsc).all():
            broke_down = True
            break
        Hs = H * np.outer(dsc, dsc)
        dth, dX, dY, dZ = _newton(MG, m, n, X, Y, R, D, a, aD, r_th, r_lam, Si, Z, dsc, Hs, reg, tv0,
                                  np.zeros(4))
        al = min(1.0 / step_fraction, _ratio(X, dX), _ratio(Y, dY), _pd_step(x[0], x[1], x[2], dth[0], dth[1], dth[2]),
                 _pd_step(Z[0], Z[1], Z[2], dZ[0], dZ[1], dZ[2]))
        S1 = np.array([x[0] + al * dth[0], x[1] + al * dth[1], x[2] + al * dth[2]])
        Z1 = Z + al * dZ
        gap_aff = (X + al * dX) @ (Y + al * dY) + S1[0] * Z1[0] + 2.0 * S1[1] * Z1[1] + S1[2] * Z1[2]
        target = eta / n_pairs * min(1.0, (gap_aff / eta) ** 3)
        # dS dZ (affine), as (x11, x12, x21, x22)
        e0, e1, e2 = dth[0], dth[1], dth[2]
        q0 = e0 * dZ[0] + e1 * dZ[1]
        q1 = e0 * dZ[1] + e1 * dZ[2]
        q2 = e1 * dZ[0] + e2 * dZ[1]
        q3 = e1 * dZ[1] + e2 * dZ[2]
        T = np.array([target - q0, -q1, -q2, target - q3])
        dth, dX2, dY2, dZ2 = _newton(MG, m, n, X, Y, R, D, a, aD, r_th, r_lam, Si, Z, dsc, Hs, reg,
                                     target - dX * dY, T)
        al = step_fraction * min(1.0 / step_fraction, _ratio(X, dX2), _ratio(Y, dY2),
                                 _pd_step(x[0], x[1], x[2], dth[0], dth[1], dth[2]),
                                 _pd_step(Z[0], Z[1], Z[2], dZ2[0], dZ2[1], dZ2[2]))
        if not (np.isfinite(dth).all() and np.isfinite(al)):
            broke_down = True
            break
        x = x + al * dth
        Y = Y + al * dY2
        lam = lam + al * dX2[m + n:]
        Z = Z + al * dZ2
    if best_res <= inaccurate_tol:
        return best_x, it, INACCURATE, best_eta, best_res
    return x + e, it, BREAKDOWN if broke_down else ITERATION_LIMIT, math.inf, best_res
