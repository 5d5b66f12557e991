"""An exact oracle for the monitor's checks, written apart from ``rawsafe.core.exact``.

It shares no arithmetic with the monitor: points and matrices in plain ``fractions.Fraction``
(its own formulas), the level-set gap through the inverse matrix, lines by their endpoints (f is a
convex quadratic along a line), and arcs by exact root isolation (sympy ``Poly.intervals``) of
(1 + u^2)^2 f in u = tan(psi / 2) on quarter turns, which rotate exactly; the last, partial quarter
turn ends at tan of an irrational angle, bracketed in 60-digit interval arithmetic (mpmath ``iv``).
A decision is ``True`` (the condition holds), ``False`` (it fails), or ``None`` only when a crossing
lies within the bracket's width (1e-55) of the end of an arc.

For the swept-region check it is a falsifier: its own kinematics, sampled and refined, measure how deep
a body vertex gets into a cell; depth > 0 proves the body meets it.

What it decides is the driven motion: an arc of the exact angle L / rho about the recorded centre, not
the monitor's (covering) checked arc.  Everything is decided on the doubles the monitor recorded.
"""

from __future__ import annotations

import math
from fractions import Fraction

import mpmath
import numpy as np
import sympy as sp

_u = sp.Symbol("u")
#: root isolation width and the digits of the interval arithmetic
_ISOLATION = sp.Rational(1, 10**40)
_DIGITS = 60


def fr(x) -> Fraction:
    return Fraction(float(x))


def coefficients(ellipse) -> tuple[Fraction, ...]:
    """(p11, p12, p22, q1, q2, r) of a rawsafe Ellipse, exactly."""
    P, q = ellipse.P, ellipse.q
    return fr(P[0, 0]), fr(P[0, 1]), fr(P[1, 1]), fr(q[0]), fr(q[1]), fr(ellipse.r)


def f(c: tuple[Fraction, ...], x: Fraction, y: Fraction) -> Fraction:
    """x^T P x + q^T x + r, evaluated as (P x) . x + q . x + r."""
    p11, p12, p22, q1, q2, r = c
    px, py = p11 * x + p12 * y, p12 * x + p22 * y
    return px * x + py * y + q1 * x + q2 * y + r


# ---------------------------------------------------------------------------- point and matrix conditions
def below(c, points, level) -> list[bool]:
    """For each point: f <= level."""
    return [f(c, fr(x), fr(y)) <= level for x, y in np.asarray(points, dtype=float).reshape(-1, 2)]


def above(c, points, level) -> list[bool]:
    return [f(c, fr(x), fr(y)) >= level for x, y in np.asarray(points, dtype=float).reshape(-1, 2)]


def well_formed(c) -> bool:
    """P > 0 and P - I >= 0 (Sylvester's criterion on P - I: both diagonal entries and the determinant)."""
    p11, p12, p22 = c[:3]
    return p11 - 1 >= 0 and p22 - 1 >= 0 and (p11 - 1) * (p22 - 1) - p12 * p12 >= 0 and p11 * p22 > p12 * p12


def gap_holds(c) -> bool:
    """Lambda = f(centre) <= -1, the centre -P^-1 q / 2 computed with the inverse matrix."""
    p11, p12, p22, q1, q2, r = c
    det = p11 * p22 - p12 * p12
    cx = -(p22 * q1 - p12 * q2) / (2 * det)
    cy = -(-p12 * q1 + p11 * q2) / (2 * det)
    return f(c, cx, cy) <= -1


def step_truth(ellipse, vertices, obstacles) -> dict[str, bool]:
    c = coefficients(ellipse)
    return {"ellipse_well_formed": well_formed(c), "footprint_in_level_-1": all(below(c, vertices, -1)),
            "footprint_in_level_0": all(below(c, vertices, 0)), "obstacles_outside": all(above(c, obstacles, 1)),
            "level_set_gap": gap_holds(c)}


def transition_truth(ellipse, next_ellipse, vertices) -> dict[str, bool]:
    return {"next_footprint_in_current": all(below(coefficients(ellipse), vertices, 0)),
            "next_footprint_in_next": all(below(coefficients(next_ellipse), vertices, 0))}


# ---------------------------------------------------------------------------- motions
def line_inside(c, vertices, direction, length) -> bool:
    """f <= 0 at every vertex along w + s d, s in [0, length]: f is convex in s, so at both ends."""
    dx, dy, L = fr(direction[0]), fr(direction[1]), fr(length)
    return all(f(c, fr(x), fr(y)) <= 0 and f(c, fr(x) + L * dx, fr(y) + L * dy) <= 0
               for x, y in np.asarray(vertices, dtype=float))


def _nonpositive_on(quartic: sp.Poly, upper: sp.Rational) -> bool:
    """quartic <= 0 on [0, upper], by isolating its real roots there and sampling every gap between them."""
    if quartic.is_zero:
        return True
    points = {sp.Integer(0), upper}
    roots = sorted(quartic.intervals(eps=_ISOLATION, inf=0, sup=upper))
    edges = [sp.Integer(0)] + [x for (a, b), _ in roots for x in (a, b)] + [upper]
    for a, b in zip(edges[::2], edges[1::2], strict=False):
        if a < b:
            points.add((a + b) / 2)
    return all(quartic.eval(x) <= 0 for x in points)


def _arc_quartic(c, centre, w, sense):
    """(1 + u^2)^2 f along the rotation of w about centre by sense * psi, u = tan(psi / 2), as a Poly."""
    u = _u
    cx, cy = (sp.Rational(v.numerator, v.denominator) for v in centre)
    dx, dy = (sp.Rational(v.numerator, v.denominator) for v in w)
    dx, dy = dx - cx, dy - cy
    cos, sin = (1 - u**2), 2 * u * sense      # times (1 + u^2)
    x = cx * (1 + u**2) + cos * dx - sin * dy
    y = cy * (1 + u**2) + sin * dx + cos * dy
    p11, p12, p22, q1, q2, r = (sp.Rational(v.numerator, v.denominator) for v in c)
    k = 1 + u**2
    return sp.Poly(sp.expand(p11 * x * x + 2 * p12 * x * y + p22 * y * y + (q1 * x + q2 * y) * k + r * k * k), u)


def _exact_endpoint(x) -> sp.Rational:
    """The exact binary value of an interval endpoint (sign, mantissa, exponent), not a decimal rounding of
    it: rounded to 15 digits the lower end of tan could lie beyond the driven arc's end."""
    sign, man, exp, _ = x._mpi_[0]
    value = sp.Integer(man) * sp.Integer(2) ** exp
    return -value if sign else value


def arc_inside(c, vertices, centre, sense, angle: Fraction) -> bool | None:
    """f <= 0 at every vertex rotated about ``centre`` by sense * psi, psi in [0, angle] (exact rational)."""
    mpmath.iv.dps = _DIGITS
    quarter = mpmath.iv.pi / 2
    centre = [Fraction(float(v)) for v in centre]
    undecided = False
    total = mpmath.iv.mpf(angle.numerator) / angle.denominator
    if total.a >= (4 * quarter).b:      # a full turn or more visits every rotation: the whole circle
        total = 4 * quarter.b + mpmath.iv.mpf(1)   # four quarter turns, then a piece the loop ignores
    for x, y in np.asarray(vertices, dtype=float):
        w = [Fraction(float(x)), Fraction(float(y))]
        left, quarters = total, 0
        while True:
            if quarters == 4:
                break
            if left.a >= quarter.b:          # a whole quarter turn: u in [0, 1], then rotate exactly by 90 deg
                if not _nonpositive_on(_arc_quartic(c, centre, w, sense), sp.Integer(1)):
                    return False
                d = (w[0] - centre[0], w[1] - centre[1])
                w = [centre[0] - sense * d[1], centre[1] + sense * d[0]]
                left, quarters = left - quarter, quarters + 1
                continue
            t = mpmath.iv.tan(left / 2) if left.b > 0 else mpmath.iv.mpf(0)
            lo = _exact_endpoint(t.a) if t.a > 0 else sp.Integer(0)
            hi = _exact_endpoint(t.b) if t.b > 0 else sp.Integer(0)
            quartic = _arc_quartic(c, centre, w, sense)
            if not _nonpositive_on(quartic, lo):
                return False
            if not _nonpositive_on(quartic, hi):
                undecided = True
            break
    return None if undecided else True


def motion_truth(ellipse, footprint, motion) -> bool | None:
    """f <= 0 along the driven ``motion`` (a rawsafe LineMotion, ArcMotion or TurnMotion) at every body vertex."""
    c = coefficients(ellipse)
    vertices = footprint.at(motion.start)
    if hasattr(motion, "turn"):           # a turn on the spot: a rotation about the start position
        return arc_inside(c, vertices, motion.start.position, motion.turn, Fraction(float(motion.angle)))
    if hasattr(motion, "steer"):
        angle = Fraction(float(motion.length)) / Fraction(float(motion.turning_radius))
        return arc_inside(c, vertices, motion.centre, motion.sense, angle)
    return line_inside(c, vertices, motion.direction, motion.length)


def covers(geometry, length: float, radius: float) -> bool:
    """Do the monitor's ``pieces`` rotations by 2 atan(half_tan) cover the rotation by length / radius?
    (half_tan >= tan(theta / (2 pieces)), in 60-digit interval arithmetic; a full turn always covers.)"""
    mpmath.iv.dps = _DIGITS
    theta = mpmath.iv.mpf(length) / mpmath.iv.mpf(radius)
    if geometry.pieces == 4 and geometry.half_tan == 1.0:
        return True                   # four exact quarter turns: the whole circle
    return bool(mpmath.iv.mpf(geometry.half_tan) >= mpmath.iv.tan(theta / (2 * geometry.pieces)).b)


# ------------------------------------------------------------------ swept body against a cell (falsifier)
def _body_at(local: np.ndarray, motion, s: float) -> np.ndarray:
    """The body's vertices (k, 2) after driving ``s`` metres of ``motion``, from its recorded fields
    (start pose, gear, steer, radius) -- this module's own kinematics, not the motion's ``pose_at``."""
    x0, y0, th0 = motion.start.x, motion.start.y, motion.start.theta
    if hasattr(motion, "turn"):           # a turn on the spot by s rad
        x, y, th = x0, y0, th0 + motion.turn * s
    elif hasattr(motion, "steer"):
        rho = motion.turning_radius
        cx, cy = x0 - motion.steer * rho * np.sin(th0), y0 + motion.steer * rho * np.cos(th0)
        phi = motion.gear * motion.steer * s / rho
        x = cx + np.cos(phi) * (x0 - cx) - np.sin(phi) * (y0 - cy)
        y = cy + np.sin(phi) * (x0 - cx) + np.cos(phi) * (y0 - cy)
        th = th0 + phi
    else:
        x, y, th = x0 + motion.gear * s * np.cos(th0), y0 + motion.gear * s * np.sin(th0), th0
    rot = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    return local @ rot.T + np.array([x, y])


def deepest_in_cell(footprint, motion, lower_left, size: float, samples: int = 3000) -> float:
    """How deep (m) the body gets inside the square cell [lower_left, lower_left + size]^2 while driving
    ``motion``: for a polygon the largest distance of a vertex inside the cell's boundary, for a disc its
    radius less its centre's distance to the cell (negative: outside); max over sampled s, refined by
    golden-section search about the best sample.  A lower bound of the true depth, so depth > 0 proves the
    body meets the cell -- a falsifier, it never proves a motion clear."""
    lo = np.asarray(lower_left, float)
    radius = getattr(footprint, "radius", None)
    local = np.zeros((1, 2)) if radius is not None else footprint.vertices

    def depth(s: float) -> np.ndarray:
        v = _body_at(local, motion, s)
        if radius is not None:
            out = np.maximum(np.maximum(lo - v, v - lo - size), 0.0)
            inside = np.minimum(np.minimum(v - lo, lo + size - v)[:, 0], np.minimum(v - lo, lo + size - v)[:, 1])
            return radius - np.hypot(out[:, 0], out[:, 1]) + np.maximum(inside, 0.0)
        return np.minimum(np.minimum(v - lo, lo + size - v)[:, 0], np.minimum(v - lo, lo + size - v)[:, 1])

    grid = np.linspace(0.0, motion.length, samples + 1)
    table = np.array([depth(s) for s in grid])                         # (samples + 1, k)
    best = float(table.max())
    step = motion.length / samples
    for vertex in range(table.shape[1]):
        k = int(np.argmax(table[:, vertex]))
        a, b = max(0.0, grid[k] - step), min(motion.length, grid[k] + step)
        golden = (math.sqrt(5) - 1) / 2
        for _ in range(60):
            c, d = b - golden * (b - a), a + golden * (b - a)
            if depth(c)[vertex] >= depth(d)[vertex]:
                b = d
            else:
                a = c
        best = max(best, float(depth(0.5 * (a + b))[vertex]))
    return best
