"""Check f of the trusted monitor: the body stays in {f <= 0} along line and arc motions (Lemmas 1–2),
and the largest certified time ``safe_duration`` (Delta-T tuning).

Along a line f is a quadratic in arc length with positive leading coefficient (its maximum over an
interval sits at an endpoint); along an arc it is a trigonometric polynomial of degree 2, turned into
a quartic in u = tan(psi / 2) (proofs/motion_segments.py) and decided exactly on [0, U] by
:func:`rawsafe.core.exact.polynomial_nonpositive`, which always decides.

**The checked arc covers the driven one.**  An arc of angle theta = L / rho (the exact quotient of
two doubles) is checked as ``pieces`` <= 4 consecutive rotations by 2 atan(U) each, where the double
U >= tan(theta / (2 pieces)) is computed rigorously (:func:`rawsafe.core.exact.half_angle_upper`)
and the rotation between pieces is the exact rational one, cos = (1 - U^2) / (1 + U^2), sin =
2 U / (1 + U^2).  An arc of FULL_TURN_RAD or more is checked as the whole circle (4 quarter turns,
U = 1 exactly), which contains every rotation.  Checking more than was driven is sound.

**Input domain.**  Coordinates within MAX_COORDINATE_M, ellipse coefficients within MAX_COEFFICIENT,
turning radius within [MIN_TURNING_RADIUS_M, MAX_COORDINATE_M], lengths within [0, MAX_COORDINATE_M]
(the constructors refuse anything else); on it every float filter's bound holds
(:mod:`rawsafe.core.exact`).  Verdicts are exact for the recorded doubles: vertex positions and arc
centres are computed from the pose in floating point (within POSE_ROUNDING_M of the real ones).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum
from fractions import Fraction

import numpy as np

from ..errors import InvalidArgument
from ..tolerances import MAX_COORDINATE_M, ROOT_SHRINK
from . import exact
from .checks import Check, Verdict
from .ellipse import Ellipse
from .footprint import Footprint
from .motion import SPEED_M_PER_S, ArcMotion, LineMotion, Motion, TurnMotion
from .validate import as_scalar, require_type

MOTION_TYPES = (LineMotion, ArcMotion, TurnMotion)
#: An arc of this angle (rad) or more is checked as the whole circle.
FULL_TURN_RAD = 2 * math.pi - 1e-9
QUARTER_TURN_RAD = math.pi / 2
#: Largest gap (m, or rad of heading) between one segment's end and the next one's start that still
#: counts as continuous.  The end pose is recomputed from the recorded segment in floating point: a
#: handful of roundings of coordinates <= 3 MAX_COORDINATE_M (start, centre, rotated offset) plus
#: cos/sin, about 1e-11 m even if the platform's cos/sin err by several ulps; far below anything
#: physical.  Each segment is decided from its own recorded start, so the gap never decides a level.
CONTINUITY_M = 1e-9
#: Float samples per segment of the margins, and of the first-crossing proposal of safe_duration;
#: float bisection steps between two samples.
PROFILE_SAMPLES = 64
PROPOSAL_SAMPLES = 257
BISECTION_STEPS = 60
#: safe_duration's exact bisection stops when the certified length is within this (relative) of one
#: decided unsafe: the returned time is then within it of the true first crossing.
PREFIX_REL_TOL = 1e-7
#: Distance (m) between a vertex computed from a pose in floating point and the real one, for
#: coordinates within MAX_COORDINATE_M: p + R(theta) v takes three roundings of values <= 2e4 m plus
#: cos/sin (glibc: < 1 ulp); 1e-10 m allows 30 ulps of 2e4 m.
POSE_ROUNDING_M = 1e-10


class Decision(StrEnum):
    """An exact decision of check f on one segment."""

    SAFE = "safe"
    UNSAFE = "unsafe"


@dataclass(frozen=True)
class LineGeometry:
    """What check f decides for a line: vertices w_k + s d, s in [0, length] (all exact doubles)."""

    vertices: np.ndarray
    direction: np.ndarray
    length: float


@dataclass(frozen=True)
class ArcGeometry:
    """What check f decides for an arc: vertices rotated about ``centre`` by sense * psi, in ``pieces``
    consecutive rotations by 2 atan(half_tan) (the checked arc covers the driven one)."""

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
    angle = motion.length / motion.turning_radius
    if angle >= FULL_TURN_RAD:
        return ArcGeometry(verts, motion.centre, motion.sense, 4, 1.0)
    pieces = max(1, math.ceil(angle / QUARTER_TURN_RAD))
    half = exact.half_angle_upper(motion.length, motion.turning_radius, pieces)
    if half > 1.0:   # theta lies just past `pieces` quarter turns (rounding): one piece more
        pieces += 1
        half = exact.half_angle_upper(motion.length, motion.turning_radius, pieces)
    return ArcGeometry(verts, motion.centre, motion.sense, pieces, half)


def _line_decision(e: Ellipse, g: LineGeometry) -> tuple[Decision, int | None]:
    """f along w_k + s d is convex in s, so it is <= 0 on [0, L] iff c = f(w_k) <= 0 and
    a L^2 + b L + c <= 0.  Both signs filtered for all vertices at once (the same formula on
    absolute values bounds the rounding, rawsafe.core.exact), rationals for a vertex the bound cannot
    decide."""
    p11, p12, p22, q1, q2, r = e.coefficients
    w, d, L = g.vertices, g.direction, float(g.length)
    a, b, c = exact.line_coefficients(((p11, p12), (None, p22)), (q1, q2), r, (w[:, 0], w[:, 1]), d)
    A, B, C = exact.line_coefficients(((abs(p11), abs(p12)), (None, abs(p22))), (abs(q1), abs(q2)), abs(r),
                                      (np.abs(w[:, 0]), np.abs(w[:, 1])), np.abs(d))
    start = exact.filtered_sign(c, C, exact.LINE_END_DEPTH)
    end = exact.filtered_sign(a * L * L + b * L + c, A * L * L + B * L + C, exact.LINE_END_DEPTH)
    rational = None
    for k in range(len(w)):
        if start[k] < 0 and end[k] < 0:
            continue
        if start[k] > 0 or end[k] > 0:
            return Decision.UNSAFE, k
        rational = rational or (exact.fraction_pqr(e.coefficients), exact.to_fractions(d), Fraction(L))
        (P, q, rf), df, Lf = rational
        a_, b_, c_ = exact.line_coefficients(P, q, rf, exact.to_fractions(w[k]), df)
        if c_ > 0 or a_ * Lf * Lf + b_ * Lf + c_ > 0:
            return Decision.UNSAFE, k
    return Decision.SAFE, None


def _arc_certainly_safe(e: Ellipse, g: ArcGeometry) -> np.ndarray:
    """Per vertex of a one-piece arc: the 12 x Bernstein coefficients of its quartic, evaluated in floats
    with the a-priori bound of ``exact.arc_quartic_magnitude``, all certainly < 0 (then the exact
    subdivision would say "safe" at its first step).  False decides nothing."""
    if g.pieces != 1:
        return np.zeros(len(g.vertices), dtype=bool)
    p11, p12, p22, q1, q2, r = e.coefficients
    P, q, ctr, U = ((p11, p12), (None, p22)), (q1, q2), (float(g.centre[0]), float(g.centre[1])), g.half_tan
    values, scales = [], []
    for w in g.vertices.tolist():      # Python floats: the same roundings as numpy's, without its per-call cost
        form = exact.arc_quadratic_form(P, q, r, ctr, (w[0] - ctr[0], w[1] - ctr[1]), g.sense)
        values.append(exact.bernstein12(exact.arc_quartic(form), U))
        scales.append(exact.bernstein12(exact.arc_quartic_magnitude(P, q, r, ctr, w), U))
    signs = exact.filtered_sign(np.array(values), np.array(scales), exact.ARC_BERNSTEIN_DEPTH)
    return (signs < 0).all(axis=1)


def _arc_decision(e: Ellipse, g: ArcGeometry) -> tuple[Decision, int | None]:
    certain = _arc_certainly_safe(e, g)
    if certain.all():
        return Decision.SAFE, None
    P, q, r = exact.fraction_pqr(e.coefficients)
    ctr = exact.to_fractions(g.centre)
    U = Fraction(g.half_tan)
    cs, sn = (1 - U * U) / (1 + U * U), 2 * U / (1 + U * U)
    sigma = g.sense
    for k, w in enumerate(g.vertices):
        if certain[k]:
            continue
        dx, dy = Fraction(float(w[0])) - ctr[0], Fraction(float(w[1])) - ctr[1]
        for _ in range(g.pieces):
            form = exact.arc_quadratic_form(P, q, r, ctr, (dx, dy), sigma)
            if not exact.polynomial_nonpositive(exact.arc_quartic(form), U):
                return Decision.UNSAFE, k
            dx, dy = cs * dx - sigma * sn * dy, sigma * sn * dx + cs * dy
    return Decision.SAFE, None


def _points_along(g: Geometry, samples: int) -> np.ndarray:
    """Vertex positions along the checked motion, shape (vertices, samples, 2) (floats, diagnostics)."""
    if isinstance(g, LineGeometry):
        s = np.linspace(0.0, g.length, samples)
        return g.vertices[:, None, :] + s[None, :, None] * g.direction[None, None, :]
    psi = np.linspace(0.0, 2 * g.pieces * math.atan(g.half_tan), samples) * g.sense
    rel = g.vertices - g.centre
    c, s_ = np.cos(psi), np.sin(psi)
    return g.centre + np.stack([c[None] * rel[:, :1] - s_[None] * rel[:, 1:], s_[None] * rel[:, :1]
                                + c[None] * rel[:, 1:]], axis=-1)


def _float_profile(e: Ellipse, g: Geometry, samples: int = PROFILE_SAMPLES) -> np.ndarray:
    """f at every vertex along the motion, sampled (for margins and root proposals only)."""
    with np.errstate(all="ignore"):
        return e(_points_along(g, samples).reshape(-1, 2)).reshape(len(g.vertices), samples)


def _decide(e: Ellipse, g: Geometry) -> tuple[Decision, int | None]:
    return _line_decision(e, g) if isinstance(g, LineGeometry) else _arc_decision(e, g)


def decide_geometry(e: Ellipse, geometries: Sequence[Geometry]) -> Check:
    """Check f on already-built geometries (what a certificate records)."""
    return _motion_inside(e, geometries, frozenset())


def _motion_inside(e: Ellipse, geometries: Sequence[Geometry], decided_safe: frozenset[int]) -> Check:
    """Check f; ``decided_safe``: indices of geometries this module has just decided safe (in
    ``safe_duration``, on these very objects), which are not decided a second time."""
    worst = -math.inf
    for i, g in enumerate(geometries):
        decision, k = (Decision.SAFE, None) if i in decided_safe else _decide(e, g)
        worst = max(worst, float(np.nanmax(_float_profile(e, g))))
        if decision != Decision.SAFE:
            return Check("motion_inside", False, -max(worst, 0.0), "f units (-max f, sampled)", True,
                         f"segment {i}, vertex {k}: {decision}")
    return Check("motion_inside", True, -worst, "f units (-max f, sampled)", True, "")


def continuity_check(motions: Sequence[Motion]) -> Check:
    """``motion_continuous``: every segment starts where the previous one ends (within CONTINUITY_M)."""
    gap, where = 0.0, 0
    for i, (a, b) in enumerate(zip(motions[:-1], motions[1:], strict=True), start=1):
        (x, y, theta), sb = a.point_at(a.length), b.start    # the end may lie just past the domain's edge
        here = max(math.hypot(x - sb.x, y - sb.y), abs(math.remainder(theta - sb.theta, 2 * math.pi)))
        if not here <= gap:
            gap, where = here, i
    ok = gap <= CONTINUITY_M
    return Check("motion_continuous", ok, CONTINUITY_M - gap, "m or rad", False,
                 "" if ok else f"segment {where} does not start where segment {where - 1} ends: gap {gap:.3g}")


def check_motion(ellipse: Ellipse, footprint: Footprint, motions: Sequence[Motion] | Motion) -> Verdict:
    """Check f: along every segment every footprint vertex stays at f <= 0, decided exactly.

    ``motions`` is one LineMotion/ArcMotion/TurnMotion or a sequence of them, driven one after the other.  A
    turn on the spot is decided as the rotation of every vertex about the reference point (an arc's check
    with the start position as its centre).

    Examples
    --------
    >>> from rawsafe.core import Ellipse, Footprint, LineMotion, Pose
    >>> e = Ellipse(P=[[1.0, 0.0], [0.0, 1.0]], q=[0.0, 0.0], r=-9.0)
    >>> check_motion(e, Footprint.square(1.0), [LineMotion(Pose(0, 0, 0), 1.0)]).safe
    True
    >>> check_motion(e, Footprint.square(1.0), [LineMotion(Pose(0, 0, 0), 3.0)]).safe
    False
    """
    require_type(ellipse, Ellipse, "ellipse")
    require_type(footprint, Footprint, "footprint")
    motions = _as_motions(motions)
    geoms = [motion_geometry(footprint, m) for m in motions]
    checks = (continuity_check(motions), decide_geometry(ellipse, geoms))
    inputs = {"ellipse": ellipse, "footprint": footprint, "motions": motions, "geometries": geoms}
    return Verdict("motion", checks, inputs)


def _as_motions(motions: Sequence[Motion] | Motion) -> list[Motion]:
    if isinstance(motions, MOTION_TYPES):
        return [motions]
    if not isinstance(motions, (list, tuple)):
        raise InvalidArgument("motions", f"must be a LineMotion, an ArcMotion, a TurnMotion or a list of them, got "
                              f"{type(motions).__name__}")
    if not motions:
        raise InvalidArgument("motions", "needs at least one segment")
    for i, m in enumerate(motions):
        if not isinstance(m, MOTION_TYPES):
            raise InvalidArgument(f"motions[{i}]", f"must be a LineMotion, ArcMotion or TurnMotion, got "
                                                   f"{type(m).__name__}")
    return list(motions)


def safe_duration(ellipse: Ellipse, footprint: Footprint, motions: Sequence[Motion] | Motion, *,
                  t_max: float = 1.0, speed: float = SPEED_M_PER_S) -> tuple[float, Verdict]:
    """Largest certified time T <= t_max (s, driving at ``speed`` m/s, default 1) for which driving ``motions``
    keeps the body in f <= 0, with the verdict (check f on the truncated motions) that certifies it.

    Delta-T tuning of Lemmas 1–2.  A float root proposes the first crossing of f = 0; the motion
    truncated just before it is decided exactly, and when that fails (f pokes above 0 between the
    float samples) an exact bisection finds the certified prefix.  T never exceeds the true first
    crossing, and lies within PREFIX_REL_TOL (relative) of it whenever the crossing is transversal.

    **The returned time, exactly.**  The verdict certifies motions of total length L (m, the sum of the
    recorded doubles).  T is the largest double with T <= t_max and T * speed <= L, both decided on the
    exact rationals (not a rounded product), so driving T seconds at ``speed`` never passes the certified
    length; the length budget given to the search is t_max * speed rounded down.

    ``motions`` is a chain: each segment starts where the previous one ends (within CONTINUITY_M).
    Returns (0.0, a failing verdict) when the body is already outside f <= 0 at the start; every other
    returned time comes with a passing verdict.

    Raises
    ------
    InvalidArgument
        A bad argument, or a chain with a gap (naming the segment).
    """
    require_type(ellipse, Ellipse, "ellipse")
    require_type(footprint, Footprint, "footprint")
    v = as_scalar(speed, "speed", low=0.0, low_open=True, high=MAX_COORDINATE_M)
    t_max = as_scalar(t_max, "t_max", low=0.0, high=MAX_COORDINATE_M)
    chain = _as_motions(motions)
    joined = continuity_check(chain)
    if not joined.passed:
        raise InvalidArgument("motions", f"must be a chain: {joined.detail} (more than {CONTINUITY_M:g} m or rad)")
    budget = _rounded_down(Fraction(t_max) * Fraction(v) / Fraction(SPEED_M_PER_S))   # metres
    _, verdict = _safe_length(ellipse, footprint, chain, budget)
    if not verdict.safe:
        return 0.0, verdict
    certified = sum((Fraction(m.length) for m in verdict.inputs["motions"]), Fraction(0))
    return min(t_max, _rounded_down(certified * Fraction(SPEED_M_PER_S) / Fraction(v))), verdict


def _rounded_down(x: Fraction) -> float:
    """The largest double <= x (x >= 0 and below the double range)."""
    y = float(x)                           # correctly rounded: at most one double above x
    return math.nextafter(y, 0.0) if Fraction(y) > x else y


def _safe_length(ellipse: Ellipse, footprint: Footprint, motions: list[Motion], t_max: float
                 ) -> tuple[float, Verdict]:
    """safe_duration at 1 m/s."""
    kept: list[tuple[Motion, Geometry]] = []
    elapsed = 0.0
    for m in motions:
        budget = t_max - elapsed
        if budget <= 0:
            break
        cand = m.truncated(budget)
        g = motion_geometry(footprint, cand)
        if cand.length > 0 and _decide(ellipse, g)[0] != Decision.SAFE:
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
    checks = (continuity_check(ms), _motion_inside(ellipse, geoms, done))
    return elapsed, Verdict("motion", checks, {"ellipse": ellipse, "footprint": footprint, "motions": ms,
                                               "geometries": geoms})


def _certified_prefix(e: Ellipse, fp: Footprint, m: Motion) -> tuple[Motion, Geometry]:
    """The longest prefix of m certified safe (and its geometry); the zero-length prefix if none.

    The float proposal is certified exactly; it is accepted when f is > 0 (in floats) just PREFIX_REL_TOL
    past it.  Otherwise - f pokes above 0 between the float samples, or the proposal stopped at a tangency -
    prefix decisions being monotone in the length, bisection with exact decisions brackets the first
    crossing: the lower end is certified, the upper one decided unsafe.
    """
    zero = m.truncated(0.0)
    prof = _driven_profile(e, fp, m, PROPOSAL_SAMPLES)
    above = np.flatnonzero((prof > 0).any(axis=0))
    if above.size and above[0] == 0:
        return zero, motion_geometry(fp, zero)
    n = PROPOSAL_SAMPLES - 1
    hi_idx = int(above[0]) if above.size else n
    lo, hi = m.length * (hi_idx - 1) / n, m.length * hi_idx / n
    end_vertices, end_value = _end_vertices(m, fp), _end_value(e, m, fp)
    for _ in range(BISECTION_STEPS):  # float bisection of the first crossing between two samples
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if end_value(mid) > 0 else (mid, hi)
    cand = m.truncated(lo * (1 - ROOT_SHRINK))
    g = motion_geometry(fp, cand)
    if cand.length > 0 and _decide(e, g)[0] == Decision.SAFE:
        with np.errstate(all="ignore"):
            beyond = e(end_vertices(cand.length * (1 + PREFIX_REL_TOL))).max()
        if beyond > 0:             # f > 0 just past the certified length: the proposal found the first crossing
            return cand, g
        best, lo, hi = (cand, g), cand.length, m.length   # it stopped short (a tangency): search above it
    else:
        best, lo, hi = (zero, motion_geometry(fp, zero)), 0.0, cand.length
    while hi - lo > PREFIX_REL_TOL * hi:
        mid = 0.5 * (lo + hi)
        trial = m.truncated(mid)
        g = motion_geometry(fp, trial)
        if _decide(e, g)[0] == Decision.SAFE:
            best, lo = (trial, g), mid
        else:
            hi = mid
    return best


def _driven_profile(e: Ellipse, fp: Footprint, m: Motion, samples: int) -> np.ndarray:
    """f at every vertex at ``samples`` equally spaced lengths of the driven motion (floats, proposals only)."""
    s = np.linspace(0.0, m.length, samples)
    w = fp.at(m.start)
    if isinstance(m, LineMotion):
        pts = w[:, None, :] + s[None, :, None] * m.direction[None, None, :]
    else:
        psi = m.sense * s / m.turning_radius
        rel = w - m.centre
        c, sn = np.cos(psi), np.sin(psi)
        pts = m.centre + np.stack([c[None] * rel[:, :1] - sn[None] * rel[:, 1:], sn[None] * rel[:, :1]
                                   + c[None] * rel[:, 1:]], axis=-1)
    with np.errstate(all="ignore"):
        return e(pts.reshape(-1, 2)).reshape(len(w), samples)


def _end_value(e: Ellipse, m: Motion, fp: Footprint):
    """s -> max f over the body's vertices at the end of ``m.truncated(s)``, the floats of
    ``e(_end_vertices(m, fp)(s)).max()`` (NaN if any is NaN) computed in Python floats, operation for operation:
    the bisection's 60 steps without numpy's per-call cost."""
    p11, p12, p22, q1, q2, r = e.coefficients
    length, th = m.length, m.start.theta
    nan = math.nan

    def f_max(xs, ys) -> float:
        vals = [p11 * x * x + 2 * p12 * x * y + p22 * y * y + q1 * x + q2 * y + r for x, y in zip(xs, ys, strict=True)]
        return nan if any(v != v for v in vals) else max(vals)

    if isinstance(m, LineMotion):
        sv = fp.at(m.start).tolist()
        dx, dy = (float(v) for v in m.direction)

        def line_value(s: float) -> float:
            t = min(length, s)
            return f_max([x + t * dx for x, _ in sv], [y + t * dy for _, y in sv])

        return line_value
    (cx, cy), (rx, ry) = (float(v) for v in m.centre), (float(v) for v in m.start.position - m.centre)
    sense, radius, body = m.sense, m.turning_radius, fp.vertices.tolist()

    def arc_value(s: float) -> float:
        phi = sense * min(length, s) / radius
        cs, sn = math.cos(phi), math.sin(phi)
        x, y, theta = cx + (cs * rx - sn * ry), cy + (sn * rx + cs * ry), th + phi
        c, s_ = math.cos(theta), math.sin(theta)
        return f_max([x + c * a - s_ * b for a, b in body], [y + s_ * a + c * b for a, b in body])

    return arc_value


def _end_vertices(m: Motion, fp: Footprint):
    """s -> the body's vertices (floats, for the bisection) at the end of ``m.truncated(s)``: for an arc the
    arithmetic of ``fp.at(m.truncated(s).end)`` step for step, for a line the start vertices moved by the
    truncated length, without building a motion and a pose per call."""
    length, th, v = m.length, m.start.theta, fp.vertices
    if isinstance(m, LineMotion):
        start_vertices, direction = fp.at(m.start), m.direction
        return lambda s: start_vertices + min(length, s) * direction
    centre = m.centre
    rel = m.start.position - centre
    sense, radius = m.sense, m.turning_radius

    def at(s: float) -> np.ndarray:
        phi = sense * min(length, s) / radius
        cs, sn = math.cos(phi), math.sin(phi)
        p = centre + np.array([cs * rel[0] - sn * rel[1], sn * rel[0] + cs * rel[1]])
        x, y, theta = float(p[0]), float(p[1]), th + phi
        c, s_ = math.cos(theta), math.sin(theta)
        return np.stack([x + c * v[:, 0] - s_ * v[:, 1], y + s_ * v[:, 0] + c * v[:, 1]], axis=1)

    return at
