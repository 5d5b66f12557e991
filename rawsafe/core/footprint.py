"""Poses in SE(2) and convex robot footprints (the paper's body corners Xi(C))."""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from ..errors import InvalidArgument
from ..tolerances import MAX_COORDINATE_M
from .geometry import convex_contains, convex_hull_indices
from .validate import as_points, as_scalar, describe

#: Most vertices a footprint may have (Footprint.circle's sides included)
MAX_VERTICES = 4096
#: The smallest Disc (m): its containing 16-gon's vertices stay distinct doubles far above it
MIN_DISC_RADIUS_M = 1e-6


@dataclass(frozen=True)
class Pose:
    """Configuration C = (x, y, theta): position in metres, heading in radians from +x."""

    x: float
    y: float
    theta: float

    def __post_init__(self) -> None:
        for name in ("x", "y"):
            object.__setattr__(self, name, as_scalar(getattr(self, name), f"pose.{name}",
                                                     low=-MAX_COORDINATE_M, high=MAX_COORDINATE_M))
        object.__setattr__(self, "theta", as_scalar(self.theta, "pose.theta", low=-1e3, high=1e3))

    @property
    def position(self) -> np.ndarray:
        return np.array([self.x, self.y])

    def to_world(self, local: np.ndarray) -> np.ndarray:
        """Map points (n, 2) from this pose's frame to the world frame: p + R(theta) v."""
        c, s = math.cos(self.theta), math.sin(self.theta)
        pts = np.asarray(local, dtype=float).reshape(-1, 2)
        return np.stack([self.x + c * pts[:, 0] - s * pts[:, 1], self.y + s * pts[:, 0] + c * pts[:, 1]], axis=1)

    def to_local(self, world: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`to_world`."""
        c, s = math.cos(self.theta), math.sin(self.theta)
        pts = np.asarray(world, dtype=float).reshape(-1, 2) - self.position
        return np.stack([c * pts[:, 0] + s * pts[:, 1], -s * pts[:, 0] + c * pts[:, 1]], axis=1)

    def gap(self, other: Pose) -> tuple[float, float]:
        """How far apart two poses are: the distance (m) between their positions and their headings' difference
        modulo 2 pi (rad, in [0, pi])."""
        return math.hypot(self.x - other.x, self.y - other.y), abs(math.remainder(self.theta - other.theta,
                                                                                  2 * math.pi))

    def as_tuple(self) -> tuple[float, float, float]:
        return (self.x, self.y, self.theta)


@dataclass(frozen=True)
class Footprint:
    """A strictly convex polygon in the robot's body frame, vertices counter-clockwise.

    Convexity is what makes vertex checks sufficient: f is convex, so its maximum
    over the polygon (the convex hull of the vertices) is attained at a vertex
    (proofs/vertex_sufficiency.py).  The body frame's origin is the robot's
    reference point (the point whose position the pose gives); the paper's SDP
    argument r <= -1 needs that point inside the polygon, see ``contains_origin``.

    Normalised on construction (the region is unchanged): a closed ring's repeated last vertex is
    dropped, and so is every vertex lying strictly between its two neighbours on their segment
    (a rectangle given with its edge midpoints); clockwise input is reversed.

    Raises
    ------
    InvalidArgument
        Fewer than 3 vertices (after normalisation), more than MAX_VERTICES, NaN/inf, duplicates,
        a reflex vertex or a spike (a collinear vertex outside its neighbours' segment), a polygon that
        winds more than once (all decided exactly, in O(n) rational operations).

    Examples
    --------
    >>> Footprint.square(1.0).vertices.tolist()
    [[0.5, 0.5], [-0.5, 0.5], [-0.5, -0.5], [0.5, -0.5]]
    """

    vertices: np.ndarray

    def __post_init__(self) -> None:
        raw = as_points(self.vertices, "footprint", allow_empty=False, unique=False)
        if len(raw) > MAX_VERTICES:
            raise InvalidArgument("footprint", f"has {len(raw)} vertices, more than {MAX_VERTICES}")
        if len(raw) > 3 and (raw[0] == raw[-1]).all():     # a closed ring (shapely's exterior.coords)
            raw = raw[:-1]
        v = np.array(as_points(raw, "footprint"))
        if len(v) < 3:
            raise InvalidArgument("footprint", f"needs at least 3 vertices, got {len(v)}")
        F = [(Fraction(float(a)), Fraction(float(b))) for a, b in v]
        if _signed_area2(F) < 0:
            v, F = v[::-1].copy(), F[::-1]
        keep = _without_collinear(F, v)
        v, F = v[keep], [F[k] for k in keep]
        _require_strictly_convex(F, v)
        v.setflags(write=False)
        object.__setattr__(self, "vertices", v)

    @classmethod
    def square(cls, side: float = 1.0) -> Footprint:
        """The paper's body: a side x side square centred on the reference point (default 1 m)."""
        h = as_scalar(side, "side", low=0.0, low_open=True, high=MAX_COORDINATE_M) / 2
        return cls(np.array([[h, h], [-h, h], [-h, -h], [h, -h]]))

    @classmethod
    def rectangle(cls, length: float, width: float, rear_overhang: float = 0.0) -> Footprint:
        """A length x width rectangle; the reference point sits ``rear_overhang`` ahead of its rear edge."""
        L = as_scalar(length, "length", low=0.0, low_open=True, high=MAX_COORDINATE_M)
        W = as_scalar(width, "width", low=0.0, low_open=True, high=MAX_COORDINATE_M) / 2
        b = as_scalar(rear_overhang, "rear_overhang", low=0.0, high=L)
        return cls(np.array([[L - b, W], [-b, W], [-b, -W], [L - b, -W]]))

    @classmethod
    def circle(cls, radius: float, sides: int = 16) -> Footprint:
        """A regular ``sides``-gon that contains the disc of ``radius`` (m) about the reference point (its
        inradius is ``radius``, its vertices at radius / cos(pi / sides)): certifying the polygon certifies the
        disc.  Nav2's ``robot_radius``."""
        r = as_scalar(radius, "radius", low=0.0, low_open=True, high=MAX_COORDINATE_M)
        if isinstance(sides, bool) or not isinstance(sides, int) or not 3 <= sides <= MAX_VERTICES:
            raise InvalidArgument("sides", f"must be an integer in 3..{MAX_VERTICES}, got {describe(sides)}")
        a = (np.arange(sides) + 0.5) * 2 * math.pi / sides
        return cls(r / math.cos(math.pi / sides) * (1 + 1e-12) * np.stack([np.cos(a), np.sin(a)], axis=1))

    @classmethod
    def from_nav2(cls, footprint: str | None = None, robot_radius: float | None = None) -> Footprint:
        """The body from a Nav2 costmap's parameters: ``footprint`` as Nav2 writes it, the string
        "[[x1, y1], [x2, y2], ...]" (m, either orientation; numbers as C++ streams read them: "0.5", ".5",
        "5.", "+1e-1"), or else ``robot_radius`` (m): a true :class:`Disc`.

        A non-convex footprint (which Nav2 accepts) is replaced by its convex hull -- it contains the body, so
        certifying the hull certifies the body -- with a :class:`NonConvexFootprint` warning that says so.
        The robot's reference point (the body frame's origin, where the pose is) must lie strictly inside.

        Raises
        ------
        InvalidArgument
            Not Nav2's form, fewer than 3 points, or a footprint that does not contain the origin.

        Examples
        --------
        >>> Footprint.from_nav2("[[0.5, 0.3], [0.5, -0.3], [-0.5, -0.3], [-0.5, 0.3]]").vertices.tolist()
        [[-0.5, 0.3], [-0.5, -0.3], [0.5, -0.3], [0.5, 0.3]]
        >>> Footprint.from_nav2("[[.5, .3], [.5, -.3], [-.5, -.3], [-.5, .3]]").circumradius
        0.58309518948453
        """
        if footprint is not None and str(footprint).strip() not in ("", "[]"):
            points = _parse_nav2(str(footprint))
            try:
                body = cls(points)
            except InvalidArgument:
                hull = convex_hull_indices(points)
                if len(hull) < 3:
                    raise
                body = cls(points[hull])
                warnings.warn(NonConvexFootprint(
                    f"the footprint {str(footprint)[:80]} is not convex: rawsafe certifies its convex hull "
                    f"{body.vertices.tolist()}, which contains it"), stacklevel=2)
            if not body.contains_origin():
                raise InvalidArgument("footprint", f"{str(footprint)[:80]} does not contain the robot's reference "
                                                   "point (0, 0), where the pose is: give it in the base frame")
            return body
        if robot_radius is None:
            raise InvalidArgument("robot_radius", "give a Nav2 footprint string or a robot_radius (m)")
        return Disc(robot_radius)

    @property
    def circumradius(self) -> float:
        """Largest distance in metres from the reference point to a vertex (rho_max of Lemma 2)."""
        return float(np.max(np.hypot(self.vertices[:, 0], self.vertices[:, 1])))

    @property
    def inradius(self) -> float:
        """Distance in metres from the reference point to the nearest edge line (the inscribed disc about it)."""
        v, w = self.vertices, np.roll(self.vertices, -1, axis=0)
        e = w - v
        return float(np.min(np.abs(v[:, 0] * e[:, 1] - v[:, 1] * e[:, 0]) / np.hypot(e[:, 0], e[:, 1])))

    @property
    def core_points(self) -> np.ndarray:
        """Body-frame points whose convex hull, grown by ``core_radius``, is the body: a polygon's vertices."""
        return self.vertices

    @property
    def core_radius(self) -> float:
        """How far (m) the body reaches beyond the hull of ``core_points``: 0 for a polygon."""
        return 0.0

    def contains_origin(self) -> bool:
        """True when the reference point lies strictly inside the polygon (decided exactly)."""
        F = [(Fraction(float(a)), Fraction(float(b))) for a, b in self.vertices]
        o = (Fraction(0), Fraction(0))
        return all(_cross(F[i], F[(i + 1) % len(F)], o) > 0 for i in range(len(F)))

    def grown(self, margin: float) -> Footprint:
        """The polygon with every edge moved ``margin`` metres outward (corners mitred): it contains every
        point within ``margin`` of the body."""
        g = as_scalar(margin, "margin", low=0.0, high=MAX_COORDINATE_M)
        v = self.vertices
        e = np.roll(v, -1, axis=0) - v
        normal = np.stack([e[:, 1], -e[:, 0]], axis=1) / np.hypot(e[:, 0], e[:, 1])[:, None]   # outward (CCW)
        # vertex k joins edges k-1 and k: it moves to where both offset lines meet
        n0, n1 = np.roll(normal, 1, axis=0), normal
        out = v + g * (n0 + n1) / (1.0 + np.sum(n0 * n1, axis=1))[:, None]
        return Footprint(out)

    def at(self, pose: Pose) -> np.ndarray:
        """World coordinates (n, 2) of the vertices at ``pose`` (computed in double precision)."""
        return pose.to_world(self.vertices)

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Boolean mask: which body-frame points lie in the closed polygon (float test, for diagnostics)."""
        return convex_contains(self.vertices, points)

@dataclass(frozen=True, init=False, eq=False)
class Disc(Footprint):
    """A round robot: the closed disc of ``radius`` metres about the reference point (Nav2's ``robot_radius``).

    The disc is rotation-invariant, and the sound mode decides it as a disc: the body is {x : |x - c| <= radius}
    (``core_points`` is its centre, ``core_radius`` its radius), so a turn on the spot sweeps the disc itself and
    a line or arc sweeps the centre's path grown by the radius (rawsafe.core.sweep).  Arguments that need
    vertices -- the paper's ellipse checks, the SDP -- use ``vertices``: a 16-gon that contains the disc
    (every edge at least ``radius`` from the centre, checked exactly when it is built), whose vertices lie on
    exact rational directions, so they are the same doubles on every platform.

    Examples
    --------
    >>> d = Disc(0.105)
    >>> d.circumradius, d.core_points.tolist(), d.core_radius
    (0.105, [[0.0, 0.0]], 0.105)
    """

    radius: float

    def __init__(self, radius: float) -> None:
        r = as_scalar(radius, "robot_radius", low=MIN_DISC_RADIUS_M, high=MAX_COORDINATE_M / 2)
        object.__setattr__(self, "radius", r)
        super().__init__(_disc_polygon(r))

    def __repr__(self) -> str:
        return f"Disc(radius={self.radius!r})"

    @property
    def circumradius(self) -> float:
        return self.radius

    @property
    def inradius(self) -> float:
        return self.radius

    @property
    def core_points(self) -> np.ndarray:
        return _ORIGIN

    @property
    def core_radius(self) -> float:
        return self.radius


_ORIGIN = np.zeros((1, 2))
_ORIGIN.setflags(write=False)
#: 16 exact rational points on the unit circle, (1 - t^2, 2 t) / (1 + t^2), near the directions (k + 1/2) pi / 8
_DISC_DIRECTIONS = [((1 - t * t) / (1 + t * t), 2 * t / (1 + t * t))
                    for t in (Fraction(math.tan((k + 0.5) * math.pi / 16)).limit_denominator(10**6) for k in range(16))]
#: the 16-gon's vertices lie this many radii out: above 1 / cos(pi / 16) = 1.01959..., so its edges clear the disc
_DISC_POLYGON_SCALE = Fraction(10196, 10000)


def _disc_polygon(r: float) -> np.ndarray:
    """The vertices of a 16-gon containing the disc of radius r: each correctly rounded from an exact point,
    and each edge's line at distance >= r from the centre, decided exactly (grown until it is)."""
    R, scale = Fraction(r), _DISC_POLYGON_SCALE
    while True:
        v = [(float(R * scale * c), float(R * scale * s)) for c, s in _DISC_DIRECTIONS]
        F = [(Fraction(a), Fraction(b)) for a, b in v]
        if all(((a[0] * b[1] - a[1] * b[0]) ** 2 >= R * R * ((b[0] - a[0]) ** 2 + (b[1] - a[1]) ** 2))
               for a, b in zip(F, F[1:] + F[:1], strict=True)):
            return np.array(v)
        scale *= Fraction(1000001, 1000000)


class NonConvexFootprint(UserWarning):
    """A Nav2 footprint was not convex: its convex hull stands in for it (a larger body, never a smaller one)."""


#: a number as a C++ stream reads a float (Nav2's parseVVF), brackets, commas
_NAV2_TOKEN = re.compile(r"\s*(?:(\[)|(\])|(,)|([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?))")


def _parse_nav2(text: str) -> np.ndarray:
    """Nav2's "[[x, y], ...]" (nav2_costmap_2d parseVVF) as an (n, 2) array; InvalidArgument otherwise."""
    def refuse(why: str) -> InvalidArgument:
        return InvalidArgument("footprint", f"must be Nav2's '[[x, y], ...]' string ({why}), got {text[:60]!r}")

    points: list[list[float]] = []
    depth, row, pos = 0, [], 0
    text = text.strip()
    while pos < len(text):
        m = _NAV2_TOKEN.match(text, pos)
        if m is None:
            raise refuse(f"unexpected {text[pos:pos + 10]!r}")
        pos = m.end()
        if m.group(1):
            depth += 1
            if depth > 2:
                raise refuse("nested more than two levels")
            if depth == 2:
                row = []
        elif m.group(2):
            if depth == 2:
                if len(row) != 2:
                    raise refuse(f"a point with {len(row)} numbers")
                points.append(row)
            depth -= 1
            if depth < 0:
                raise refuse("unbalanced brackets")
        elif m.group(4):
            if depth != 2:
                raise refuse("a number outside a point")
            row.append(float(m.group(4)))
    if depth != 0:
        raise refuse("unbalanced brackets")
    if len(points) < 3:
        raise refuse(f"{len(points)} points; a footprint needs at least 3")
    return np.array(points, dtype=float)


def _without_collinear(F: list, v: np.ndarray) -> list[int]:
    """Indices of the vertices to keep: each vertex strictly between its neighbours on their segment is
    dropped (its removal leaves the polygon's region as it was); a collinear vertex outside that segment
    (a spike) is refused."""
    keep = list(range(len(F)))
    k = 0
    while k < len(keep) and len(keep) > 3:
        a, b, c = (F[keep[(k + d) % len(keep)]] for d in (-1, 0, 1))
        if _cross(a, b, c) != 0:
            k += 1
            continue
        between = (b[0] - a[0]) * (c[0] - b[0]) + (b[1] - a[1]) * (c[1] - b[1]) > 0
        if not between:
            raise InvalidArgument("footprint", f"vertex {keep[k]} {v[keep[k]].tolist()} is a spike: collinear with "
                                               "its neighbours but outside the segment between them")
        del keep[k]
        k = max(k - 1, 0)
    return keep


def _require_strictly_convex(F: list, v: np.ndarray) -> None:
    """Strict convexity in O(n): every turn strictly left, and the edge directions wind exactly once.

    A closed polygon whose every turn is strictly left (in (0, pi)) turns by 2 pi k in all, k the number of
    times its edge direction passes the +x direction; it is a strictly convex simple polygon iff k = 1 (a
    locally convex polygon of turning number one is convex).  Within one half-plane of directions a left
    turn raises the angle, so a pass is exactly a turn from the half [pi, 2 pi) into [0, pi) (decided on
    the exact edge vectors).
    """
    n = len(F)
    edges = [(F[(i + 1) % n][0] - F[i][0], F[(i + 1) % n][1] - F[i][1]) for i in range(n)]
    wraps = 0
    for i in range(n):
        d0, d1 = edges[i - 1], edges[i]
        turn = d0[0] * d1[1] - d0[1] * d1[0]
        if turn <= 0:
            raise InvalidArgument("footprint", f"must be a strictly convex polygon; vertex {i} {v[i].tolist()} is "
                                               "not a strict left turn (collinear, reflex or self-intersecting)")
        wraps += _half(d0) > _half(d1)   # a turn in (0, pi) lowers the angle only from the upper half back
    if wraps != 1:
        raise InvalidArgument("footprint", f"must be a strictly convex polygon; it winds {wraps} times round "
                                           "(self-intersecting)")


def _half(d: tuple) -> int:
    """0 for a direction angle in [0, pi), 1 for [pi, 2 pi)."""
    return 0 if d[1] > 0 or (d[1] == 0 and d[0] > 0) else 1


def _cross(a: tuple, b: tuple, c: tuple) -> Fraction:
    return (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])


def _signed_area2(F: list) -> Fraction:
    return sum((F[i][0] * F[(i + 1) % len(F)][1] - F[(i + 1) % len(F)][0] * F[i][1] for i in range(len(F))),
               Fraction(0))
