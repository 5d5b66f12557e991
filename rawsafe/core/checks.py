"""The trusted runtime monitor, point checks a–e of the RAW safety argument (paper §IV-C).

Depends on numpy and the standard library only (a test asserts that importing
it pulls in neither cvxpy, scipy, sympy nor matplotlib), and on no solver: it
re-checks whatever an optimiser or planner proposes.  Every check returns a
signed margin (positive = safe) and is *decided* exactly: point and matrix
predicates by a float filter with a proven error bound and a rational fallback
(:mod:`rawsafe._exact`), motion segments in rational arithmetic.  A check that
cannot be decided fails.  Checks:

a. ``ellipse_well_formed``  P symmetric, P > 0, P >= I (the SDP's constraint).
b. ``footprint_in_level_-1`` / ``footprint_in_level_0``  the corners Xi(C_t) at
   f <= -1 (the SDP's margin) and f <= 0.
c. ``obstacles_outside``  every obstacle point at f >= 1.
d. ``next_footprint_in_current`` / ``next_footprint_in_next``  Xi(C_{t+1}) in
   Psi_t and in Psi_{t+1}, i.e. in Gamma_t^{t+1} (Lemma 3 and the theorem).
e. ``level_set_gap``  R2 real (Lambda <= -1), so R1 > R2 >= 0 and
   R1^2 - R2^2 = 1; the margin is the metric gap in metres.
f. ``motion_inside``  every footprint vertex stays at f <= 0 along each line or
   arc segment (Lemmas 1–2), with ``safe_duration`` the largest certified time.

The footprint must be convex: f is convex, so its maximum over the body is
attained at a vertex, and checking the vertices checks the whole body
(proofs/vertex_sufficiency.py).  Along a line f is a quadratic in arc length
with positive leading coefficient (maximum at an endpoint); along an arc it is
a trigonometric polynomial of degree 2, decided by Bernstein subdivision of
the equivalent quartic in tan(psi/2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import exact
from .ellipse import Ellipse
from .footprint import Footprint, Pose
from .validate import as_points, require_type

#: The SDP's margins (paper §IV-B): body corners at f <= BODY_LEVEL, obstacle points at
#: f >= OBSTACLE_LEVEL; the body must stay at f <= SAFE_LEVEL.  The level-set gap
#: R1^2 - R2^2 = SAFE_LEVEL - BODY_LEVEL = 1 (proofs/level_gap.py imports these).
BODY_LEVEL = -1.0
SAFE_LEVEL = 0.0
OBSTACLE_LEVEL = 1.0



@dataclass(frozen=True)
class Check:
    """One decided safety condition.  ``margin`` > 0 means safe, in ``unit``; ``exact`` tells whether
    the rational path was needed for the decision."""

    name: str
    passed: bool
    margin: float
    unit: str
    exact: bool
    detail: str = ""

    def to_dict(self) -> dict:
        return {"name": self.name, "passed": self.passed, "margin": _json_float(self.margin), "unit": self.unit,
                "exact": self.exact, "detail": self.detail}


@dataclass(frozen=True)
class Verdict:
    """The outcome of a group of checks together with the inputs they were decided on.

    ``safe`` is True only when there is at least one check and every check passed.
    """

    kind: str
    checks: tuple[Check, ...]
    inputs: dict = field(repr=False)

    @property
    def safe(self) -> bool:
        return bool(self.checks) and all(c.passed for c in self.checks)

    @property
    def failures(self) -> tuple[Check, ...]:
        return tuple(c for c in self.checks if not c.passed)

    @property
    def exact_checks(self) -> tuple[str, ...]:
        """Names of the checks whose decision needed exact rational arithmetic."""
        return tuple(c.name for c in self.checks if c.exact)

    def check(self, name: str) -> Check:
        for c in self.checks:
            if c.name == name:
                return c
        raise KeyError(name)

    def __str__(self) -> str:
        head = f"{self.kind}: {'SAFE' if self.safe else 'UNSAFE'}"
        rows = [f"  {'ok ' if c.passed else 'FAIL'} {c.name:<28} margin {c.margin:+.6g} {c.unit}"
                + (" [exact]" if c.exact else "") + (f"  {c.detail}" if c.detail else "") for c in self.checks]
        return "\n".join([head, *rows])


def _json_float(x: float) -> float | str:
    return x if math.isfinite(x) else repr(x)


# ------------------------------------------------------------------------ point checks
def _ellipse_check(e: Ellipse) -> Check:
    """P > 0 and P >= I: p11 > 0, det P > 0, p11 - 1 >= 0, p22 - 1 >= 0 (float subtraction keeps the
    sign exactly), det(P - I) >= 0 (filtered, rationals where the bound cannot decide)."""
    p11, p12, p22 = (float(v) for v in (e.P[0, 0], e.P[0, 1], e.P[1, 1]))
    det_s, rational_det = exact.det2_sign(p11, p12, p22)
    shifted_s, rational_shifted = exact.det2_sign(p11, p12, p22, 1.0)
    rational = rational_det or rational_shifted
    pd = p11 > 0 and det_s > 0
    geq_identity = p11 - 1.0 >= 0 and p22 - 1.0 >= 0 and shifted_s >= 0
    margin = float(e.eigenvalues[0]) - 1.0
    return Check("ellipse_well_formed", bool(pd and geq_identity), margin, "1/m^2 (lambda_min(P) - 1)",
                 bool(rational), "" if geq_identity else "P >= I violated")


def _inside_check(name: str, e: Ellipse, vertices: np.ndarray, level: float) -> Check:
    values, signs, undecided = exact.quadric_sign(e.P, e.q, e.r, vertices, level)
    bad = np.flatnonzero(signs > 0)
    margin = float(level - values.max())
    detail = (f"vertex {int(bad[0])} at {vertices[bad[0]].tolist()} has f = "
              f"{_value(values, bad[0], level, '+')} > {level:g}" if bad.size else "")
    return Check(name, bad.size == 0, margin, "f units", bool(undecided.any()), detail)


def _value(values: np.ndarray, i: int, level: float, side: str) -> str:
    """The value of f for a detail; where it rounds to the level itself, which side it lies on."""
    v = float(values[i])
    return f"{v:.17g}" if v != level else f"{level:g} {side} (a difference no double shows; decided exactly)"


def _obstacle_check(e: Ellipse, points: np.ndarray) -> Check:
    if len(points) == 0:
        return Check("obstacles_outside", True, math.inf, "f units", False, "no obstacle points")
    values, signs, undecided = exact.quadric_sign(e.P, e.q, e.r, points, OBSTACLE_LEVEL)
    bad = np.flatnonzero(signs < 0)
    i = int(np.argmin(values))
    if bad.size:
        k = int(bad[0])
        detail = (f"point {k} at {points[k].tolist()} has f = {_value(values, k, OBSTACLE_LEVEL, '-')} "
                  f"< {OBSTACLE_LEVEL:g}")
    else:
        detail = f"closest point {i} at {points[i].tolist()}"
    margin = float(values[i] - OBSTACLE_LEVEL)
    return Check("obstacles_outside", bad.size == 0, margin, "f units", bool(undecided.any()), detail)


def _gap_check(e: Ellipse) -> Check:
    """Lambda <= -1, i.e. (det P > 0, checked at construction) 4 det(P)(r + 1) - q^T adj(P) q <= 0:
    filtered, rationals where the bound cannot decide."""
    c = e.coefficients
    sign = exact.filtered_sign(exact.schur_gap(*c, BODY_LEVEL), exact.schur_gap_magnitude(*c, BODY_LEVEL),
                                exact.SCHUR_GAP_DEPTH)
    rational = sign == 0
    ok = (e.exact_schur() <= BODY_LEVEL) if rational else bool(sign < 0)  # R2^2 = -1 - Lambda >= 0: R1 > R2 >= 0
    lam = e.schur
    detail = (f"R1={e.R1:.6g}, R2={e.R2:.6g}, R1^2-R2^2={SAFE_LEVEL - BODY_LEVEL:g}"
              if ok else f"Lambda={lam:.6g} > {BODY_LEVEL:g}: that level set is empty")
    margin = e.metric_gap(BODY_LEVEL, SAFE_LEVEL) if ok else -math.inf
    return Check("level_set_gap", bool(ok), margin, "m (metric gap, levels -1..0)", bool(rational), detail)


def step_checks(ellipse: Ellipse, vertices: np.ndarray, obstacles: np.ndarray) -> tuple[Check, ...]:
    """Checks a, b, c, e on given world vertices (what a certificate records)."""
    return (
        _ellipse_check(ellipse),
        _inside_check("footprint_in_level_-1", ellipse, vertices, BODY_LEVEL),
        _inside_check("footprint_in_level_0", ellipse, vertices, SAFE_LEVEL),
        _obstacle_check(ellipse, obstacles),
        _gap_check(ellipse),
    )


def transition_checks(ellipse: Ellipse, next_ellipse: Ellipse, vertices: np.ndarray) -> tuple[Check, ...]:
    """Check d on given world vertices of the footprint at C_{t+1}."""
    return (
        _inside_check("next_footprint_in_current", ellipse, vertices, SAFE_LEVEL),
        _inside_check("next_footprint_in_next", next_ellipse, vertices, SAFE_LEVEL),
    )


def check_step(ellipse: Ellipse, footprint: Footprint, pose: Pose, obstacles: np.ndarray) -> Verdict:
    """Checks a, b, c, e for the ellipse Psi_t around the footprint at C_t = ``pose``.

    Parameters
    ----------
    ellipse : Psi_t, in the same frame as ``pose`` and ``obstacles``.
    footprint : convex body, body frame (m).
    pose : C_t (m, rad).
    obstacles : (m, 2) obstacle points O_t in metres; may be empty.

    Examples
    --------
    >>> from rawsafe.core import Ellipse, Footprint, Pose
    >>> e = Ellipse(P=[[1.0, 0.0], [0.0, 1.0]], q=[0.0, 0.0], r=-4.0)
    >>> check_step(e, Footprint.square(1.0), Pose(0, 0, 0), [[3.0, 0.0]]).safe
    True
    """
    require_type(ellipse, Ellipse, "ellipse")
    require_type(footprint, Footprint, "footprint")
    require_type(pose, Pose, "pose")
    pts = as_points(obstacles, "obstacles")
    verts = footprint.at(pose)
    checks = step_checks(ellipse, verts, pts)
    inputs = {"ellipse": ellipse, "footprint": footprint, "pose": pose, "vertices": verts, "obstacles": pts}
    return Verdict("step", checks, inputs)


def check_transition(ellipse: Ellipse, next_ellipse: Ellipse, footprint: Footprint, next_pose: Pose) -> Verdict:
    """Check d: Xi(C_{t+1}) lies in Psi_t and in Psi_{t+1}, i.e. in Gamma_t^{t+1} (Lemma 3).

    Both ellipses must be given in one frame (e.g. the world frame).
    """
    require_type(ellipse, Ellipse, "ellipse")
    require_type(next_ellipse, Ellipse, "next_ellipse")
    require_type(footprint, Footprint, "footprint")
    require_type(next_pose, Pose, "next_pose")
    verts = footprint.at(next_pose)
    checks = transition_checks(ellipse, next_ellipse, verts)
    inputs = {"ellipse": ellipse, "next_ellipse": next_ellipse, "footprint": footprint, "pose": next_pose,
              "vertices": verts}
    return Verdict("transition", checks, inputs)
