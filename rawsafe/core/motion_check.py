"""Check f of the trusted monitor: the body stays in {f <= 0} along line and arc motions (Lemmas 1–2),
and the largest certified time ``safe_duration`` (Delta-T tuning).

Along a line f is a quadratic in arc length with positive leading coefficient (its maximum over an
interval sits at an endpoint); along an arc it is a trigonometric polynomial of degree 2, decided by
Bernstein subdivision of the equivalent quartic in tan(psi/2) (proofs/motion_segments.py).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from ..errors import InvalidArgument
from ..tolerances import MAX_ARC_PIECE_RAD, POSE_CONSISTENCY_M, ROOT_SHRINK
from . import exact
from .checks import Check, Verdict
from .ellipse import Ellipse
from .footprint import Footprint
from .motion import ArcMotion, LineMotion, Motion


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


def _line_decision(e: Ellipse, g: LineGeometry) -> tuple[bool, int | None]:
    """f along w_k + s d is convex in s, so it is <= 0 on [0, L] iff c = f(w_k) <= 0 and
    a L^2 + b L + c <= 0.  Both signs filtered for all vertices at once (the same formula on
    absolute values bounds the rounding, rawsafe.core.exact), rationals for a vertex the bound cannot decide."""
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
            return False, k
        rational = rational or (exact.fraction_pqr(e.coefficients), exact.to_fractions(d), Fraction(L))
        (P, q, rf), df, Lf = rational
        a_, b_, c_ = exact.line_coefficients(P, q, rf, exact.to_fractions(w[k]), df)
        if c_ > 0 or a_ * Lf * Lf + b_ * Lf + c_ > 0:
            return False, k
    return True, None


def _arc_certainly_safe(e: Ellipse, g: ArcGeometry) -> np.ndarray:
    """Per vertex of a one-piece arc: the 12 x Bernstein coefficients of its quartic, evaluated in floats
    with the a-priori bound of ``exact.arc_quartic_magnitude``, all certainly < 0 (then the exact
    subdivision would say "safe" at its first step).  False decides nothing."""
    if g.pieces != 1:
        return np.zeros(len(g.vertices), dtype=bool)
    p11, p12, p22, q1, q2, r = e.coefficients
    P, q, ctr, U = ((p11, p12), (None, p22)), (q1, q2), (float(g.centre[0]), float(g.centre[1])), g.half_tan
    w = (g.vertices[:, 0], g.vertices[:, 1])
    form = exact.arc_quadratic_form(P, q, r, ctr, (w[0] - ctr[0], w[1] - ctr[1]), g.sense)
    values = exact.bernstein12(exact.arc_quartic(form), U)
    scales = exact.bernstein12(exact.arc_quartic_magnitude(P, q, r, ctr, w), U)
    safe = np.ones(len(g.vertices), dtype=bool)
    for v, m in zip(values, scales, strict=True):
        safe &= exact.filtered_sign(v, m, exact.ARC_BERNSTEIN_DEPTH) < 0
    return safe


def _arc_decision(e: Ellipse, g: ArcGeometry) -> tuple[str, int | None]:
    certain = _arc_certainly_safe(e, g)
    if certain.all():
        return "safe", None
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
            status = exact.bernstein_max_nonpositive(exact.arc_quartic(form), U)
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


def decide_geometry(e: Ellipse, geometries: Sequence[Geometry]) -> Check:
    """Check f on already-built geometries (what a certificate records)."""
    return _motion_inside(e, geometries, frozenset())


def _motion_inside(e: Ellipse, geometries: Sequence[Geometry], decided_safe: frozenset[int]) -> Check:
    """Check f; ``decided_safe``: indices of geometries this module has just decided "safe" (in
    ``safe_duration``, on these very objects), which are not decided a second time."""
    worst = -math.inf
    for i, g in enumerate(geometries):
        status, k = ("safe", None) if i in decided_safe else _decide(e, g)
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
    >>> from rawsafe.core import Ellipse, Footprint, LineMotion, Pose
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
    checks = (_continuity(ms), _motion_inside(ellipse, geoms, done))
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
