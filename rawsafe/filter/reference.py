"""The reference back-end: the paper's SDP (§IV-B) in cvxpy, solved by Clarabel with a checked fallback chain.

The program, in the robot's local frame (robot at the origin, heading +x)::

    minimise    nu - log det P + sum_j lambda_j
    subject to  P >= I
                f(Xi^k)    <= -1              corners of the body, k = 1..K
                f(z_i)     >=  1              obstacle points, i = 1..m
                f(gamma_j) <= -1 + lambda_j   FOV grid points, j = 1..N
                f(z_g)     <= -1 + nu         goal
                lambda, nu >= 0
    with f(x) = x^T P x + q^T x + r.

Transcription (why it solves where the direct one does not, see docs/site/solver.md):

* P >= I and log det P use no PSD cone: a 2x2 symmetric matrix is PSD iff it
  lies in a rotated second-order cone, so P - I >= 0 is the SOC
  ||(p11 - p22, 2 p12)|| <= p11 + p22 - 2, and det P >= s^2 is the SOC
  ||(p11 - p22, 2 p12, 2 s)|| <= p11 + p22; -log det P = -2 log s uses one
  exponential cone.  Same optimum, far fewer cone blocks.
* The objective is divided by N (it grows with the grid; the log term does not).
* r >= -R_LOWER_BOUND: the paper's program is unbounded below whenever a quadric
  strictly separates (then t (P, q, r), t -> inf, is feasible with
  -log det -> -inf).  Where the bound is inactive the optimum is the paper's.
* A fallback chain of Clarabel settings, then SCS.

Nothing from a solver is trusted: the answer is scaled by the smallest t >= 1
that makes the hard constraints hold (t f keeps the sign of f, pushes corners
down and obstacles up, and t P >= I for t >= 1/lambda_min(P)), then the monitor
decides it exactly; a rejected answer moves on to the next solver.  lambda, nu
and the feasible mask are recomputed from the accepted ellipse:
lambda_j = max(0, f(gamma_j) + 1), feasible iff lambda_j < 1 iff f(gamma_j) < 0,
decided exactly.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..core.checks import BODY_LEVEL, OBSTACLE_LEVEL
from ..core.ellipse import Ellipse
from ..errors import InfeasibleScene, SolverFailed
from .certify import Scaled, certify, filter_result
from .result import FilterResult, SolveAttempt, SolveReport, SolveStatus
from .scene import LocalScene, quadric_rows


@dataclass(frozen=True)
class ChainLink:
    """One link of the fallback chain: a cvxpy solver name and its keyword settings."""

    solver: str
    settings: tuple[tuple[str, object], ...] = ()

    def label(self) -> str:
        return ",".join(f"{k}={v}" for k, v in self.settings) or "defaults"


#: The reference chain, measured on random scenes (docs/site/solver.md).
DEFAULT_CHAIN: tuple[ChainLink, ...] = (
    ChainLink("CLARABEL", (("max_step_fraction", 0.8),)),
    ChainLink("CLARABEL", (("max_step_fraction", 0.9), ("equilibrate_enable", False))),
    ChainLink("CLARABEL", (("max_step_fraction", 0.7),)),
    ChainLink("CLARABEL", (("max_step_fraction", 0.6), ("equilibrate_enable", False))),
    ChainLink("SCS", (("eps", 1e-7), ("max_iters", 20000))),
)
#: An "optimal" answer with a coefficient beyond this is a solver following the unbounded ray.
RAY_COEFFICIENT = 1e6
#: The answer where no unbounded-scene rule holds: a point of the ray along which the paper's objective falls.
RAY_PROGRAM = "unbounded scene: the ray (no rule with r >= -rb)"
#: Interior-point answers sit about 1e-5 (relative) inside an active bound; clearly off it means inactive.
BOUND_ACTIVE_REL = 1e-3

#: cvxpy's statuses in rawsafe's terms
_CVXPY_STATUS = {"optimal": SolveStatus.OPTIMAL, "infeasible": SolveStatus.INFEASIBLE,
                 "infeasible_inaccurate": SolveStatus.INACCURATE, "unbounded": SolveStatus.UNBOUNDED,
                 "unbounded_inaccurate": SolveStatus.INACCURATE, "optimal_inaccurate": SolveStatus.INACCURATE}


def solve_reference(scene: LocalScene, rb: float, chain: Sequence[ChainLink], attempts: list[SolveAttempt],
                    known_unbounded: bool = False) -> FilterResult:
    """The reference chain on ``scene`` (attempts so far in ``attempts``); see the module docstring."""
    import cvxpy as cp  # the only module that imports the solver stack

    fp = scene.footprint
    theta = cp.Variable(6)
    lam = cp.Variable(len(scene.grid), nonneg=True)
    nu = cp.Variable(nonneg=True)
    s = cp.Variable()
    p11, p12, p22, r = theta[0], theta[1], theta[2], theta[5]
    cons = [
        quadric_rows(fp.vertices) @ theta <= BODY_LEVEL,
        quadric_rows(scene.grid) @ theta <= BODY_LEVEL + lam,
        quadric_rows(scene.goal[None]) @ theta <= BODY_LEVEL + nu,
        cp.SOC(p11 + p22 - 2, cp.hstack([p11 - p22, 2 * p12])),          # P - I >= 0
        cp.SOC(p11 + p22, cp.hstack([p11 - p22, 2 * p12, 2 * s])),      # det P >= s^2
    ]
    if len(scene.obstacles):
        cons.append(quadric_rows(scene.obstacles) @ theta >= OBSTACLE_LEVEL)
    objective = cp.Minimize((nu + cp.sum(lam) - 2 * cp.log(s)) / float(max(len(scene.grid), 1)))
    bounded = cp.Problem(objective, cons + [r >= -rb])

    def run(problem, label: str, links: Sequence[ChainLink]) -> tuple[SolveStatus, Scaled | None]:
        return _run_chain(cp, problem, theta, scene, links, attempts, label)

    def done(found: Scaled, program: str, paper_optimum: bool) -> FilterResult:
        return filter_result(scene, found, SolveReport(tuple(attempts), program, paper_optimum, found.scale))

    # 1. The paper's program with r >= -rb (well conditioned).  An inactive bound
    #    means the optimum is the paper's (a local optimum of a convex program).
    status, found = (None, None) if known_unbounded else run(bounded, f"paper, r>={-rb:g}", chain[:1])
    if found is not None and _bound_inactive(found.ellipse, scene, rb):
        return done(found, "paper", True)
    # 2. Is the paper's program unbounded?  It is when some ellipse holds every grid
    #    point and the goal at f <= -1 (then t (P, q, r), t -> inf, stays feasible with
    #    lambda = nu = 0 and -log det P -> -inf).  Such scenes get the flattest such
    #    ellipse: minimise trace P (P -> I, the widest metric gap) with r >= -rb.
    unbounded = cp.Problem(cp.Minimize(p11 + p22), [*cons, r >= -rb, lam == 0, nu == 0])
    _, found_u = run(unbounded, "unbounded scene: min trace P", chain)
    if found_u is not None:
        return done(found_u, "unbounded scene: min trace P", False)
    # 3. The rest of the chain on the bounded program, then the paper's program as written;
    #    an "optimal" answer with a coefficient beyond RAY_COEFFICIENT is the solver following the ray.
    if found is None and not known_unbounded and status != SolveStatus.INFEASIBLE:
        status, found = run(bounded, f"paper, r>={-rb:g}", chain[1:])
        if found is not None and _bound_inactive(found.ellipse, scene, rb):
            return done(found, "paper", True)
    status_free, free = (None, None) if known_unbounded else run(cp.Problem(objective, cons), "paper", chain)
    if free is not None and max(np.abs(free.ellipse.coefficients)) <= RAY_COEFFICIENT:
        return done(free, "paper", True)
    # 4. Unbounded with a goal too far for r >= -rb: every grid point inside, the goal as close as it gets.
    soft = cp.Problem(cp.Minimize(p11 + p22 + nu), [*cons, r >= -rb, lam == 0])
    _, found_s = run(soft, "unbounded scene: min trace P + nu", chain)
    if found_s is not None and (free is not None or known_unbounded):
        return done(found_s, "unbounded scene: min trace P + nu", False)
    if found is not None:
        return done(found, f"paper, r>={-rb:g} (active)", False)
    if free is not None:   # no rule holds with r >= -rb: the solver's point on the ray, certified
        return done(free, RAY_PROGRAM, False)
    if status == status_free == SolveStatus.INFEASIBLE:
        raise InfeasibleScene("the SDP is infeasible (reported by the solver; no ellipse separates the body "
                              "from the obstacle points with margins -1 / +1)")
    raise SolverFailed("no back-end returned a certified ellipse: "
                       + "; ".join(f"{a.solver}[{a.settings}]: {a.status} {a.reason}" for a in attempts),
                       tuple(attempts))


def _bound_inactive(e: Ellipse, scene: LocalScene, rb: float) -> bool:
    """r clearly off its bound, and the answer is no certificate of unboundedness (every grid point and
    the goal strictly at f < -1)."""
    inside = quadric_rows(np.vstack([scene.grid, scene.goal[None]])) @ np.array(e.coefficients)
    return e.r > -rb * (1 - BOUND_ACTIVE_REL) and not (inside < BODY_LEVEL).all()


def _run_chain(cp, problem, theta, scene: LocalScene, chain: Sequence[ChainLink], attempts: list[SolveAttempt],
               label: str) -> tuple[SolveStatus, Scaled | None]:
    """Try each link until one returns an answer the monitor certifies.

    Returns (status, the certified answer or None); status is OPTIMAL, INACCURATE (no link was optimal, one
    said optimal_inaccurate and the monitor certified its answer), INFEASIBLE (a solver said so with
    confidence, or every solver that decided said so inaccurately), or ERROR.
    """
    said_infeasible, inaccurate = False, None
    for link in chain:
        t0 = time.perf_counter()
        reason = ""
        try:
            with warnings.catch_warnings():  # inaccurate solves are recorded in the report and rejected
                warnings.simplefilter("ignore")
                problem.solve(solver=link.solver, **dict(link.settings))
            raw = str(problem.status)
            status = _CVXPY_STATUS.get(raw, SolveStatus.ERROR)
            if status != SolveStatus.OPTIMAL:
                reason = f"cvxpy status {raw}"
        except cp.error.SolverError as exc:
            status, reason = SolveStatus.ERROR, str(exc).splitlines()[0][:60]
        seconds = time.perf_counter() - t0
        iters = getattr(problem.solver_stats, "num_iters", None) if problem.solver_stats else None
        settings = f"{label}; {link.label()}"
        if status == SolveStatus.INFEASIBLE:
            attempts.append(SolveAttempt(link.solver, settings, status, iters, seconds, False, reason))
            return status, None
        answered = status == SolveStatus.OPTIMAL or reason == "cvxpy status optimal_inaccurate"
        if not answered or theta.value is None:
            said_infeasible |= reason == "cvxpy status infeasible_inaccurate"
            attempts.append(SolveAttempt(link.solver, settings, status, iters, seconds, False, reason or "no value"))
            continue
        found = certify(scene, np.array(theta.value, dtype=float))
        attempts.append(SolveAttempt(link.solver, settings, status, iters, seconds, found.accepted,
                                     f"{reason}; {found.reason}" if reason else found.reason))
        if found.accepted and status == SolveStatus.OPTIMAL:
            return status, found
        if found.accepted and inaccurate is None:   # kept in case no link does better
            inaccurate = found
    if inaccurate is not None:
        return SolveStatus.INACCURATE, inaccurate
    return (SolveStatus.INFEASIBLE if said_infeasible else SolveStatus.ERROR), None
