"""Shortest Reeds–Shepp paths (Reeds & Shepp 1990) for the paper's car: L = 1 m, turning radius 1 m, 1 m/s.

A path is a word of at most five segments, each a left arc (L), right arc (R) or
straight line (S) with a signed length (negative = reverse gear).  The optimal
path lies in one of the families CSC, CCC, CCCC, CCSC, CCSCC; each family has a
base formula (Reeds & Shepp eqs. 8.1–8.11) in normalised coordinates (start at
the origin heading +x, unit turning radius), and the others follow by three
symmetries: *timeflip* (x, y, phi) -> (-x, y, -phi) negates every length,
*reflect* (x, y, phi) -> (x, -y, -phi) swaps L and R, *backwards*
(x, y, phi) -> (x cos phi + y sin phi, x sin phi - y cos phi, phi) reverses the
word.  Every candidate word is integrated in closed form and kept only if it
ends at the goal (to 1e-9 in normalised units), so a wrong branch can never
produce a path that misses the goal; the shortest kept word is returned.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass

from ..core.footprint import Pose
from ..core.motion import ArcMotion, LineMotion, Motion
from ..core.validate import as_scalar
from ..errors import InvalidArgument

TWO_PI = 2.0 * math.pi
HALF_PI = 0.5 * math.pi
_ENDPOINT_TOL = 1e-9   # a candidate word must end this close to the goal (normalised units)
_HEADING_TOL = 1e-9    # ... and heading (rad)
_LENGTH_TIE = 1e-12    # words shorter by less are ties: the first found is kept
_ZERO_LENGTH = 1e-14   # pieces shorter than this are dropped


def _wrap(a: float) -> float:
    """Angle in (-pi, pi]."""
    v = math.fmod(a, TWO_PI)
    if v <= -math.pi:
        v += TWO_PI
    elif v > math.pi:
        v -= TWO_PI
    return v


def _polar(x: float, y: float) -> tuple[float, float]:
    return math.hypot(x, y), math.atan2(y, x)


Word = list[tuple[str, float]]


# ----------------------------------------------------------------- base formulas
def _lsl(x: float, y: float, phi: float) -> Word | None:  # eq. 8.1
    u, t = _polar(x - math.sin(phi), y - 1.0 + math.cos(phi))
    return [("L", t), ("S", u), ("L", _wrap(phi - t))]


def _lsr(x: float, y: float, phi: float) -> Word | None:  # eq. 8.2
    rho, t1 = _polar(x + math.sin(phi), y - 1.0 - math.cos(phi))
    if rho * rho < 4.0:
        return None
    u = math.sqrt(rho * rho - 4.0)
    t = _wrap(t1 + math.atan2(2.0, u))
    return [("L", t), ("S", u), ("R", _wrap(t - phi))]


def _lrl(x: float, y: float, phi: float) -> Word | None:  # eq. 8.3/8.4 (corrected)
    rho, theta = _polar(x - math.sin(phi), y - 1.0 + math.cos(phi))
    if rho > 4.0:
        return None
    u = -2.0 * math.asin(0.25 * rho)
    t = _wrap(theta + 0.5 * u + math.pi)
    return [("L", t), ("R", u), ("L", _wrap(phi - t + u))]


def _tau_omega(u: float, v: float, xi: float, eta: float, phi: float) -> tuple[float, float]:
    delta = _wrap(u - v)
    A = math.sin(u) - math.sin(delta)
    B = math.cos(u) - math.cos(delta) - 1.0
    t1 = math.atan2(eta * A - xi * B, xi * A + eta * B)
    t2 = 2.0 * (math.cos(delta) - math.cos(v) - math.cos(u)) + 3.0
    tau = _wrap(t1 + math.pi) if t2 < 0 else _wrap(t1)
    return tau, _wrap(tau - u + v - phi)


def _lr_lr_a(x: float, y: float, phi: float) -> Word | None:  # eq. 8.7: L+ R+ L- R-
    xi, eta = x + math.sin(phi), y - 1.0 - math.cos(phi)
    rho = 0.25 * (2.0 + math.hypot(xi, eta))
    if rho > 1.0:
        return None
    u = math.acos(rho)
    t, v = _tau_omega(u, -u, xi, eta, phi)
    return [("L", t), ("R", u), ("L", -u), ("R", v)]


def _lr_lr_b(x: float, y: float, phi: float) -> Word | None:  # eq. 8.8: L+ R- L- R+
    xi, eta = x + math.sin(phi), y - 1.0 - math.cos(phi)
    rho = (20.0 - xi * xi - eta * eta) / 16.0
    if not 0.0 <= rho <= 1.0:
        return None
    u = -math.acos(rho)
    if u < -HALF_PI:
        return None
    t, v = _tau_omega(u, u, xi, eta, phi)
    return [("L", t), ("R", u), ("L", u), ("R", v)]


def _lrsl(x: float, y: float, phi: float) -> Word | None:  # eq. 8.9: L+ R-(pi/2) S- L-
    rho, theta = _polar(x - math.sin(phi), y - 1.0 + math.cos(phi))
    if rho < 2.0:
        return None
    r = math.sqrt(rho * rho - 4.0)
    t = _wrap(theta + math.atan2(r, -2.0))
    return [("L", t), ("R", -HALF_PI), ("S", 2.0 - r), ("L", _wrap(phi - HALF_PI - t))]


def _lrsr(x: float, y: float, phi: float) -> Word | None:  # eq. 8.10: L+ R-(pi/2) S- R-
    rho, theta = _polar(-(y - 1.0 - math.cos(phi)), x + math.sin(phi))
    if rho < 2.0:
        return None
    return [("L", theta), ("R", -HALF_PI), ("S", 2.0 - rho), ("R", _wrap(theta + HALF_PI - phi))]


def _lrslr(x: float, y: float, phi: float) -> Word | None:  # eq. 8.11 (corrected): L+ R-(pi/2) S- L-(pi/2) R+
    xi, eta = x + math.sin(phi), y - 1.0 - math.cos(phi)
    rho, _ = _polar(xi, eta)
    if rho < 2.0:
        return None
    u = 4.0 - math.sqrt(rho * rho - 4.0)
    t = _wrap(math.atan2((4.0 - u) * xi - 2.0 * eta, -2.0 * xi + (u - 4.0) * eta))
    return [("L", t), ("R", -HALF_PI), ("S", u), ("L", -HALF_PI), ("R", _wrap(t - phi))]


_BASE: tuple[Callable[[float, float, float], Word | None], ...] = (
    _lsl, _lsr, _lrl, _lr_lr_a, _lr_lr_b, _lrsl, _lrsr, _lrslr)
_SWAP = {"L": "R", "R": "L", "S": "S"}


def _candidates(x: float, y: float, phi: float) -> Iterator[Word]:
    xb, yb = x * math.cos(phi) + y * math.sin(phi), x * math.sin(phi) - y * math.cos(phi)
    for base in _BASE:
        for backwards, (gx, gy) in ((False, (x, y)), (True, (xb, yb))):
            for flip in (False, True):
                for reflect in (False, True):
                    word = base(-gx if flip else gx, -gy if reflect else gy, -phi if flip != reflect else phi)
                    if word is None:
                        continue
                    word = [(_SWAP[k] if reflect else k, -length if flip else length) for k, length in word]
                    yield word[::-1] if backwards else word


def _integrate(word: Word, x: float = 0.0, y: float = 0.0, th: float = 0.0) -> tuple[float, float, float]:
    """End pose of a word from (x, y, th), unit turning radius."""
    for kind, length in word:
        if kind == "S":
            x, y = x + length * math.cos(th), y + length * math.sin(th)
        elif kind == "L":
            x, y = x + math.sin(th + length) - math.sin(th), y - math.cos(th + length) + math.cos(th)
            th += length
        else:
            x, y = x - math.sin(th - length) + math.sin(th), y + math.cos(th - length) - math.cos(th)
            th -= length
    return x, y, th


@dataclass(frozen=True)
class Segment:
    """One piece of a path: kind "L", "R" or "S"; signed length in metres (negative = reverse)."""

    kind: str
    length: float

    @property
    def gear(self) -> int:
        return 1 if self.length >= 0 else -1


@dataclass(frozen=True)
class ReedsSheppPath:
    """A Reeds–Shepp path from ``start``: segments, total length (m), and poses along it (1 m/s)."""

    start: Pose
    segments: tuple[Segment, ...]
    turning_radius: float = 1.0

    @property
    def length(self) -> float:
        return sum(abs(s.length) for s in self.segments)

    @property
    def word(self) -> str:
        return "".join(f"{s.kind}{'+' if s.gear > 0 else '-'}" for s in self.segments)

    def motions(self) -> list[Motion]:
        """The path as monitor motion segments (lines and arcs with gear), zero-length pieces dropped."""
        out: list[Motion] = []
        pose = self.start
        for seg in self.segments:
            if seg.length == 0:
                continue
            m: Motion
            if seg.kind == "S":
                m = LineMotion(pose, abs(seg.length), seg.gear)
            else:
                m = ArcMotion(pose, abs(seg.length), seg.gear, 1 if seg.kind == "L" else -1, self.turning_radius)
            out.append(m)
            pose = m.end
        return out

    def pose_at(self, s: float) -> Pose:
        """Pose after driving s metres (clamped to [0, length])."""
        s = min(max(s, 0.0), self.length)
        pose = self.start
        for m in self.motions():
            if s <= m.length:
                return m.pose_at(s)
            s -= m.length
            pose = m.end
        return pose

    @property
    def end(self) -> Pose:
        return self.pose_at(self.length)


def shortest_path(start: Pose, goal: Pose, turning_radius: float = 1.0) -> ReedsSheppPath:
    """The time-optimal (shortest) Reeds–Shepp path from ``start`` to ``goal``.

    Examples
    --------
    >>> p = shortest_path(Pose(0, 0, 0), Pose(3, 0, 0))
    >>> p.word, round(p.length, 12)
    ('S+', 3.0)
    """
    rho = as_scalar(turning_radius, "turning_radius", low=0.0, low_open=True, high=1e3)
    dx, dy = goal.x - start.x, goal.y - start.y
    c, s = math.cos(start.theta), math.sin(start.theta)
    x, y, phi = (c * dx + s * dy) / rho, (-s * dx + c * dy) / rho, _wrap(goal.theta - start.theta)
    best: Word | None = None
    best_len = math.inf
    for word in _candidates(x, y, phi):
        length = sum(abs(v) for _, v in word)
        if not length < best_len - _LENGTH_TIE:     # not shorter: its end need not be checked
            continue
        ex, ey, eth = _integrate(word)
        if math.hypot(ex - x, ey - y) > _ENDPOINT_TOL * (1 + math.hypot(x, y)) or abs(_wrap(eth - phi)) > _HEADING_TOL:
            continue
        best, best_len = word, length
    if best is None:
        raise InvalidArgument("goal", f"no Reeds–Shepp word reaches {goal} from {start} (numerical failure)")
    segments = tuple(Segment(k, v * rho) for k, v in _simplify(best))
    return ReedsSheppPath(start, segments, rho)


def _simplify(word: Word) -> Word:
    """Drop zero-length pieces and merge neighbours of the same kind and gear."""
    out: Word = []
    for kind, length in word:
        if abs(length) < _ZERO_LENGTH:
            continue
        if out and out[-1][0] == kind and (out[-1][1] >= 0) == (length >= 0):
            out[-1] = (kind, out[-1][1] + length)
        else:
            out.append((kind, length))
    return out
