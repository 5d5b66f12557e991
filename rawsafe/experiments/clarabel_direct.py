"""The reference program in Clarabel's own Python API, without cvxpy: the cheapest honest use of the
reference solver, a baseline of ``rawsafe bench`` (not a back-end: its answer is certified like any other).

The program is the reference back-end's first link (rawsafe.filter.reference: the paper's SDP with
r >= -rb, P >= I and det P >= s^2 as second-order cones, -log det P = -2 log s by one exponential cone,
the objective divided by N, ``max_step_fraction`` 0.8) in Clarabel's standard form A x + s = b, s in K,
with x = (theta, lambda, nu, s, t) and t <= log s.
"""

from __future__ import annotations

import numpy as np

from ..filter.scene import LocalScene, quadric_rows


def solve_clarabel_direct(scene: LocalScene, rb: float = 100.0,
                          max_step_fraction: float = 0.8) -> tuple[str, np.ndarray]:
    """Clarabel's status and theta = (p11, p12, p22, q1, q2, r) for ``scene``."""
    import clarabel
    import scipy.sparse as sp

    corners = quadric_rows(scene.footprint.vertices)
    grid = quadric_rows(scene.grid)
    goal = quadric_rows(scene.goal[None])
    obstacles = quadric_rows(scene.obstacles) if len(scene.obstacles) else np.zeros((0, 6))
    n = len(grid)
    size = 6 + n + 3
    i_nu, i_s, i_t = 6 + n, 7 + n, 8 + n

    def theta_rows(rows: np.ndarray):
        return sp.hstack([sp.csr_matrix(rows), sp.csr_matrix((rows.shape[0], size - 6))])

    def unit(col: int, value: float = 1.0):
        return sp.csr_matrix(([value], ([0], [col])), (1, size))

    # nonnegative rows, h - A x >= 0: corners f <= -1, grid f - lambda <= -1, goal f - nu <= -1,
    # obstacles -f <= -1, lambda >= 0, nu >= 0, -r <= rb
    grid_rows = sp.hstack([sp.csr_matrix(grid), -sp.identity(n), sp.csr_matrix((n, 3))])
    goal_row = theta_rows(goal) + unit(i_nu, -1.0)
    lam_rows = sp.hstack([sp.csr_matrix((n, 6)), -sp.identity(n), sp.csr_matrix((n, 3))])
    nonneg = sp.vstack([theta_rows(corners), grid_rows, goal_row, theta_rows(-obstacles), lam_rows,
                        unit(i_nu, -1.0), unit(5, -1.0)])
    h = np.r_[-np.ones(len(corners) + n + 1 + len(obstacles)), np.zeros(n + 1), rb]
    # cones as s = b - A x: (p11 + p22 - 2, p11 - p22, 2 p12) in SOC(3); (p11 + p22, p11 - p22, 2 p12, 2 s) in
    # SOC(4); (t, 1, s) in the exponential cone {(x, y, z): y exp(x / y) <= z}
    cone_rows = np.zeros((10, size))
    cone_rows[0, [0, 2]] = -1.0
    cone_rows[1, 0], cone_rows[1, 2], cone_rows[2, 1] = -1.0, 1.0, -2.0
    cone_rows[3, [0, 2]] = -1.0
    cone_rows[4, 0], cone_rows[4, 2], cone_rows[5, 1], cone_rows[6, i_s] = -1.0, 1.0, -2.0, -2.0
    cone_rows[7, i_t], cone_rows[9, i_s] = -1.0, -1.0
    A = sp.vstack([nonneg, sp.csr_matrix(cone_rows)]).tocsc()
    b = np.r_[h, -2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0]
    cones = [clarabel.NonnegativeConeT(nonneg.shape[0]), clarabel.SecondOrderConeT(3), clarabel.SecondOrderConeT(4),
             clarabel.ExponentialConeT()]
    q = np.zeros(size)
    q[6:6 + n], q[i_nu], q[i_t] = 1.0 / n, 1.0 / n, -2.0 / n
    settings = clarabel.DefaultSettings()
    settings.verbose, settings.max_step_fraction = False, max_step_fraction
    solution = clarabel.DefaultSolver(sp.csc_matrix((size, size)), q, A, b, cones, settings).solve()
    return str(solution.status), np.array(solution.x[:6])
