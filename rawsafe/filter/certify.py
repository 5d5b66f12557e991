"""From a solver's answer to a certified filter result: scale until the monitor accepts, then the slacks.

Scaling (P, q, r) by t > 0 keeps the sign of f everywhere, so {f <= 0} is unchanged; t >= 1
makes the corners' f more negative and the obstacles' more positive, and t P >= I once
t >= 1 / lambda_min(P).  So scaling can repair solver round-off in the hard constraints but
never makes an unsafe ellipse safe: the monitor decides every scaled copy exactly.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

from ..core import exact
from ..core.checks import BODY_LEVEL, OBSTACLE_LEVEL, Verdict, check_step
from ..core.ellipse import Ellipse
from ..core.footprint import Pose
from ..errors import InvalidArgument
from ..tolerances import SCALE_BACKOFF
from .result import FilterResult, SolveReport
from .scene import LocalScene, quadric_rows

#: Relative back-offs tried on top of the smallest repairing scale (each 1000 x the last).
BACKOFFS = (SCALE_BACKOFF, 1e3 * SCALE_BACKOFF, 1e6 * SCALE_BACKOFF)


@dataclass(frozen=True)
class Scaled:
    """The first scaled copy the monitor accepted (``accepted``), else the last one tried: its ``ellipse``
    and ``verdict`` (None when none could be built), the factor ``scale`` and a ``reason``."""

    accepted: bool
    ellipse: Ellipse | None
    verdict: Verdict | None
    scale: float
    reason: str


def scale_until_accepted(theta: np.ndarray, factors: Iterable[float], judge: Callable[[Ellipse], Verdict]
                         ) -> Scaled:
    """Try ``theta = (p11, p12, p22, q1, q2, r)`` scaled by each factor in turn; the first copy whose
    verdict ``judge`` calls safe is returned."""
    ellipse, verdict, reason, t = None, None, "no scale factor tried", math.nan
    for t in factors:
        c = np.asarray(theta, dtype=float) * t
        try:
            ellipse = Ellipse([[c[0], c[1]], [c[1], c[2]]], c[3:5], c[5])
        except InvalidArgument as exc:
            return Scaled(False, ellipse, verdict, t, f"scaled answer is not an ellipse ({exc})")
        verdict = judge(ellipse)
        if verdict.safe:
            return Scaled(True, ellipse, verdict, t, f"scaled by t = 1 + {t - 1:.3g}")
        reason = "monitor rejected: " + "; ".join(f"{c.name} {c.margin:+.3g}" for c in verdict.failures)
    return Scaled(False, ellipse, verdict, t, reason)


def certify(scene: LocalScene, theta: np.ndarray) -> Scaled:
    """Scale a solver's theta by the smallest t >= 1 making the hard constraints strict (plus BACKOFFS);
    the monitor decides each copy (checks a, b, c, e in the robot frame)."""
    if not np.all(np.isfinite(theta)):
        return Scaled(False, None, None, math.nan, "non-finite answer")
    f_corners = quadric_rows(scene.footprint.vertices) @ theta
    f_obst = quadric_rows(scene.obstacles) @ theta if len(scene.obstacles) else np.zeros(0)
    P = np.array([[theta[0], theta[1]], [theta[1], theta[2]]])
    lam_min = float(np.linalg.eigvalsh(P)[0])
    if f_corners.max() >= 0 or (f_obst.size and f_obst.min() <= 0) or lam_min <= 0:
        return Scaled(False, None, None, math.nan, "answer violates a hard constraint beyond repair by scaling")
    t = max(1.0, float(np.max(BODY_LEVEL / f_corners)), 1.0 / lam_min,
            float(np.max(OBSTACLE_LEVEL / f_obst)) if f_obst.size else 1.0)
    origin = Pose(0.0, 0.0, 0.0)
    return scale_until_accepted(theta, (t * (1 + b) for b in BACKOFFS),
                                lambda e: check_step(e, scene.footprint, origin, scene.obstacles))


def filter_result(scene: LocalScene, found: Scaled, report: SolveReport) -> FilterResult:
    """The certified result: lambda_j = max(0, f(gamma_j) + 1), nu likewise, and the feasible mask
    lambda_j < 1 <=> f(gamma_j) < 0 decided exactly."""
    ellipse = found.ellipse
    f_grid, signs, _ = exact.quadric_sign(ellipse.P, ellipse.q, ellipse.r, scene.grid, 0.0)
    lam = np.maximum(0.0, f_grid + 1.0)
    nu = max(0.0, ellipse(scene.goal) + 1.0)
    feasible = signs < 0
    for a in (lam, feasible):
        a.setflags(write=False)
    objective = nu + float(lam.sum()) - math.log(float(np.linalg.det(ellipse.P)))
    return FilterResult(ellipse, lam, nu, feasible, objective, report, found.verdict)
