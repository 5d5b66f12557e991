"""What the safety filter returns: statuses, every solver attempt, and the certified result."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from ..core.checks import Verdict
from ..core.ellipse import Ellipse


class SolveStatus(StrEnum):
    """How one solver attempt ended.  Only ``OPTIMAL`` answers are offered to the monitor."""

    OPTIMAL = "optimal"
    UNBOUNDED = "unbounded"                  # the paper's program has no minimiser (a ray was found)
    R_BOUND_INFEASIBLE = "r cannot exceed -rb"   # unbounded scene whose goal is too far for r >= -rb
    INFEASIBLE = "infeasible"
    INACCURATE = "inaccurate"
    ITERATION_LIMIT = "iteration limit"
    NO_START = "no strictly feasible start"
    BREAKDOWN = "numerical breakdown"
    ERROR = "error"


@dataclass(frozen=True)
class SolveAttempt:
    """One try of one back-end: what it said, how long it took, and whether its answer was accepted."""

    solver: str
    settings: str
    status: SolveStatus
    iterations: int | None
    seconds: float
    accepted: bool
    reason: str = ""

    def to_dict(self) -> dict:
        return {"solver": self.solver, "settings": self.settings, "status": str(self.status),
                "iterations": self.iterations, "seconds": self.seconds, "accepted": self.accepted,
                "reason": self.reason}


@dataclass(frozen=True)
class SolveReport:
    """Every attempt of the fallback chain; the last accepted one is the answer.

    ``program`` names what was solved: "paper" (the paper's optimum), "unbounded scene:
    min trace P" (the paper's program has no minimiser, see :func:`rawsafe.filter.safety_filter`), or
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
    def status(self) -> SolveStatus:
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
        return {"status": str(self.status), "solver": self.solver, "iterations": self.iterations,
                "seconds": self.seconds, "program": self.program, "paper_optimum": self.paper_optimum,
                "scale": self.scale, "attempts": [a.to_dict() for a in self.attempts]}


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
