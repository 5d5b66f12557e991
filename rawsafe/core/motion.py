"""Motion segments: straight lines and circular arcs, forward or reverse (a Reeds–Shepp car), and turns on the
spot (a differential-drive base).

Kinematics (paper eq. (RSModel)): x' = u cos(theta), y' = u sin(theta), theta' = v,
``|u| = 1`` m/s, so a segment of length L metres takes L seconds.  On an arc of the
reference point's radius rho, theta' = gear * steer / rho: the whole body rotates
rigidly about the turning centre p + steer * rho * (-sin theta, cos theta) by the
signed angle gear * steer * L / rho.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from ..errors import InvalidArgument
from ..tolerances import MAX_COORDINATE_M, MIN_TURNING_RADIUS_M
from .footprint import Pose
from .validate import as_scalar, require_type

SPEED_M_PER_S = 1.0
#: Largest turn on the spot (rad) one motion may record: 64 full turns (any turn of 2 pi or more sweeps the
#: whole disc, and the checks cover it as such)
MAX_TURN_RAD = 128 * math.pi


def _sign(value: int, field: str) -> int:
    if value not in (1, -1) or isinstance(value, bool):
        raise InvalidArgument(field, f"must be +1 or -1, got {value!r}")
    return int(value)


@dataclass(frozen=True)
class LineMotion:
    """Drive straight from ``start`` for ``length`` metres; gear +1 forward, -1 reverse.

    Parameters
    ----------
    start : Pose
        Where the motion begins (world frame: x, y in m, theta in rad).
    length : float
        Distance driven (m, >= 0); ``duration`` is the time at 1 m/s.
    gear : int
        +1 forward (along theta), -1 in reverse.

    Examples
    --------
    >>> LineMotion(start=Pose(0.0, 0.0, 0.0), length=2.0, gear=-1).end.as_tuple()
    (-2.0, 0.0, 0.0)
    """

    start: Pose
    length: float
    gear: int = 1

    def __post_init__(self) -> None:
        require_type(self.start, Pose, "start")
        object.__setattr__(self, "length", as_scalar(self.length, "length", low=0.0, high=MAX_COORDINATE_M))
        object.__setattr__(self, "gear", _sign(self.gear, "gear"))

    @property
    def duration(self) -> float:
        """Seconds at 1 m/s."""
        return self.length / SPEED_M_PER_S

    @property
    def distance(self) -> float:
        """Metres the reference point moves."""
        return self.length

    @property
    def direction(self) -> np.ndarray:
        """Unit velocity direction (world frame) of every body point."""
        return self.gear * np.array([math.cos(self.start.theta), math.sin(self.start.theta)])

    def point_at(self, s: float) -> tuple[float, float, float]:
        """(x, y, theta) after ``s`` metres, as floats (not validated: may lie just past the input domain)."""
        d = self.direction
        return (float(self.start.x + s * d[0]), float(self.start.y + s * d[1]), self.start.theta)

    def pose_at(self, s: float) -> Pose:
        return Pose(*self.point_at(s))

    @property
    def end(self) -> Pose:
        return self.pose_at(self.length)

    def truncated(self, length: float) -> LineMotion:
        return replace(self, length=min(self.length, length))


@dataclass(frozen=True)
class ArcMotion:
    """Drive on a circle of radius ``turning_radius`` (m): steer +1 left, -1 right; gear as above.

    Parameters
    ----------
    start : Pose
        Where the motion begins (world frame).
    length : float
        Arc length driven (m, >= 0); the heading turns by length / turning_radius (rad).
    gear : int
        +1 forward, -1 in reverse.
    steer : int
        +1 turns left (counter-clockwise when driving forward), -1 right.
    turning_radius : float
        Radius of the circle the reference point follows (m).

    Examples
    --------
    >>> m = ArcMotion(start=Pose(0.0, 0.0, 0.0), length=math.pi / 2, gear=1, steer=1, turning_radius=1.0)
    >>> [round(v, 9) for v in m.end.as_tuple()]
    [1.0, 1.0, 1.570796327]
    """

    start: Pose
    length: float
    gear: int = 1
    steer: int = 1
    turning_radius: float = 1.0

    def __post_init__(self) -> None:
        require_type(self.start, Pose, "start")
        object.__setattr__(self, "length", as_scalar(self.length, "length", low=0.0, high=MAX_COORDINATE_M))
        object.__setattr__(self, "gear", _sign(self.gear, "gear"))
        object.__setattr__(self, "steer", _sign(self.steer, "steer"))
        object.__setattr__(self, "turning_radius", as_scalar(self.turning_radius, "turning_radius",
                                                             low=MIN_TURNING_RADIUS_M, high=MAX_COORDINATE_M))

    @property
    def duration(self) -> float:
        return self.length / SPEED_M_PER_S

    @property
    def distance(self) -> float:
        """Metres the reference point moves."""
        return self.length

    @property
    def centre(self) -> np.ndarray:
        """Turning centre in the world frame, metres."""
        th = self.start.theta
        return self.start.position + self.steer * self.turning_radius * np.array([-math.sin(th), math.cos(th)])

    @property
    def sense(self) -> int:
        """+1 when the body turns counter-clockwise, -1 clockwise."""
        return self.gear * self.steer

    @property
    def angle(self) -> float:
        """Unsigned rotation angle in radians."""
        return self.length / self.turning_radius

    def point_at(self, s: float) -> tuple[float, float, float]:
        """(x, y, theta) after ``s`` metres, as floats (not validated: may lie just past the input domain)."""
        phi = self.sense * s / self.turning_radius
        c = self.centre
        rel = self.start.position - c
        cs, sn = math.cos(phi), math.sin(phi)
        p = c + np.array([cs * rel[0] - sn * rel[1], sn * rel[0] + cs * rel[1]])
        return (float(p[0]), float(p[1]), self.start.theta + phi)

    def pose_at(self, s: float) -> Pose:
        return Pose(*self.point_at(s))

    @property
    def end(self) -> Pose:
        return self.pose_at(self.length)

    def truncated(self, length: float) -> ArcMotion:
        return replace(self, length=min(self.length, length))


@dataclass(frozen=True)
class TurnMotion:
    """Turn on the spot: the body rotates rigidly about the reference point by ``angle`` rad, counter-clockwise
    for ``turn`` +1, clockwise for -1 (a differential-drive base with opposite wheel speeds).

    The checks treat it as a rotation about ``centre`` (the start position) parametrised by the angle, like an
    arc of unit radius whose "length" is the angle: ``length`` is the angle (rad), ``turning_radius`` 1, and
    ``duration`` the seconds at 1 rad/s.  The reference point does not move (``distance`` 0 m).

    Examples
    --------
    >>> [round(v, 9) for v in TurnMotion(start=Pose(1.0, 2.0, 0.0), angle=math.pi / 2, turn=-1).end.as_tuple()]
    [1.0, 2.0, -1.570796327]
    """

    start: Pose
    angle: float
    turn: int = 1

    def __post_init__(self) -> None:
        require_type(self.start, Pose, "start")
        object.__setattr__(self, "angle", as_scalar(self.angle, "angle", low=0.0, high=MAX_TURN_RAD))
        object.__setattr__(self, "turn", _sign(self.turn, "turn"))

    #: the rotation is parametrised by its angle: rad per unit of ``length``
    turning_radius = 1.0
    gear = 1

    @property
    def length(self) -> float:
        """The angle (rad): the parameter the checks truncate and bisect."""
        return self.angle

    @property
    def distance(self) -> float:
        """Metres the reference point moves: none."""
        return 0.0

    @property
    def duration(self) -> float:
        """Seconds at 1 rad/s."""
        return self.angle

    @property
    def centre(self) -> np.ndarray:
        return self.start.position

    @property
    def sense(self) -> int:
        return self.turn

    def point_at(self, s: float) -> tuple[float, float, float]:
        """(x, y, theta) after turning ``s`` rad."""
        return (self.start.x, self.start.y, self.start.theta + self.turn * s)

    def pose_at(self, s: float) -> Pose:
        return Pose(*self.point_at(s))

    @property
    def end(self) -> Pose:
        return self.pose_at(self.angle)

    def truncated(self, length: float) -> TurnMotion:
        return replace(self, angle=min(self.angle, length))


Motion = LineMotion | ArcMotion | TurnMotion


def travel(motions: Sequence[Motion]) -> float:
    """How far (m) a chain of motions moves the reference point along its path: its lines' and arcs' lengths
    (a turn on the spot moves it nowhere)."""
    return sum(m.length for m in motions if not isinstance(m, TurnMotion))


def prefix(motions: Sequence[Motion], length: float) -> list[Motion]:
    """The first ``length`` metres (= seconds at 1 m/s) of a chain of motions: at least the first motion
    (possibly cut to length 0), ending with the one in which ``length`` runs out."""
    out: list[Motion] = []
    left = length
    for m in motions:
        out.append(m.truncated(max(left, 0.0)))
        left -= out[-1].length
        if left <= 0:
            break
    return out


def motion_from_dict(d: dict) -> Motion:
    """The motion ``motion_to_dict`` wrote (floats: metres, radians)."""
    start = Pose(*d["start"])
    if d["kind"] == "turn":
        return TurnMotion(start, d["angle"], d["turn"])
    if d["kind"] == "line":
        return LineMotion(start, d["length"], d["gear"])
    return ArcMotion(start, d["length"], d["gear"], d["steer"], d["turning_radius"])


def motion_to_dict(m: Motion) -> dict:
    """A motion as JSON-ready numbers: kind, start pose (m, m, rad), and length (m) and gear, and for an arc
    steer and turning radius (m); for a turn on the spot its angle (rad) and turn (+1 counter-clockwise)."""
    if isinstance(m, TurnMotion):
        return {"kind": "turn", "start": list(m.start.as_tuple()), "angle": m.angle, "turn": m.turn}
    base = {"start": list(m.start.as_tuple()), "length": m.length, "gear": m.gear}
    if isinstance(m, LineMotion):
        return {"kind": "line", **base}
    return {"kind": "arc", **base, "steer": m.steer, "turning_radius": m.turning_radius}
