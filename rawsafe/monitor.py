"""The trusted runtime monitor: exact checks of the RAW safety argument (paper §IV-C).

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
from collections.abc import Sequence
from dataclasses import dataclass, field
from fractions import Fraction

import numpy as np

from . import _exact
from ._validate import as_points
from .ellipse import Ellipse
from .errors import InvalidArgument
from .footprint import Footprint, Pose
from .motion import ArcMotion, LineMotion, Motion
from .tolerances import MAX_ARC_PIECE_RAD, POSE_CONSISTENCY_M, ROOT_SHRINK

#: The SDP's margins (paper §IV-B): body corners at f <= BODY_LEVEL, obstacle points at
#: f >= OBSTACLE_LEVEL; the body must stay at f <= SAFE_LEVEL.  The level-set gap
#: R1^2 - R2^2 = SAFE_LEVEL - BODY_LEVEL = 1 (proofs/level_gap.py imports these).
BODY_LEVEL = -1.0
SAFE_LEVEL = 0.0
OBSTACLE_LEVEL = 1.0

__all__ = [
    "Check", "Verdict", "check_step", "check_transition", "check_motion", "safe_duration",
    "LineGeometry", "ArcGeometry", "motion_geometry", "decide_geometry", "step_checks", "transition_checks",
]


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
    det_s, rational_det = _exact.det2_sign(p11, p12, p22)
    shifted_s, rational_shifted = _exact.det2_sign(p11, p12, p22, 1.0)
    rational = rational_det or rational_shifted
    pd = p11 > 0 and det_s > 0
    geq_identity = p11 - 1.0 >= 0 and p22 - 1.0 >= 0 and shifted_s >= 0
    margin = float(e.eigenvalues[0]) - 1.0
    return Check("ellipse_well_formed", bool(pd and geq_identity), margin, "1/m^2 (lambda_min(P) - 1)",
                 bool(rational), "" if geq_identity else "P >= I violated")


def _inside_check(name: str, e: Ellipse, vertices: np.ndarray, level: float) -> Check:
    values, signs, undecided = _exact.quadric_sign(e.P, e.q, e.r, vertices, level)
    bad = np.flatnonzero(signs > 0)
    margin = float(level - values.max())
    detail = (f"vertex {int(bad[0])} at {vertices[bad[0]].tolist()} has f = {values[bad[0]]:.17g} > {level:g}"
              if bad.size else "")
    return Check(name, bad.size == 0, margin, "f units", bool(undecided.any()), detail)


def _obstacle_check(e: Ellipse, points: np.ndarray) -> Check:
    if len(points) == 0:
        return Check("obstacles_outside", True, math.inf, "f units", False, "no obstacle points")
    values, signs, undecided = _exact.quadric_sign(e.P, e.q, e.r, points, OBSTACLE_LEVEL)
    bad = np.flatnonzero(signs < 0)
    i = int(np.argmin(values))
    if bad.size:
        k = int(bad[0])
        detail = f"point {k} at {points[k].tolist()} has f = {values[k]:.17g} < {OBSTACLE_LEVEL:g}"
    else:
        detail = f"closest point {i} at {points[i].tolist()}"
    margin = float(values[i] - OBSTACLE_LEVEL)
    return Check("obstacles_outside", bad.size == 0, margin, "f units", bool(undecided.any()), detail)


def _gap_check(e: Ellipse) -> Check:
    """Lambda <= -1, i.e. (det P > 0, checked at construction) 4 det(P)(r + 1) - q^T adj(P) q <= 0:
    filtered, rationals where the bound cannot decide."""
    c = e.coefficients
    sign = _exact.filtered_sign(_exact.schur_gap(*c, BODY_LEVEL), _exact.schur_gap_magnitude(*c, BODY_LEVEL),
                                _exact.SCHUR_GAP_DEPTH)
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
    >>> e = Ellipse(P=[[1.0, 0.0], [0.0, 1.0]], q=[0.0, 0.0], r=-4.0)
    >>> check_step(e, Footprint.square(1.0), Pose(0, 0, 0), [[3.0, 0.0]]).safe
    True
    """
    return _step_verdict(ellipse, footprint, pose, as_points(obstacles, "obstacles"))


def _step_verdict(ellipse: Ellipse, footprint: Footprint, pose: Pose, pts: np.ndarray) -> Verdict:
    """``check_step`` on obstacle points already validated by ``as_points`` (e.g. a LocalScene's)."""
    verts = footprint.at(pose)
    checks = step_checks(ellipse, verts, pts)
    inputs = {"ellipse": ellipse, "footprint": footprint, "pose": pose, "vertices": verts, "obstacles": pts}
    return Verdict("step", checks, inputs)


def check_transition(ellipse: Ellipse, next_ellipse: Ellipse, footprint: Footprint, next_pose: Pose) -> Verdict:
    """Check d: Xi(C_{t+1}) lies in Psi_t and in Psi_{t+1}, i.e. in Gamma_t^{t+1} (Lemma 3).

    Both ellipses must be given in one frame (e.g. the world frame).
    """
    verts = footprint.at(next_pose)
    checks = transition_checks(ellipse, next_ellipse, verts)
    inputs = {"ellipse": ellipse, "next_ellipse": next_ellipse, "footprint": footprint, "pose": next_pose,
              "vertices": verts}
    return Verdict("transition", checks, inputs)


# ------------------------------------------------------------------------ motion checks
@dataclass(frozen=True)
class LineGeometry:
    """What check f decides for a line: vertices w_k + s d, s in [0, length] (all exact doubles)."""

    vertices: np.ndarray
    direction: np.ndarray
    length: float


@dataclass(frozen=True)
class ArcGeometry:
    """What check f decides for an arc: vertices rotated about ``centre`` by sense * psi.

    The rotation is split into ``pieces`` equal steps whose half-angle tangent is
    the double ``half_tan`` (rounded up, so the checked arc covers the driven one).
    """

    vertices: np.ndarray
    centre: np.ndarray
    sense: int
    pieces: int
    half_tan: float


Geometry = LineGeometry | ArcGeometry


def motion_geometry(footprint: Footprint, motion: Motion) -> Geometry:
    """The exact-checkable description of ``motion`` of the body (double precision from the pose)."""
    verts = footprint.at(motion.start)
    if isinstance(motion, LineMotion):
        return LineGeometry(verts, motion.direction, motion.length)
    angle = motion.angle
    pieces = max(1, math.ceil(angle / MAX_ARC_PIECE_RAD))
    half = math.tan(angle / (2 * pieces))
    half = math.nextafter(math.nextafter(half, math.inf), math.inf)  # covers tan's rounding (< 1 ulp)
    return ArcGeometry(verts, motion.centre, motion.sense, pieces, half if angle > 0 else 0.0)


def _exact_pqr(e: Ellipse) -> tuple[tuple, tuple, Fraction]:
    """(P rows, q, r) as Fractions, in the shape the coefficient formulas of _exact take."""
    p11, p12, p22, q1, q2, r = e.exact_coefficients()
    return ((p11, p12), (None, p22)), (q1, q2), r


def _line_decision(e: Ellipse, g: LineGeometry) -> tuple[bool, int | None]:
    """f along w_k + s d is convex in s, so it is <= 0 on [0, L] iff c = f(w_k) <= 0 and
    a L^2 + b L + c <= 0.  Both signs filtered for all vertices at once (the same formula on
    absolute values bounds the rounding, _exact), rationals for a vertex the bound cannot decide."""
    p11, p12, p22, q1, q2, r = e.coefficients
    w, d, L = g.vertices, g.direction, float(g.length)
    a, b, c = _exact.line_coefficients(((p11, p12), (None, p22)), (q1, q2), r, (w[:, 0], w[:, 1]), d)
    A, B, C = _exact.line_coefficients(((abs(p11), abs(p12)), (None, abs(p22))), (abs(q1), abs(q2)), abs(r),
                                       (np.abs(w[:, 0]), np.abs(w[:, 1])), np.abs(d))
    start = _exact.filtered_sign(c, C, _exact.LINE_END_DEPTH)
    end = _exact.filtered_sign(a * L * L + b * L + c, A * L * L + B * L + C, _exact.LINE_END_DEPTH)
    exact = None
    for k in range(len(w)):
        if start[k] < 0 and end[k] < 0:
            continue
        if start[k] > 0 or end[k] > 0:
            return False, k
        exact = exact or (_exact_pqr(e), _exact.to_fractions(d), Fraction(L))
        (P, q, rf), df, Lf = exact
        a_, b_, c_ = _exact.line_coefficients(P, q, rf, _exact.to_fractions(w[k]), df)
        if c_ > 0 or a_ * Lf * Lf + b_ * Lf + c_ > 0:
            return False, k
    return True, None


def _arc_certainly_safe(e: Ellipse, g: ArcGeometry) -> np.ndarray:
    """Per vertex of a one-piece arc: the 12 x Bernstein coefficients of its quartic, evaluated in floats
    with the a-priori bound of ``_exact.arc_quartic_magnitude``, all certainly < 0 (then the exact
    subdivision would say "safe" at its first step).  False decides nothing."""
    if g.pieces != 1:
        return np.zeros(len(g.vertices), dtype=bool)
    p11, p12, p22, q1, q2, r = e.coefficients
    P, q, ctr, U = ((p11, p12), (None, p22)), (q1, q2), (float(g.centre[0]), float(g.centre[1])), g.half_tan
    w = (g.vertices[:, 0], g.vertices[:, 1])
    form = _exact.arc_quadratic_form(P, q, r, ctr, (w[0] - ctr[0], w[1] - ctr[1]), g.sense)
    values = _exact.bernstein12(_exact.arc_quartic(form), U)
    scales = _exact.bernstein12(_exact.arc_quartic_magnitude(P, q, r, ctr, w), U)
    safe = np.ones(len(g.vertices), dtype=bool)
    for v, m in zip(values, scales, strict=True):
        safe &= _exact.filtered_sign(v, m, _exact.ARC_BERNSTEIN_DEPTH) < 0
    return safe


def _arc_decision(e: Ellipse, g: ArcGeometry) -> tuple[str, int | None]:
    certain = _arc_certainly_safe(e, g)
    if certain.all():
        return "safe", None
    P, q, r = _exact_pqr(e)
    ctr = _exact.to_fractions(g.centre)
    U = Fraction(g.half_tan)
    cs, sn = (1 - U * U) / (1 + U * U), 2 * U / (1 + U * U)
    sigma = g.sense
    for k, w in enumerate(g.vertices):
        if certain[k]:
            continue
        dx, dy = Fraction(float(w[0])) - ctr[0], Fraction(float(w[1])) - ctr[1]
        for _ in range(g.pieces):
            form = _exact.arc_quadratic_form(P, q, r, ctr, (dx, dy), sigma)
            status = _exact.bernstein_max_nonpositive(_exact.arc_quartic(form), U)
            if status != "safe":
                return status, k
            dx, dy = cs * dx - sigma * sn * dy, sigma * sn * dx + cs * dy
    return "safe", None


def _float_profile(e: Ellipse, g: Geometry, samples: int = 64) -> np.ndarray:
    """f at every vertex along the motion, sampled (for margins and root proposals only)."""
    if isinstance(g, LineGeometry):
        s = np.linspace(0.0, g.length, samples)
        pts = g.vertices[:, None, :] + s[None, :, None] * g.direction[None, None, :]
    else:
        psi = np.linspace(0.0, 2 * g.pieces * math.atan(g.half_tan), samples) * g.sense
        rel = g.vertices - g.centre
        c, s_ = np.cos(psi), np.sin(psi)
        pts = g.centre + np.stack([c[None] * rel[:, :1] - s_[None] * rel[:, 1:], s_[None] * rel[:, :1]
                                   + c[None] * rel[:, 1:]], axis=-1)
    return e(pts.reshape(-1, 2)).reshape(len(g.vertices), samples)


def _decide(e: Ellipse, g: Geometry) -> tuple[str, int | None]:
    if isinstance(g, LineGeometry):
        ok, k = _line_decision(e, g)
        return ("safe" if ok else "unsafe"), k
    return _arc_decision(e, g)


def decide_geometry(e: Ellipse, geometries: Sequence[Geometry], _safe: frozenset[int] = frozenset()) -> Check:
    """Check f on already-built geometries (what a certificate records).  ``_safe``: indices this
    module has just decided "safe" on these very objects (``safe_duration``), not decided twice."""
    worst = -math.inf
    for i, g in enumerate(geometries):
        status, k = ("safe", None) if i in _safe else _decide(e, g)
        worst = max(worst, float(_float_profile(e, g).max()))
        if status != "safe":
            return Check("motion_inside", False, -max(worst, 0.0), "f units (-max f, sampled)", True,
                         f"segment {i}, vertex {k}: {status}")
    return Check("motion_inside", True, -worst, "f units (-max f, sampled)", True, "")


def _continuity(motions: Sequence[Motion]) -> Check:
    gap = 0.0
    for a, b in zip(motions[:-1], motions[1:], strict=True):
        ea, sb = a.end, b.start
        gap = max(gap, math.hypot(ea.x - sb.x, ea.y - sb.y), abs(math.remainder(ea.theta - sb.theta, 2 * math.pi)))
    ok = gap <= POSE_CONSISTENCY_M
    return Check("motion_continuous", ok, POSE_CONSISTENCY_M - gap, "m or rad", False,
                 "" if ok else f"segments do not join: gap {gap:.3g}")


def check_motion(ellipse: Ellipse, footprint: Footprint, motions: Sequence[Motion]) -> Verdict:
    """Check f: along every segment every footprint vertex stays at f <= 0, decided exactly.

    Examples
    --------
    >>> e = Ellipse(P=[[1.0, 0.0], [0.0, 1.0]], q=[0.0, 0.0], r=-9.0)
    >>> check_motion(e, Footprint.square(1.0), [LineMotion(Pose(0, 0, 0), 1.0)]).safe
    True
    >>> check_motion(e, Footprint.square(1.0), [LineMotion(Pose(0, 0, 0), 3.0)]).safe
    False
    """
    motions = _as_motions(motions)
    geoms = [motion_geometry(footprint, m) for m in motions]
    checks = (_continuity(motions), decide_geometry(ellipse, geoms))
    inputs = {"ellipse": ellipse, "footprint": footprint, "motions": motions, "geometries": geoms}
    return Verdict("motion", checks, inputs)


def _as_motions(motions: Sequence[Motion]) -> list[Motion]:
    motions = list(motions)
    if not motions:
        raise InvalidArgument("motions", "needs at least one segment")
    for i, m in enumerate(motions):
        if not isinstance(m, (LineMotion, ArcMotion)):
            raise InvalidArgument(f"motions[{i}]", f"must be a LineMotion or ArcMotion, got {type(m).__name__}")
    return motions


def safe_duration(ellipse: Ellipse, footprint: Footprint, motions: Sequence[Motion], *, t_max: float = 1.0
                  ) -> tuple[float, Verdict]:
    """Largest certified time T <= t_max (s) for which driving ``motions`` keeps the body in f <= 0.

    ΔT tuning of Lemmas 1–2.  A float root proposes T; the motion truncated at T
    is then decided exactly (shrinking T on failure), so the returned T comes
    with a verdict that certifies it.  Returns (0.0, failing verdict) when the
    body is already outside f <= 0 at the start.
    """
    motions = _as_motions(motions)
    kept: list[tuple[Motion, Geometry]] = []
    elapsed = 0.0
    for m in motions:
        budget = t_max - elapsed
        if budget <= 0:
            break
        cand = m.truncated(budget)
        g = motion_geometry(footprint, cand)
        if cand.length > 0 and _decide(ellipse, g)[0] != "safe":
            cand, g = _certified_prefix(ellipse, footprint, cand)
            if cand.length > 0:
                kept.append((cand, g))
                elapsed += cand.duration
            break
        kept.append((cand, g))
        elapsed += cand.duration
    if not kept:
        return elapsed, check_motion(ellipse, footprint, [motions[0].truncated(0.0)])
    # the verdict of check_motion on the kept motions, without deciding each geometry a second time
    # (zero-length candidates were not decided: they are decided now)
    done = frozenset(i for i, (m, _) in enumerate(kept) if m.length > 0)
    ms, geoms = [m for m, _ in kept], [g for _, g in kept]
    checks = (_continuity(ms), decide_geometry(ellipse, geoms, done))
    return elapsed, Verdict("motion", checks, {"ellipse": ellipse, "footprint": footprint, "motions": ms,
                                               "geometries": geoms})


def _certified_prefix(e: Ellipse, fp: Footprint, m: Motion) -> tuple[Motion, Geometry]:
    """The longest prefix of m found safe (and its geometry): first float crossing of f = 0, shrunk until
    exactly certified; the zero-length prefix if none."""
    prof = _float_profile(e, motion_geometry(fp, m), samples=257)
    above = np.flatnonzero((prof > 0).any(axis=0))
    if prof[:, 0].max() > 0 or (above.size and above[0] == 0):
        zero = m.truncated(0.0)
        return zero, motion_geometry(fp, zero)
    hi_idx = int(above[0]) if above.size else 256
    lo, hi = m.length * (hi_idx - 1) / 256, m.length * hi_idx / 256
    for _ in range(60):  # float bisection of the first crossing between two samples
        mid = 0.5 * (lo + hi)
        g = motion_geometry(fp, m.truncated(mid))
        if _float_profile(e, g, samples=2)[:, -1].max() > 0:
            hi = mid
        else:
            lo = mid
    length = lo * (1 - ROOT_SHRINK)
    for _ in range(64):
        cand = m.truncated(length)
        g = motion_geometry(fp, cand)
        if _decide(e, g)[0] == "safe":
            return cand, g
        length *= 0.5
    zero = m.truncated(0.0)
    return zero, motion_geometry(fp, zero)
