"""The RAW safety filter: the paper's SDP (§IV-B), solved by cvxpy + Clarabel with a checked fallback chain.

The program, in the robot's local frame (robot at the origin, heading +x)::

    minimise    nu - log det P + sum_j lambda_j
    subject to  P >= I
                f(Xi^k)    <= -1              corners of the body, k = 1..K
                f(z_i)     >=  1              obstacle points, i = 1..m
                f(gamma_j) <= -1 + lambda_j   FOV grid points, j = 1..N
                f(z_g)     <= -1 + nu         goal
                lambda, nu >= 0
    with f(x) = x^T P x + q^T x + r.

Transcription (why it solves where the direct one does not, see README):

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

import math
import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from . import _exact
from ._validate import as_points, as_scalar, as_vector
from .ellipse import Ellipse
from .errors import InfeasibleScene, InvalidArgument, SolverFailed
from .footprint import Footprint, Pose
from .grid import FieldOfView
from .monitor import BODY_LEVEL, OBSTACLE_LEVEL, Verdict, _step_verdict
from .tolerances import R_LOWER_BOUND, SCALE_BACKOFF


@dataclass(frozen=True)
class LocalScene:
    """One planning cycle's input in the robot frame: body, obstacle points O_t, grid gamma, goal z_g (metres)."""

    footprint: Footprint
    obstacles: np.ndarray
    grid: np.ndarray
    goal: np.ndarray

    def __post_init__(self) -> None:
        if not isinstance(self.footprint, Footprint):
            raise InvalidArgument("footprint", f"must be a Footprint, got {type(self.footprint).__name__}")
        object.__setattr__(self, "obstacles", as_points(self.obstacles, "obstacles"))
        object.__setattr__(self, "grid", as_points(self.grid, "grid", allow_empty=False))
        object.__setattr__(self, "goal", as_vector(self.goal, "goal", 2))

    @classmethod
    def build(cls, obstacles: object, goal: object, *, footprint: Footprint | None = None,
              fov: FieldOfView | None = None) -> LocalScene:
        """A scene with the paper's defaults: 1 x 1 m body, 5 m / 0.2 m / 60 deg / 1 deg FOV grid."""
        return cls(footprint or Footprint.square(1.0), obstacles, (fov or FieldOfView()).grid(), goal)


@dataclass(frozen=True)
class SolveAttempt:
    """One try of one back-end: what it said, how long it took, and whether its answer was accepted."""

    solver: str
    settings: str
    status: str
    iterations: int | None
    seconds: float
    accepted: bool
    reason: str = ""


@dataclass(frozen=True)
class SolveReport:
    """Every attempt of the fallback chain; the last accepted one is the answer.

    ``program`` names what was solved: "paper" (the paper's optimum), "unbounded scene:
    min trace P" (the paper's program has no minimiser, see :func:`safety_filter`), or
    the bounded program with its bound active.  ``scale`` is the factor t >= 1 applied
    to the solver's answer before the monitor accepted it.
    """

    attempts: tuple[SolveAttempt, ...]
    program: str
    paper_optimum: bool
    scale: float

    @property
    def final(self) -> SolveAttempt:
        return next(a for a in reversed(self.attempts) if a.accepted)

    @property
    def status(self) -> str:
        return self.final.status

    @property
    def solver(self) -> str:
        return f"{self.final.solver}({self.final.settings})"

    @property
    def iterations(self) -> int | None:
        return self.final.iterations

    @property
    def seconds(self) -> float:
        return sum(a.seconds for a in self.attempts)

    def to_dict(self) -> dict:
        return {"status": self.status, "solver": self.solver, "iterations": self.iterations,
                "seconds": self.seconds, "program": self.program, "paper_optimum": self.paper_optimum,
                "scale": self.scale,
                "attempts": [a.__dict__ for a in self.attempts]}


@dataclass(frozen=True)
class FilterResult:
    """The filter's output: the ellipse, slacks recomputed from it, the feasible-waypoint mask, and the
    monitor's verdict (checks a, b, c, e) that certifies it."""

    ellipse: Ellipse
    lam: np.ndarray
    nu: float
    feasible: np.ndarray
    objective: float
    report: SolveReport
    verdict: Verdict = field(repr=False)

    @property
    def n_feasible(self) -> int:
        return int(self.feasible.sum())


@dataclass(frozen=True)
class Backend:
    """One link of the fallback chain: a cvxpy solver name and its keyword settings."""

    solver: str
    settings: tuple[tuple[str, object], ...] = ()

    def label(self) -> str:
        return ",".join(f"{k}={v}" for k, v in self.settings) or "defaults"


#: The reference chain, measured on random scenes (README, "Solving the SDP").
DEFAULT_CHAIN: tuple[Backend, ...] = (
    Backend("CLARABEL", (("max_step_fraction", 0.8),)),
    Backend("CLARABEL", (("max_step_fraction", 0.9), ("equilibrate_enable", False))),
    Backend("CLARABEL", (("max_step_fraction", 0.7),)),
    Backend("CLARABEL", (("max_step_fraction", 0.6), ("equilibrate_enable", False))),
    Backend("SCS", (("eps", 1e-7), ("max_iters", 20000))),
)


def quadric_rows(points: np.ndarray) -> np.ndarray:
    """Rows [x^2, 2xy, y^2, x, y, 1]: f(points) = rows @ (p11, p12, p22, q1, q2, r)."""
    x, y = points[:, 0], points[:, 1]
    return np.stack([x * x, 2 * x * y, y * y, x, y, np.ones_like(x)], axis=1)


BACKENDS = ("reference", "structured")


def safety_filter(scene: LocalScene, *, backend: str = "reference", r_lower_bound: float = R_LOWER_BOUND,
                  chain: Sequence[Backend] = DEFAULT_CHAIN, warm_start: Ellipse | None = None) -> FilterResult:
    """Solve the paper's SDP for ``scene`` and return a monitor-certified ellipse.

    ``backend="reference"`` is cvxpy + Clarabel (the fallback chain below);
    ``"structured"`` is :mod:`rawsafe.structured` (same program, 6 x 6 Newton systems), which
    falls back to the reference on any failure.  Either answer is certified by the monitor.
    ``warm_start`` (structured only) is a guess of the answer in the scene's frame, e.g. the
    previous cycle's ellipse moved into it: it changes the work done, never the optimum.

    Raises
    ------
    InfeasibleScene
        An obstacle point lies in the body (no separating ellipse exists), or a
        solver reports the program infeasible.
    SolverFailed
        No back-end produced an answer the monitor accepts (fail safe: stop).

    Examples
    --------
    >>> res = safety_filter(LocalScene.build([[2.0, 0.0], [2.0, 1.0]], goal=[10.0, 0.0]))
    >>> res.verdict.safe, res.report.status
    (True, 'optimal')
    """
    if backend not in BACKENDS:
        raise InvalidArgument("backend", f"must be one of {BACKENDS}, got {backend!r}")
    if warm_start is not None and not isinstance(warm_start, Ellipse):
        raise InvalidArgument("warm_start", f"must be an Ellipse or None, got {type(warm_start).__name__}")
    rb = as_scalar(r_lower_bound, "r_lower_bound", low=1.0, high=1e8)
    fp = scene.footprint
    inside = fp.contains(scene.obstacles)
    if inside.any():
        i = int(np.flatnonzero(inside)[0])
        raise InfeasibleScene(f"obstacles[{i}] = {scene.obstacles[i].tolist()} lies inside the footprint: "
                              "no ellipse has the body at f <= -1 and the point at f >= 1")
    attempts: list[SolveAttempt] = []
    if backend == "structured":
        from .structured import solve_structured

        res = solve_structured(fp.vertices, scene.obstacles, scene.grid, scene.goal,
                               warm=None if warm_start is None else np.array(warm_start.coefficients))
        found, reason = ((None, res.status) if res.status != "optimal"
                         else _certify(scene, res.theta))
        label = (f"gap bound {res.gap_bound:.2g}, {res.rounds} round(s), {res.n_constraints} obstacle rows, "
                 f"{res.n_hinges} hinge rows" + (", warm start" if warm_start is not None else ""))
        attempts.append(SolveAttempt("STRUCTURED", label, res.status, res.iterations, res.seconds,
                                     found is not None, reason))
        if found is not None:
            return _result(scene, found[0], found[1], SolveReport(tuple(attempts), "paper", True, found[2]))
        if res.status == "unbounded":
            from .structured import R_BOUND_INFEASIBLE, solve_min_trace

            ray = res.theta
            for program, soft in (("unbounded scene: min trace P", False), ("unbounded scene: min trace P + nu", True)):
                res = solve_min_trace(fp.vertices, scene.obstacles, scene.grid, scene.goal, ray, rb, soft_goal=soft)
                found, reason = (None, res.status) if res.status != "optimal" else _certify(scene, res.theta)
                attempts.append(SolveAttempt("STRUCTURED", f"{program}; gap bound {res.gap_bound:.2g}", res.status,
                                             res.iterations, res.seconds, found is not None, reason))
                if found is not None:
                    return _result(scene, found[0], found[1], SolveReport(tuple(attempts), program, False, found[2]))
                if res.status != R_BOUND_INFEASIBLE:  # the soft rule is for a goal too far for r >= -rb only
                    break
            return _reference(scene, rb, chain, attempts, known_unbounded=True)
        return _reference(scene, rb, chain, attempts)
    return _reference(scene, rb, chain, attempts)


def _reference(scene: LocalScene, rb: float, chain: Sequence[Backend], attempts: list,
               known_unbounded: bool = False) -> FilterResult:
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

    def run(problem, label: str, backends: Sequence[Backend]) -> tuple[str, tuple | None]:
        return _run_chain(cp, problem, theta, scene, backends, attempts, label)

    def done(found: tuple, program: str, paper_optimum: bool) -> FilterResult:
        return _result(scene, found[0], found[1], SolveReport(tuple(attempts), program, paper_optimum, found[2]))

    # 1. The paper's program with r >= -rb (well conditioned).  An inactive bound
    #    means the optimum is the paper's (a local optimum of a convex program).
    status, found = (None, None) if known_unbounded else run(bounded, f"paper, r>={-rb:g}", chain[:1])
    if found is not None and _bound_inactive(found[0], scene, rb):
        return done(found, "paper", True)
    # 2. Is the paper's program unbounded?  It is when some ellipse holds every grid
    #    point and the goal at f <= -1 (then t (P, q, r), t -> inf, stays feasible with
    #    lambda = nu = 0 and -log det P -> -inf).  Such scenes get the flattest such
    #    ellipse: minimise trace P (P -> I, the widest metric gap) with r >= -rb.
    unbounded = cp.Problem(cp.Minimize(p11 + p22), [*cons, r >= -rb, lam == 0, nu == 0])
    status_u, found_u = run(unbounded, "unbounded scene: min trace P", chain)
    if found_u is not None:
        return done(found_u, "unbounded scene: min trace P", False)
    # 3. The rest of the chain on the bounded program, then the paper's program as written;
    #    an "optimal" answer with |theta| > 1e6 is the solver following the unbounded ray.
    if found is None and not known_unbounded and status != "infeasible":
        status, found = run(bounded, f"paper, r>={-rb:g}", chain[1:])
        if found is not None and _bound_inactive(found[0], scene, rb):
            return done(found, "paper", True)
    status_free, free = (None, None) if known_unbounded else run(cp.Problem(objective, cons), "paper", chain)
    if free is not None and max(np.abs(free[0].P).max(), np.abs(free[0].q).max(), abs(free[0].r)) <= 1e6:
        return done(free, "paper", True)
    # 4. Unbounded with a goal too far for r >= -rb: every grid point inside, the goal as close as it gets.
    soft = cp.Problem(cp.Minimize(p11 + p22 + nu), [*cons, r >= -rb, lam == 0])
    status_s, found_s = run(soft, "unbounded scene: min trace P + nu", chain)
    if found_s is not None and (free is not None or known_unbounded):
        return done(found_s, "unbounded scene: min trace P + nu", False)
    if found is not None:
        return done(found, f"paper, r>={-rb:g} (active)", False)
    if status == status_free == "infeasible":
        raise InfeasibleScene("the SDP is infeasible (reported by the solver; no ellipse separates the body "
                              "from the obstacle points with margins -1 / +1)")
    raise SolverFailed("no back-end returned a certified ellipse: "
                       + "; ".join(f"{a.solver}[{a.settings}]: {a.status} {a.reason}" for a in attempts),
                       tuple(attempts))


def _bound_inactive(e: Ellipse, scene: LocalScene, rb: float) -> bool:
    """r clearly off its bound (interior-point answers sit ~1e-5 relative inside an active bound), and
    the answer is no certificate of unboundedness (every grid point and the goal strictly at f < -1)."""
    inside = quadric_rows(np.vstack([scene.grid, scene.goal[None]])) @ np.array(
        [e.P[0, 0], e.P[0, 1], e.P[1, 1], e.q[0], e.q[1], e.r])
    return e.r > -rb * (1 - 1e-3) and not (inside < BODY_LEVEL).all()


def _run_chain(cp, problem, theta, scene: LocalScene, chain: Sequence[Backend], attempts: list,
               label: str) -> tuple[str, tuple | None]:
    """Try each back-end until one returns an answer the monitor certifies.

    Returns (status, (ellipse, verdict, scale) or None); status is "optimal",
    "infeasible" (every solver that decided said so), or "failed".
    """
    said_infeasible = False
    for backend in chain:
        t0 = time.perf_counter()
        try:
            with warnings.catch_warnings():  # inaccurate solves are recorded in the report and rejected
                warnings.simplefilter("ignore")
                problem.solve(solver=backend.solver, **dict(backend.settings))
            status = str(problem.status)
        except cp.error.SolverError as exc:
            status = f"error: {str(exc).splitlines()[0][:60]}"
        seconds = time.perf_counter() - t0
        iters = getattr(problem.solver_stats, "num_iters", None) if problem.solver_stats else None
        settings = f"{label}; {backend.label()}"
        if status in ("infeasible", "infeasible_inaccurate", "unbounded", "unbounded_inaccurate"):
            attempts.append(SolveAttempt(backend.solver, settings, status, iters, seconds, False))
            if status.startswith("infeasible"):
                said_infeasible = True
                if status == "infeasible":
                    return "infeasible", None
            continue
        if status != "optimal" or theta.value is None:
            attempts.append(SolveAttempt(backend.solver, settings, status, iters, seconds, False, "not optimal"))
            continue
        result, reason = _certify(scene, np.array(theta.value, dtype=float))
        attempts.append(SolveAttempt(backend.solver, settings, status, iters, seconds, result is not None, reason))
        if result is not None:
            return "optimal", result
    return ("infeasible" if said_infeasible else "failed"), None


def _certify(scene: LocalScene, theta: np.ndarray) -> tuple[tuple[Ellipse, Verdict, float] | None, str]:
    """Scale theta by the smallest t >= 1 making the hard constraints strict; let the monitor decide."""
    if not np.all(np.isfinite(theta)):
        return None, "non-finite answer"
    f_corners = quadric_rows(scene.footprint.vertices) @ theta
    f_obst = quadric_rows(scene.obstacles) @ theta if len(scene.obstacles) else np.zeros(0)
    P = np.array([[theta[0], theta[1]], [theta[1], theta[2]]])
    lam_min = float(np.linalg.eigvalsh(P)[0])
    if f_corners.max() >= 0 or (f_obst.size and f_obst.min() <= 0) or lam_min <= 0:
        return None, "answer violates a hard constraint beyond repair by scaling"
    t = max(1.0, float(np.max(BODY_LEVEL / f_corners)), 1.0 / lam_min,
            float(np.max(OBSTACLE_LEVEL / f_obst)) if f_obst.size else 1.0)
    for backoff in (SCALE_BACKOFF, 1e3 * SCALE_BACKOFF, 1e6 * SCALE_BACKOFF):
        ts = t * (1 + backoff)
        c = theta * ts
        try:
            ellipse = Ellipse([[c[0], c[1]], [c[1], c[2]]], c[3:5], c[5])
        except InvalidArgument as exc:
            return None, f"scaled answer is not an ellipse ({exc})"
        verdict = _step_verdict(ellipse, scene.footprint, Pose(0.0, 0.0, 0.0), scene.obstacles)  # validated
        if verdict.safe:
            return (ellipse, verdict, ts), f"scaled by t = 1 + {ts - 1:.3g}"
    return None, "monitor rejected: " + "; ".join(f"{c.name} {c.margin:+.3g}" for c in verdict.failures)


def _result(scene: LocalScene, ellipse: Ellipse, verdict: Verdict, report: SolveReport) -> FilterResult:
    f_grid, signs, _ = _exact.quadric_sign(ellipse.P, ellipse.q, ellipse.r, scene.grid, 0.0)
    lam = np.maximum(0.0, f_grid + 1.0)
    nu = max(0.0, ellipse(scene.goal) + 1.0)
    feasible = signs < 0
    for a in (lam, feasible):
        a.setflags(write=False)
    objective = nu + float(lam.sum()) - math.log(float(np.linalg.det(ellipse.P)))
    return FilterResult(ellipse, lam, nu, feasible, objective, report, verdict)
