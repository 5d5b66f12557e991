"""Odometry drift: the relative error a stated odometry model allows between two instants, and known-free evidence
stamped with the odometer reading at which it was taken.

**Frames.**  X(t) is the robot's true pose (world), O(t) its odometry pose (odometry frame), both rigid motions
of the plane; A(t) = X(t) O(t)^-1 takes odometry coordinates to the world as the robot's odometry places them at
t.  A constant localisation bias changes nothing here: every scan and motion is placed at its odometry pose.

**The model** (stated by the user, :class:`OdometryDrift`): for instants t1 <= t2 with odometer readings
s1 <= s2, the odometry's relative motion O(t1)^-1 O(t2) differs from the true one X(t1)^-1 X(t2) by at most
a + b (s2 - s1) in translation (expressed in the frame at t1) and c + d (s2 - s1) in heading.  Equivalently the
rigid motion D = A(t1)^-1 A(t2) of the odometry frame moves O(t2)'s position by at most a + b (s2 - s1) and
turns by at most c + d (s2 - s1); at standstill (s2 = s1) the drift is at most a and c however long it lasts.

**The odometer** (:meth:`OdometryDrift.travel`): every motion adds its translation (a line's or an arc's length)
plus ``turn_radius_m`` times its rotation (rad): a turn on the spot of angle phi adds rho phi, an arc of length L
and radius R adds L + rho L / R.  The drift statement is about this reading.

**What it gives** (proofs/odometry_drift.py): D moves a point y by at most

    margin(age, lever) = a + b age + (c + d age) |y - o2|,      age = s2 - s1, lever >= |y - o2|,

o2 the position of O(t2) (|R(phi) v - v| <= |phi| |v| and the triangle inequality).  A scan at t1 shows free
the region F it marks in the odometry frame (placed exactly at O(t1)); the truly free region is A(t1)(F).  A
motion from O(t2) sweeps M (odometry frame); within the tracking bound e_t the true sweep lies in
A(t2)(M + B(e_t)).  It is safe when D(z) lies in F for every z of M + B(e_t), i.e. when each such z lies in a
cell c that some scan at s1 showed free grown by mu (c + B(mu) inside its F) with margin(s2 - s1, lever) <= mu,
lever the distance from o2 to the cell's farthest corner (every z in c is that near o2).

**Evidence bands** (:class:`EvidenceStamps`): a few margins mu_0 < ... < mu_k; for each, every cell keeps the
latest odometer reading at which a scan showed it free grown by mu_b (-inf: never).  A cell is usable for a
motion at reading s with lever l when margin(s - stamp_b, l) <= mu_b for some band.  Evidence too old for every
band stops counting by itself.  numpy and the standard library only.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidArgument
from .motion import ArcMotion, Motion, TurnMotion
from .validate import as_scalar

#: the fields, in the order the log's header writes them
DRIFT_FIELDS = ("position_m", "position_per_m", "heading_rad", "heading_rad_per_m", "turn_radius_m")
#: the largest term accepted (m, m/m, rad, rad/m; m for the turn radius)
MAX_TERM = 10.0
#: default bands: from the margin of fresh evidence beside the body, each this much wider than the one before,
#: up to that of evidence this old (m of travel) at the longest lever
BAND_RATIO, OLDEST_BAND_AGE_M = 1.15, 4.0
#: at most this many bands (each costs a grid of readings and a pass of every scan)
MAX_BANDS = 16


@dataclass(frozen=True)
class OdometryDrift:
    """Odometry whose relative pose error between any two instants is at most ``position_m`` +
    ``position_per_m`` s (m) in position and ``heading_rad`` + ``heading_rad_per_m`` s (rad) in heading, s the
    odometer travel between them (m; a rotation of phi rad counts as ``turn_radius_m`` phi)."""

    position_m: float = 0.0
    position_per_m: float = 0.0
    heading_rad: float = 0.0
    heading_rad_per_m: float = 0.0
    turn_radius_m: float = 0.25

    def __post_init__(self) -> None:
        for name in DRIFT_FIELDS:
            object.__setattr__(self, name, as_scalar(getattr(self, name), f"bounds.odometry.{name}", low=0.0,
                                                     high=MAX_TERM))

    def travel(self, motions: Sequence[Motion]) -> float:
        """The odometer's increment (m) over ``motions``: translation plus turn_radius_m times rotation."""
        total = 0.0
        for m in motions:
            if isinstance(m, TurnMotion):
                total += self.turn_radius_m * m.angle
            elif isinstance(m, ArcMotion):
                total += m.length + self.turn_radius_m * m.length / m.turning_radius
            else:
                total += m.length
        return _up(total)

    def margin(self, age, lever: float):
        """How far (m) the drift over ``age`` (m of odometer travel; a number or an array, inf for none) can
        move a point within ``lever`` (m) of the later pose: a + b age + (c + d age) lever."""
        age = np.asarray(age, dtype=float)
        with np.errstate(invalid="ignore"):
            out = _up(self.position_m + self.position_per_m * age + (self.heading_rad + self.heading_rad_per_m * age)
                      * lever)
        return np.where(np.isfinite(age), out, np.inf)

    def jump_m(self, age: float) -> float:
        """How far (m) the odometry's relative position may be from the true one after ``age`` m of travel."""
        return float(_up(self.position_m + self.position_per_m * age))

    def jump_rad(self, age: float) -> float:
        """How far (rad) the odometry's relative heading may be from the true one after ``age`` m of travel."""
        return float(_up(self.heading_rad + self.heading_rad_per_m * age))

    def bands(self, near: float, lever: float) -> tuple[float, ...]:
        """Default evidence margins (m) for a body of circumradius ``near`` (m) and motions reaching ``lever``
        (m) from their start: geometric (BAND_RATIO, or wider to fit MAX_BANDS) from the margin of fresh evidence
        at ``near`` to that of evidence OLDEST_BAND_AGE_M old at ``lever`` (one band, 0, for exact odometry; a
        band 0 first when fresh evidence has no drift)."""
        first, last = float(self.margin(0.0, near)), float(self.margin(OLDEST_BAND_AGE_M, lever))
        zero = () if first > 0 else (0.0,)      # no drift at no travel: fresh evidence counts as it is
        first = first or float(self.margin(OLDEST_BAND_AGE_M / 32, near))
        if not first > 0:
            return (0.0,)
        return zero + geometric_bands(first, last, MAX_BANDS - len(zero))

    def describe(self) -> str:
        return (f"odometry drift <= {self.position_m!r} m + {self.position_per_m!r} m/m of travel and "
                f"{self.heading_rad!r} rad ({math.degrees(self.heading_rad):.4g} deg) + {self.heading_rad_per_m!r} "
                f"rad/m ({math.degrees(self.heading_rad_per_m):.4g} deg/m), a turn counted at "
                f"{self.turn_radius_m!r} m per rad")


def geometric_bands(first: float, last: float, most: int = MAX_BANDS) -> tuple[float, ...]:
    """Margins (m) from ``first`` > 0 to ``last``, each BAND_RATIO times the one before (wider steps where ``most``
    bands cannot reach)."""
    span = math.log(max(last / first, 1.0))
    count = min(most, 1 + math.ceil(span / math.log(BAND_RATIO)))
    ratio = math.exp(span / (count - 1)) if count > 1 else 1.0
    return tuple(first * ratio ** k for k in range(count))


def check_bands(bands: Sequence[float], field: str = "bands") -> tuple[float, ...]:
    """Evidence margins: 1..MAX_BANDS finite numbers in [0, MAX_TERM], strictly increasing."""
    out = tuple(as_scalar(b, f"{field}[{i}]", low=0.0, high=MAX_TERM) for i, b in enumerate(bands))
    if not 1 <= len(out) <= MAX_BANDS or any(b <= a for a, b in zip(out, out[1:], strict=False)):
        raise InvalidArgument(field, f"must be 1 to {MAX_BANDS} increasing margins (m), got {list(bands)!r}")
    return out


class EvidenceStamps:
    """For each band, the latest odometer reading (m) and time (s) at which each cell of a ``shape`` grid was shown
    free grown by that band's margin; -inf where never (a later scan has both the later reading and the later
    time, so one scan's pair is kept).  Kept over the box of the cells ever stamped (grown as scans reach
    further), so a large grid costs only what the robot has seen."""

    def __init__(self, shape: tuple[int, int], bands: Sequence[float]) -> None:
        self.shape, self.bands = shape, check_bands(bands)
        self._lo = np.zeros(2, dtype=int)
        self._data = np.full((2, len(self.bands), 0, 0), -np.inf)      # [reading, time] x band x cells

    def stamp(self, band: int, i: np.ndarray, j: np.ndarray, reading: float, time: float = 0.0) -> None:
        if not len(i):
            return
        self._cover(np.array([i.min(), j.min()]), np.array([i.max(), j.max()]) + 1)
        a, b = i - self._lo[0], j - self._lo[1]
        self._data[0, band, a, b] = reading
        self._data[1, band, a, b] = time

    def readings(self, band: int, i: np.ndarray, j: np.ndarray, what: int = 0) -> np.ndarray:
        """The readings (``what`` 0; 1: the times) of cells (i, j) in ``band`` (-inf outside the box stamped so
        far)."""
        a, b = i - self._lo[0], j - self._lo[1]
        inside = (a >= 0) & (b >= 0) & (a < self._data.shape[2]) & (b < self._data.shape[3])
        out = np.full(len(a), -np.inf)
        out[inside] = self._data[what, band, a[inside], b[inside]]
        return out

    def usable(self, lo: np.ndarray, hi: np.ndarray, reading: float, lever: np.ndarray,
               drift: OdometryDrift | None, time: float = 0.0, speed: float = 0.0) -> np.ndarray:
        """Mask over cells [lo, hi) (index box): some band's evidence holds for a motion at ``reading`` (m)
        whose points in each cell lie within ``lever`` (m, one per cell of the box) of its start and that ends
        (braking included) by ``time`` (s): reach(reading - stamp, time - stamped time, lever) <= margin of the
        band, reach the drift's margin plus ``speed`` (m/s, anything moving) times the age in seconds
        (rawsafe.core.moving)."""
        out = np.zeros(tuple(np.maximum(hi - lo, 0)), dtype=bool)
        a, b = np.maximum(lo, self._lo), np.minimum(hi, self._lo + self._data.shape[2:])
        if (b <= a).any():
            return out
        win = self._data[:, :, a[0] - self._lo[0]:b[0] - self._lo[0], a[1] - self._lo[1]:b[1] - self._lo[1]]
        lever = np.asarray(lever, dtype=float)[a[0] - lo[0]:b[0] - lo[0], a[1] - lo[1]:b[1] - lo[1]]
        reach = evidence_reach(drift, speed, np.maximum(reading - win[0], 0.0), np.maximum(time - win[1], 0.0),
                               lever[None])                                     # every band at once
        out[a[0] - lo[0]:b[0] - lo[0], a[1] - lo[1]:b[1] - lo[1]] = \
            (reach <= np.asarray(self.bands)[:, None, None]).any(axis=0)
        return out

    def _cover(self, lo: np.ndarray, hi: np.ndarray) -> None:
        """Grow the stored box (doubling, clipped to the grid) to hold cells [lo, hi)."""
        cur_lo, cur_hi = self._lo, self._lo + self._data.shape[2:]
        if self._data.shape[2] and (lo >= cur_lo).all() and (hi <= cur_hi).all():
            return
        if self._data.shape[2]:
            size = cur_hi - cur_lo
            lo, hi = np.minimum(lo, cur_lo - size // 2), np.maximum(hi, cur_hi + size // 2)
        lo, hi = np.maximum(lo, 0), np.minimum(hi, self.shape)
        data = np.full((2, len(self.bands), *(hi - lo)), -np.inf)
        if self._data.shape[2]:
            data[:, :, cur_lo[0] - lo[0]:cur_hi[0] - lo[0], cur_lo[1] - lo[1]:cur_hi[1] - lo[1]] = self._data
        self._lo, self._data = lo, data


def evidence_reach(drift: OdometryDrift | None, speed: float, age_m, age_s, lever):
    """How far (m) a point of a later motion may lie from where a scan saw its cell free: the drift's margin over
    ``age_m`` (m of travel) at ``lever`` (m), plus ``speed`` (m/s) x ``age_s`` (s), the farthest anything moving
    at that speed gets meanwhile (rawsafe.core.moving; arrays broadcast, inf ages give inf)."""
    age_s = np.asarray(age_s, dtype=float)
    out = drift.margin(age_m, lever) if drift is not None else np.where(np.isfinite(age_m), 0.0, np.inf)
    if speed > 0:
        with np.errstate(invalid="ignore"):
            out = out + np.where(np.isfinite(age_s), _up(speed * age_s), np.inf)
    return out


def _up(x):
    """A margin computed in floats raised far above its few roundings (relative 1e-12)."""
    return x * (1 + 1e-12)
