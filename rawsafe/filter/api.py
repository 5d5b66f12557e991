"""The safety filter's entry point: one back-end contract, certified answers only."""

from __future__ import annotations

from collections.abc import Sequence
from enum import StrEnum

import numpy as np

from ..core.ellipse import Ellipse
from ..core.validate import as_scalar
from ..errors import InfeasibleScene, InvalidArgument
from ..tolerances import R_LOWER_BOUND
from .certify import certify, filter_result
from .reference import DEFAULT_CHAIN, RAY_PROGRAM, ChainLink, solve_reference
from .result import FilterResult, SolveAttempt, SolveReport, SolveStatus
from .scene import LocalScene
from .structured import ANSWERED, solve_min_trace, solve_structured


class Backend(StrEnum):
    """``structured``: :mod:`rawsafe.filter.structured` (the paper's program, 6 x 6 Newton systems), falling
    back to ``reference`` (cvxpy + Clarabel, :mod:`rawsafe.filter.reference`) on any failure."""

    STRUCTURED = "structured"
    REFERENCE = "reference"


DEFAULT_BACKEND = Backend.STRUCTURED

#: The two unbounded-scene rules, tried in this order (see the reference module).
_UNBOUNDED_RULES = (("unbounded scene: min trace P", False), ("unbounded scene: min trace P + nu", True))


def safety_filter(scene: LocalScene, *, backend: Backend | str = DEFAULT_BACKEND,
                  r_lower_bound: float = R_LOWER_BOUND, chain: Sequence[ChainLink] = DEFAULT_CHAIN,
                  warm_start: Ellipse | None = None) -> FilterResult:
    """Solve the paper's SDP for ``scene`` and return a monitor-certified ellipse.

    ``backend="structured"`` (the default) solves it with :mod:`rawsafe.filter.structured` and falls
    back to ``"reference"`` (cvxpy + Clarabel, a fallback chain of settings, then SCS) on any failure.
    Either answer is certified by the monitor.  ``warm_start`` (structured only) is a guess of the
    answer in the scene's frame, e.g. the previous cycle's ellipse moved into it: it changes the work
    done, never the optimum.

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
    >>> res.verdict.safe, res.report.status == "optimal"
    (True, True)
    """
    try:
        backend = Backend(backend)
    except ValueError:
        raise InvalidArgument("backend", f"must be one of {[b.value for b in Backend]}, got {backend!r}") from None
    if warm_start is not None and not isinstance(warm_start, Ellipse):
        raise InvalidArgument("warm_start", f"must be an Ellipse or None, got {type(warm_start).__name__}")
    rb = as_scalar(r_lower_bound, "r_lower_bound", low=1.0, high=1e8)
    inside = scene.footprint.contains(scene.obstacles)
    if inside.any():
        i = int(np.flatnonzero(inside)[0])
        raise InfeasibleScene(f"obstacles[{i}] = {scene.obstacles[i].tolist()} lies inside the footprint: "
                              "no ellipse has the body at f <= -1 and the point at f >= 1")
    attempts: list[SolveAttempt] = []
    if backend == Backend.STRUCTURED:
        found, unbounded = _structured(scene, rb, warm_start, attempts)
        if found is not None:
            return found
        return solve_reference(scene, rb, chain, attempts, known_unbounded=unbounded)
    return solve_reference(scene, rb, chain, attempts)


def _structured(scene: LocalScene, rb: float, warm_start: Ellipse | None, attempts: list[SolveAttempt]
                ) -> tuple[FilterResult | None, bool]:
    """The structured back-end: the paper's program, or an unbounded-scene rule when it has no minimiser.
    Returns (the certified result or None, whether the scene was found unbounded)."""
    fp = scene.footprint
    res = solve_structured(fp.vertices, scene.obstacles, scene.grid, scene.goal,
                           warm=None if warm_start is None else np.array(warm_start.coefficients))
    found = certify(scene, res.theta) if res.status in ANSWERED else None
    label = (f"gap bound {res.gap_bound:.2g}, {res.rounds} round(s), {res.n_constraints} obstacle rows, "
             f"{res.n_hinges} hinge rows" + (", warm start" if warm_start is not None else ""))
    attempts.append(SolveAttempt("STRUCTURED", label, res.status, res.iterations, res.seconds,
                                 found is not None and found.accepted, found.reason if found else res.detail))
    if found is not None and found.accepted:
        return filter_result(scene, found, SolveReport(tuple(attempts), "paper", True, found.scale)), False
    if res.status != SolveStatus.UNBOUNDED:
        return None, False
    ray = res.theta
    for program, soft in _UNBOUNDED_RULES:
        res = solve_min_trace(fp.vertices, scene.obstacles, scene.grid, scene.goal, ray, rb, soft_goal=soft)
        found = certify(scene, res.theta) if res.status in ANSWERED else None
        attempts.append(SolveAttempt("STRUCTURED", f"{program}; gap bound {res.gap_bound:.2g}", res.status,
                                     res.iterations, res.seconds, found is not None and found.accepted,
                                     found.reason if found else res.detail))
        if found is not None and found.accepted:
            return filter_result(scene, found, SolveReport(tuple(attempts), program, False, found.scale)), True
        if res.status != SolveStatus.R_BOUND_INFEASIBLE:  # the soft rule is for a goal too far for r >= -rb only
            return None, True
    # neither rule holds with r >= -rb (points within millimetres of the body need a steeper quadric):
    # the paper's program decreases without bound along the ray, so the ray itself is the answer
    found = certify(scene, ray)
    attempts.append(SolveAttempt("STRUCTURED", RAY_PROGRAM, SolveStatus.UNBOUNDED, 0, 0.0, found.accepted,
                                 found.reason))
    if found.accepted:
        return filter_result(scene, found, SolveReport(tuple(attempts), RAY_PROGRAM, False, found.scale)), True
    return None, True
