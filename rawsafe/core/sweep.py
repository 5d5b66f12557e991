"""The region a convex body sweeps along a motion, covered by convex polygons with exact rational vertices.

* **Line** w_k + s d, s in [0, L]: the swept region is exactly conv{w_k, w_k + L d} (a convex body
  translated along a segment is its Minkowski sum with the segment).
* **Arc**: the rotation by theta = L / rho about the centre c is covered by consecutive rotations with
  exact rational cos and sin (:func:`arc_rotations`): small-denominator ones of about 5.7 deg, and a last
  one by 2 atan(U) with a rigorous U (``exact.tan_upper``).  During one of them, by phi, a vertex
  moves from p to p' = c + R(phi)(p - c) along an arc that lies in the triangle (p, p', t) with
  t = c + (p + p' - 2 c) / (1 + cos phi), where the tangents at p and p' meet (proofs/swept_region.py);
  the body at any angle is the hull of its vertices, so the piece's swept region lies in
  conv{p_k, p'_k, t_k}.

:func:`polygon_meets_square` decides exactly whether such a polygon and a closed axis-aligned square
meet (separating axes: the square's two and the polygon's edge normals); float filters decide the
clearly separated squares (:func:`clearly_apart`) and the squares the polygon clearly reaches into
(:func:`clearly_meet`) first.  numpy and the standard library only.

A :class:`~rawsafe.core.footprint.Disc` is swept the same way with one point, its centre, in place of the
vertices: the disc about c(t) lies in K + B(rho) whenever c(t) lies in the convex K, so the region it sweeps
is covered by the centre's polygons grown by its radius rho (the hull of one point for a turn on the spot:
the disc itself), and a grown polygon meets a square iff their distance is at most rho
(:func:`polygon_meets_square`, proofs/disc_sweep.py).
"""

from __future__ import annotations

import functools
import math
from fractions import Fraction

import numpy as np

from . import exact
from .footprint import Footprint
from .motion import LineMotion, Motion

#: arc pieces rotate by 2 atan(1 / BASE_K) (about 5.7 deg: the polygons bulge by about R phi^2 / 8, 4 mm
#: for R = 1.7 m), the last one by what is left
BASE_K = 20
SWEEP_PIECE_RAD = 2 * math.atan(1 / BASE_K)
#: an arc of this angle or more sweeps as the whole circle (with a little more than 2 pi)
_FULL_TURN_RAD = 2 * math.pi - 1e-9
_BEYOND_FULL_TURN = 6.3
#: error bound (m) of swept_points_float on the input domain, and the separation (m) along an axis beyond which
#: the float filter calls a square apart from a polygon (far above that bound plus the filter's own rounding)
FLOAT_POINT_ERROR_M = 1e-8
SEPARATION_M = 1e-7

Point = tuple[Fraction, Fraction]
#: a square's corners as offsets in units of its side (x0 + h * 1 and y0 + h * 0 are the floats x0 + h, y0)
_UNIT_SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])


def swept_polygons(footprint: Footprint, motion: Motion) -> list[list[Point]]:
    """Convex polygons (counter-clockwise, exact rational vertices) whose union, grown by
    ``footprint.core_radius``, covers the region the body sweeps along ``motion``."""
    w = [(Fraction(float(x)), Fraction(float(y))) for x, y in motion.start.to_world(footprint.core_points)]
    if isinstance(motion, LineMotion):
        L = Fraction(motion.length)
        dx, dy = (Fraction(float(v)) for v in motion.direction)
        return [convex_hull(w + [(x + L * dx, y + L * dy) for x, y in w])]
    if motion.length == 0:
        return [convex_hull(w)]
    sigma = motion.sense
    cx, cy = (Fraction(float(v)) for v in motion.centre)
    if all(p == (cx, cy) for p in w):           # a disc turning about its centre: the rotation moves nothing
        return [w[:1]]
    out = []
    for cos, sin in arc_rotations(motion.length, motion.turning_radius):
        nxt = [(cx + cos * (x - cx) - sigma * sin * (y - cy), cy + sigma * sin * (x - cx) + cos * (y - cy))
               for x, y in w]
        tangents = [tangent_point((cx, cy), a, b, cos) for a, b in zip(w, nxt, strict=True)]
        out.append(convex_hull(w + nxt + tangents))
        w = nxt
    return out


def swept_points_float(footprint: Footprint, motion: Motion) -> list[np.ndarray]:
    """The points whose hulls are the polygons of :func:`swept_polygons`, piece by piece, in floats: each
    within FLOAT_POINT_ERROR_M of its exact counterpart on the input domain (a rounded rotation per piece
    adds at most 8 u |p - c| + ulps; at most 71 pieces of coordinates <= 3e4 m give < 1e-8 m)."""
    w = motion.start.to_world(footprint.core_points)
    if isinstance(motion, LineMotion):
        return [np.vstack([w, w + motion.length * motion.direction])]
    if motion.length == 0:
        return [w]
    (cx, cy), sigma, out = (float(v) for v in motion.centre), motion.sense, []
    if (w == (cx, cy)).all():                   # as in swept_polygons: one piece, the point itself
        return [w[:1]]
    w = w.tolist()                      # Python floats: numpy's roundings, one by one, without its per-call cost
    for cos_f, sin_f in ((float(a), float(b)) for a, b in arc_rotations(motion.length, motion.turning_radius)):
        s_f = sigma * sin_f
        nxt = [(cx + (cos_f * (x - cx) - s_f * (y - cy)), cy + (s_f * (x - cx) + cos_f * (y - cy))) for x, y in w]
        tangents = [(cx + (x + u - 2 * cx) / (1 + cos_f), cy + (y + v - 2 * cy) / (1 + cos_f))
                    for (x, y), (u, v) in zip(w, nxt, strict=True)]
        out.append(np.array(w + nxt + tangents))
        w = nxt
    return out


@functools.lru_cache(maxsize=4096)
def arc_rotations(length: float, radius: float) -> tuple[tuple[Fraction, Fraction], ...]:
    """(cos, sin) of consecutive rotations, exact rationals, that together cover the rotation by theta =
    length / radius (a full turn or more: a little over 2 pi).

    n rotations by phi0 = 2 atan(1/K) (cos = (K^2 - 1)/(K^2 + 1), sin = 2K/(K^2 + 1): small denominators)
    with n phi0 <= theta, then one by 2 atan(U) with U >= tan(theta/2 - n atan_lo), atan_lo = 1/K - 1/(3K^3)
    <= atan(1/K) (alternating series): n phi0 + 2 atan(U) >= n phi0 + theta - 2 n atan_lo >= theta.  n is
    the largest with n phi0_hi <= theta, phi0_hi = 2 (1/K - 1/(3K^3) + 1/(5K^5)) >= phi0.
    """
    theta = Fraction(length) / Fraction(radius) if length / radius < _FULL_TURN_RAD else Fraction(_BEYOND_FULL_TURN)
    n = math.floor(theta / _TWO_ATAN_HI)
    a, b = exact.tan_upper(theta / 2 - n * _ATAN_LO).as_integer_ratio()      # U = a / b, b a power of 2
    return (_BASE_ROTATION,) * n + ((Fraction(b * b - a * a, b * b + a * a), Fraction(2 * a * b, b * b + a * a)),)


_ATAN_LO = Fraction(1, BASE_K) - Fraction(1, BASE_K) ** 3 / 3
_TWO_ATAN_HI = 2 * (_ATAN_LO + Fraction(1, BASE_K) ** 5 / 5)
_BASE_ROTATION = (Fraction(BASE_K**2 - 1, BASE_K**2 + 1), Fraction(2 * BASE_K, BASE_K**2 + 1))


def tangent_point(centre, p, q, cos):
    """Where the tangents at p and at q = the rotation of p by phi about ``centre`` (cos = cos phi, phi in
    (0, pi)) meet: centre + (p + q - 2 centre) / (1 + cos phi)."""
    return (centre[0] + (p[0] + q[0] - 2 * centre[0]) / (1 + cos),
            centre[1] + (p[1] + q[1] - 2 * centre[1]) / (1 + cos))


def convex_hull(points: list[Point]) -> list[Point]:
    """Exact convex hull (Andrew's monotone chain), counter-clockwise, collinear points dropped."""
    pts = sorted(set(points))
    if len(pts) < 3:
        return pts

    def chain(seq: list[Point]) -> list[Point]:
        out: list[Point] = []
        for p in seq:
            while len(out) >= 2 and _cross(out[-2], out[-1], p) <= 0:
                out.pop()
            out.append(p)
        return out

    lower, upper = chain(pts), chain(pts[::-1])
    return lower[:-1] + upper[:-1]


def _cross(o: Point, a: Point, b: Point) -> Fraction:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def polygon_meets_square(polygon: list[Point], x0: Fraction, y0: Fraction, h: Fraction,
                         radius: Fraction = Fraction(0)) -> bool:
    """Does the convex polygon (counter-clockwise; one or two points too) grown by ``radius`` meet the closed
    square [x0, x0 + h] x [y0, y0 + h]?  Exact: without growth they are disjoint iff some axis separates them
    strictly (the square's two axes or an edge normal of the polygon); touching counts as meeting.  Grown,
    they meet iff the squared distance between the polygon and the square is at most radius^2
    (:func:`squared_distance_to_square`)."""
    xs, ys = [p[0] for p in polygon], [p[1] for p in polygon]
    if max(xs) < x0 - radius or min(xs) > x0 + h + radius or max(ys) < y0 - radius or min(ys) > y0 + h + radius:
        return False
    corners = ((x0, y0), (x0 + h, y0), (x0, y0 + h), (x0 + h, y0 + h))
    n = len(polygon)
    apart = False
    for i in range(n if n >= 2 else 0):
        a, b = polygon[i], polygon[(i + 1) % n]
        if all(_cross(a, b, c) < 0 for c in corners):   # every corner strictly right of a CCW edge: outside
            apart = True
            break
    apart = apart or max(xs) < x0 or min(xs) > x0 + h or max(ys) < y0 or min(ys) > y0 + h
    if not apart:
        return True
    return radius > 0 and squared_distance_to_square(polygon, x0, y0, h) <= radius * radius


def squared_distance_to_square(polygon: list[Point], x0: Fraction, y0: Fraction, h: Fraction) -> Fraction:
    """The squared distance between a convex polygon (its vertices; one or two points too) and the closed
    square [x0, x0 + h] x [y0, y0 + h] that it does not meet, exactly.  Two disjoint convex polygons are
    closest at a vertex of one and a point of the other (between two edges, the squared distance is a convex
    quadratic on [0, 1]^2 whose minimum lies on the boundary -- one end of an edge -- unless the edges cross):
    so it is the least of each vertex's distance to the square and each corner's distance to each edge."""
    x1, y1 = x0 + h, y0 + h
    best = min(max(x0 - x, Fraction(0), x - x1) ** 2 + max(y0 - y, Fraction(0), y - y1) ** 2 for x, y in polygon)
    n = len(polygon)
    for i in range(n if n >= 2 else 0):
        a, b = polygon[i], polygon[(i + 1) % n]
        for c in ((x0, y0), (x1, y0), (x0, y1), (x1, y1)):
            best = min(best, squared_distance_to_segment(c, a, b))
    return best


def squared_distance_to_segment(c: Point, a: Point, b: Point) -> Fraction:
    """|c - p|^2 for the point p of the segment [a, b] nearest to c, exactly: p = a + t (b - a) with
    t = (c - a).(b - a) / |b - a|^2 clamped to [0, 1] (proofs/disc_sweep.py)."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    dd = dx * dx + dy * dy
    t = Fraction(0) if dd == 0 else min(max(((c[0] - a[0]) * dx + (c[1] - a[1]) * dy) / dd, Fraction(0)), Fraction(1))
    ex, ey = a[0] + t * dx - c[0], a[1] + t * dy - c[1]
    return ex * ex + ey * ey


def clearly_apart(points_float: np.ndarray, lower_left: np.ndarray, h: float, radius: float = 0.0) -> np.ndarray:
    """Float filter over many squares (k, 2) lower-left corners: True where an axis separates the square
    from the hull of the (float) points by more than radius + SEPARATION_M; False decides nothing.  The exact
    polygon lies within FLOAT_POINT_ERROR_M of that hull, so True holds for it grown by ``radius`` too.  The
    axes: the square's two, the hull's edge normals and, for a grown body, the directions from every hull
    point to every corner (a gap along any unit direction bounds the distance; a rounded direction's norm
    is within 1e-15 of 1, far inside SEPARATION_M)."""
    p, dist = _corner_distances(points_float, lower_left, h)
    lo, hi = p.min(axis=0), p.max(axis=0)
    sq_lo, sq_hi = lower_left, lower_left + h
    gap = SEPARATION_M + radius
    apart = ((sq_lo > hi + gap) | (sq_hi < lo - gap)).any(axis=1)
    apart |= (dist < -gap).all(axis=2).any(axis=1)
    if radius > 0 and len(lower_left):          # a grown body: also the axes from each hull point to each corner
        corners = lower_left[:, None, :] + h * _UNIT_SQUARE[None]                      # (k, 4, 2)
        d = (corners[:, None, :, :] - p[None, :, None, :]).reshape(len(lower_left), -1, 2)
        norm = np.hypot(d[..., 0], d[..., 1])
        u = d / np.where(norm > 0, norm, 1.0)[..., None]
        low = np.einsum("kad,kcd->kac", u, corners).min(axis=2)                        # the square along u
        high = np.einsum("kad,pd->kap", u, p).max(axis=2)                               # the hull along u
        apart |= ((low - high > gap) & (norm > 0)).any(axis=1)
    return apart


def clearly_meet(points_float: np.ndarray, lower_left: np.ndarray, h: float, radius: float = 0.0) -> np.ndarray:
    """Float filter over squares (k, 2) lower-left corners: True where the exact polygon (the hull of the
    points' exact counterparts) grown by ``radius`` certainly meets the square; False decides nothing.

    * a float point lies more than SEPARATION_M inside the square on every side: its exact counterpart,
      within FLOAT_POINT_ERROR_M, is a point of the polygon inside the square;
    * a corner c of the square lies more than SEPARATION_M (= delta) to the left of every edge of the closed
      counter-clockwise polygon through the float hull's vertices: every point of the disc B(c, delta) is then
      strictly left of every edge, so the polygon winds around it (each edge turns the bearing from it forward
      by less than pi) and it lies in the hull H of the float points, whether or not rounding left that
      polygon exactly convex.  Every point of H is a convex combination of float points, within
      FLOAT_POINT_ERROR_M (= eps < delta) of the same combination of the exact points, a point of the exact
      polygon K.  Were c outside K, some unit n would have n.y <= n.c on K; yet c + delta n is in H, so within
      eps of a y in K with n.y >= n.c + delta - eps > n.c;
    * grown (radius > 0): a float point lies less than radius - SEPARATION_M from the square: its exact
      counterpart, within eps, lies closer than radius.

    Either way the exact test would answer "meets", so the filter changes no decision, only its cost; and a
    "meets" can only refuse a motion, never certify one."""
    sq_lo = np.asarray(lower_left, dtype=float).reshape(-1, 2)
    inside = ((points_float[None, :, :] > sq_lo[:, None, :] + SEPARATION_M)
              & (points_float[None, :, :] < sq_lo[:, None, :] + h - SEPARATION_M)).all(axis=2).any(axis=1)
    if radius > 0:
        out = np.maximum(np.maximum(sq_lo[:, None, :] - points_float[None, :, :],
                                    points_float[None, :, :] - (sq_lo[:, None, :] + h)), 0.0)
        inside |= (np.hypot(out[..., 0], out[..., 1]) < radius - SEPARATION_M).any(axis=1)
    p, dist = _corner_distances(points_float, sq_lo, h)
    if len(p) < 3:                      # no polygon to be inside of
        return inside
    return inside | (dist > SEPARATION_M).all(axis=1).any(axis=1)


def _corner_distances(points_float: np.ndarray, lower_left: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """The float points' hull vertices (counter-clockwise) and the signed distances (k, edges, 4), positive to
    the left, of every square's corners from the lines of the hull's edges of nonzero length."""
    from .geometry import convex_hull_indices

    p = points_float[convex_hull_indices(points_float)]
    a, b = p, np.roll(p, -1, axis=0)
    edge = b - a
    norm = np.hypot(edge[:, 0], edge[:, 1])
    ok = norm > 0
    a, edge, norm = a[ok], edge[ok], norm[ok]
    corners = lower_left[:, None, :] + h * _UNIT_SQUARE[None]               # (k, 4, 2): x0 + h, y0 + 0, ...
    rel = corners[:, None, :, :] - a[None, :, None, :]                      # (k, edges, 4, 2)
    return p, (edge[None, :, None, 0] * rel[..., 1] - edge[None, :, None, 1] * rel[..., 0]) / norm[None, :, None]
