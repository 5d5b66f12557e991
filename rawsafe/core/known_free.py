"""Space the robot has sensed free, and the exact checks that a motion (or an ellipse) stays inside it.

The paper's guarantee needs every obstacle inside an ellipse to have been sensed
(H1 in proofs/overlap.py); a limited FOV breaks it (property_tests/counterexamples).
The sound mode instead keeps the body inside space known to be free:

* **Sensor assumption S(alpha, w).**  Each ray reports the distance to the first obstacle
  along it (or none within range).  Obstacles are unions of convex pieces (polygons with
  interior angles >= alpha, discs) each at least w wide, with w >= the widest gap between
  two adjacent rays (2 R sin(dphi/2)).  Then no piece fits between two rays, and a piece
  that enters the wedge between rays i, i+1 (free up to d = min(rho_i, rho_{i+1})) through
  its far chord (length l = 2 d sin(dphi/2)) reaches at most l / (2 tan(alpha/2)) past
  the chord: its deepest point is a vertex whose angle >= alpha must fit inside the angle
  the chord subtends (proofs/known_free.py).  So the disc sector of radius
  (d - depth / cos(dphi/2)) cos(dphi/2) inside the wedge is free.
* **Known cells.**  A grid of square cells; a cell becomes known free when it lies inside
  such a sector (its corners' bearing span within one run of wedges, its farthest corner
  inside the smallest radius of that run), or inside the initial free region (the paper's
  "feasible start", stated by the user).  Cells never become unknown again.
* **The motion check** (``motion_clear``, check ``motion_in_known_free``; the sound mode's):
  the region the body sweeps along the motion, covered by convex polygons with exact vertices
  (rawsafe.core.sweep, proofs/swept_region.py), meets no unknown cell, decided by exact separating
  axes where a float filter with an error bound cannot.  Known cells tile the plane, so the body
  stays in known-free space.  ``clear_duration`` finds the longest clear prefix.
* **The ellipse check** (``ellipse_clear``, check ``inside_known_free``; for a planner that keeps the
  paper's argument): an ellipse {f <= 0} that contains a known point and meets no closed frontier
  cell (unknown, with a known neighbour) lies inside the known cells -- a path inside it from the
  known point to an unknown cell would first enter a frontier cell.  For every frontier cell in
  the ellipse's bounding box: the centre is not in the cell and f > 0 on its four edges, in
  rationals where floats are not conclusive.

Cell membership is decided in floats with a margin (``MARGIN_M``) far above their
rounding error; both checks are exact.  numpy and the standard library only.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from ..errors import InvalidArgument
from . import exact, sweep
from .bounds import EXACT, ErrorBounds
from .checks import Check
from .drift import EvidenceStamps, evidence_reach
from .ellipse import Ellipse
from .footprint import Footprint
from .motion import Motion, prefix, travel
from .moving import moving_bands
from .validate import require_type

#: Cells are marked known only this far (m) inside a free disc or sector: far above the rounding of the
#: float corner positions and distances (coordinates <= 1e4 m: ~1e-11 m), so the exact cell is inside.
MARGIN_M = 1e-6
#: Bearings are widened by this (rad) when a scan's wedges are matched to a cell (float bearings err by
#: ~1e-13 rad at most for headings <= 1e3 rad), so every wedge the exact cell touches limits it.
ANGLE_MARGIN_RAD = 1e-9
#: Cells whose bearing span from the sensor exceeds this are not marked from a scan (they sit at the sensor).
_MAX_SPAN_RAD = math.radians(30.0)
#: Under odometry bounds cells beside the robot must be re-seen as it moves (their evidence ages): a cell may
#: span this much (any span below 180 deg keeps a cell across a pass's bearing wrap refused: its wrapped span
#: exceeds 180 deg)
_ODOMETRY_SPAN_RAD = math.radians(120.0)
#: which way each of a cell's corners (as _cells_in_box orders them) moves when the cell is grown
_CORNER_SIGNS = np.array([[-1.0, -1.0], [1.0, -1.0], [-1.0, 1.0], [1.0, 1.0]])[:, None, :]
#: The float filter of ellipse_clear bounds f on a cell about its float centre m by f(m) - |grad f(m)|_1 rho
#: with rho = this x the cell side: > 1/sqrt 2 (the half-diagonal) plus the rounding of m.
_HALF_DIAGONAL = 0.71
#: rounded operations per path of that lower bound, plus slack
_CELL_BOUND_DEPTH = 20
#: clear_duration finds the longest clear prefix to this many metres
CLEAR_RESOLUTION_M = 1e-3
#: a recorded return this far (m) inside the start region or a known cell is a contradiction: an honest
#: return lies on an obstacle, and cells are known only MARGIN_M inside space shown free, so honest returns
#: stay MARGIN_M away from known cells (their float rounding is ~1e-11 m)
HIT_TOLERANCE_M = 1e-7
#: under odometry a cell stamped in every band this little travel ago (m) is not re-stamped
REFRESH_M = 0.05
#: the body's reach and a motion's lever (m: circumradius, path and stopping length) the default odometry bands are
#: computed for
DEFAULT_NEAR_M, DEFAULT_LEVER_M = 0.5, 2.0


@dataclass(frozen=True)
class SensorAssumption:
    """S(alpha, w): convex obstacle pieces with interior angles >= ``min_corner_angle`` (rad), each at least
    ``min_width`` (m) wide."""

    min_corner_angle: float = math.radians(20.0)
    min_width: float = 0.05

    def penetration(self, chord: np.ndarray) -> np.ndarray:
        """Deepest reach (m) of an obstacle piece past a free chord of the given length (m)."""
        return chord / (2.0 * math.tan(self.min_corner_angle / 2.0))


class KnownFree:
    """A square grid of ``cell`` metres over ``extent`` = (xmin, ymin, xmax, ymax), world frame; scans and
    motions are decided under the stated error ``bounds`` (rawsafe.core.bounds; none by default)."""

    def __init__(self, extent: tuple[float, float, float, float], cell: float = 0.1,
                 assumption: SensorAssumption = SensorAssumption(), bounds: ErrorBounds = EXACT,
                 bands: Sequence[float] | None = None) -> None:
        x0, y0, x1, y1 = (float(v) for v in extent)
        require_type(bounds, ErrorBounds, "bounds")
        self.bounds = bounds
        if not (x1 > x0 and y1 > y0 and cell > 0):
            raise InvalidArgument("extent", f"must be (xmin, ymin, xmax, ymax) with min < max, got {extent!r}")
        self.extent, self.origin, self.cell, self.assumption = (x0, y0, x1, y1), np.array([x0, y0]), float(cell), \
            assumption
        #: whether a cell was ever shown free (under odometry: grown by the first band's margin); under odometry
        #: only a guide, the motion check reads the stamps
        self.known = np.zeros((math.ceil((x1 - x0) / cell), math.ceil((y1 - y0) / cell)), dtype=bool)
        #: the odometer reading (m) and the time (s) of the latest scan or ``advance``: motions are certified as
        #: starting there
        self.odometer, self.clock = 0.0, 0.0
        self.stamps: EvidenceStamps | None = None
        aging = bounds.odometry is not None or bounds.moving
        self.max_span = _ODOMETRY_SPAN_RAD if aging else _MAX_SPAN_RAD
        if aging:
            default = moving_bands(bounds.obstacle_speed, bounds.odometry, DEFAULT_NEAR_M, DEFAULT_LEVER_M) \
                if bounds.moving else bounds.odometry.bands(DEFAULT_NEAR_M, DEFAULT_LEVER_M)
            self.stamps = EvidenceStamps(self.known.shape, default if bands is None else bands)
        elif bands is not None:
            raise InvalidArgument("bands", "evidence bands are for odometry bounds or moving obstacles "
                                           "(bounds.odometry, bounds.obstacle_speed)")
        #: in a static world every scan's returns (points m, odometer m, time s) and, per cell within a return's
        #: error, the returns there (scan, ray): a scan that shows free where an earlier return lies shows that
        #: something moved away (``vacated`` then says where)
        self._hits: dict[tuple[int, int], list[tuple[int, int]]] | None = None if bounds.moving else {}
        self._hit_cells = None if bounds.moving else np.zeros(self.known.shape, dtype=bool)     # its keys
        self._returns: list[tuple[np.ndarray, float, float]] = []
        self._marked: list[tuple[np.ndarray, np.ndarray]] = []
        self.vacated = ""

    @property
    def bands(self) -> tuple[float, ...] | None:
        """The evidence margins (m) under odometry, else None."""
        return None if self.stamps is None else self.stamps.bands

    def advance(self, odometer: float, time: float | None = None) -> None:
        """The odometer now reads ``odometer`` (m) and the clock ``time`` (s; default unchanged), neither less
        than before: later scans and motions happen there."""
        odometer = float(odometer)
        if not (math.isfinite(odometer) and odometer >= self.odometer):
            raise InvalidArgument("odometer", f"must be finite and never decrease (it read {self.odometer!r} m), got "
                                              f"{odometer!r}")
        clock = self.clock if time is None else float(time)
        if not (math.isfinite(clock) and clock >= self.clock):
            raise InvalidArgument("time", f"must be finite and never decrease (it read {self.clock!r} s), got {time!r}")
        self.odometer, self.clock = odometer, clock

    # ------------------------------------------------------------------ marking
    def add_disc(self, centre: np.ndarray, radius: float) -> None:
        """Mark the cells inside a disc known to be free (the initial free region)."""
        i, j, corners = self._cells_near(np.asarray(centre, float), radius)
        far = np.max(np.hypot(*(corners - centre).transpose(2, 0, 1)), axis=0)
        for band, mu in enumerate(self.bands or (0.0,)):
            self._mark(i, j, far <= radius - MARGIN_M - mu, band)

    def add_polygon(self, vertices: np.ndarray) -> None:
        """Mark the cells inside a convex polygon (counter-clockwise vertices, m) known to be free, e.g. the
        body at the start grown by a margin (the "feasible start" the user states)."""
        v = np.asarray(vertices, dtype=float)
        centre = v.mean(axis=0)
        i, j, corners = self._cells_near(centre, float(np.max(np.hypot(*(v - centre).T))))
        a, b = v, np.roll(v, -1, axis=0)
        e = b - a
        n = np.hypot(e[:, 0], e[:, 1])
        # signed distance of every corner to every edge line (positive inside); a cell is inside with MARGIN_M
        dist = (e[None, None, :, 0] * (corners[..., None, 1] - a[None, None, :, 1])
                - e[None, None, :, 1] * (corners[..., None, 0] - a[None, None, :, 0])) / n
        for band, mu in enumerate(self.bands or (0.0,)):
            self._mark(i, j, (dist >= MARGIN_M + mu).all(axis=(0, 2)), band)

    def add_scan(self, sensor: np.ndarray, heading: float, ray_angles: np.ndarray, ranges: np.ndarray,
                 max_range: float, full_circle: bool = False, sensor_offset_m: float = 0.0,
                 odometer: float | None = None, time: float | None = None) -> int:
        """Mark the cells a scan from ``sensor`` (m, world frame) looking along ``heading`` (rad) shows free:
        rays at ``ray_angles`` (rad about the heading, increasing), ``ranges`` (m) per ray, inf where nothing
        was hit within ``max_range``.  ``full_circle``: the rays go all the way round (a 360 deg lidar), so
        the scan is added a second time with the seam between the last and the first ray in front.
        Under error bounds the ranges are shortened by the range bound and a cell must lie the scan margin
        inside the free sectors (``sensor_offset_m``: the sensor's distance from the reference point, m).
        Under odometry bounds the scan is placed exactly (its pose an odometry pose) and every cell in reach
        is stamped, for each band, with ``odometer`` (m; default the current reading) when it lies, grown by
        the band's margin, inside the free sectors; the cells' earlier stamps are refreshed.  So are they with
        moving obstacles (stamped with ``time``, s, default the current clock), and for a full circle every cell
        within the smallest free radius of all its wedges counts too (the sectors cover that disc about the
        sensor, which holds the cells too near it to fit in one run of wedges).

        Raises InvalidArgument when the rays are farther apart at ``max_range`` than the sensor assumption's
        width (an obstacle could hide between them).  Returns the number of newly known cells.
        """
        sensor = np.asarray(sensor, float).reshape(2)
        angles, rho = np.asarray(ray_angles, float).ravel(), np.asarray(ranges, float).ravel()
        if not (np.isfinite(sensor).all() and math.isfinite(heading) and math.isfinite(max_range) and max_range > 0):
            raise InvalidArgument("scan", f"sensor, heading and max_range must be finite (max_range > 0), got "
                                          f"{sensor.tolist()}, {heading!r}, {max_range!r}")
        if len(angles) < 2 or len(rho) != len(angles) or not np.isfinite(angles).all():
            raise InvalidArgument("ray_angles", f"need >= 2 finite angles, one range each; got {len(angles)} angles, "
                                                f"{len(rho)} ranges")
        if np.isnan(rho).any() or (rho < 0).any():
            raise InvalidArgument("ranges", "must be >= 0 m (inf: nothing within range), got NaN or a negative range")
        gaps = np.diff(np.append(angles, angles[0] + 2 * math.pi)) if full_circle else np.diff(angles)
        if (gaps <= 0).any() or gaps.max() >= math.pi:
            raise InvalidArgument("ray_angles", "must increase, less than 180 deg apart (and, full circle, span "
                                                "less than 360 deg)")
        widest = 2 * max_range * math.sin(float(gaps.max()) / 2)
        if widest > self.assumption.min_width:
            raise InvalidArgument("ray_angles", f"rays {widest * 100:.2f} cm apart at {max_range:g} m exceed the "
                                                f"sensor assumption's width {self.assumption.min_width * 100:g} cm")
        self.advance(self.odometer if odometer is None else odometer, time)
        recorded, self._marked = rho, []
        rho = np.maximum(np.minimum(rho, max_range) - self.bounds.range_m, 0.0)
        offset = abs(float(sensor_offset_m))
        added = self._add_arc(sensor, float(heading), angles, rho, float(max_range), None, offset)
        if full_circle and self.stamps is not None:
            added += self._add_near_disc(sensor, angles, rho)
        if full_circle:
            # A pass marks no cell across the wedge between its last and first ray (its seam).  The second pass
            # starts half-way round, so its seam lies opposite; a cell that can be marked spans max_span at
            # most, so the second pass need only look within max_span (+ 0.01 rad) of the first one's seam.
            k = len(angles) // 2
            seam = (float(heading) + float(angles[-1]) - self.max_span - 0.01,
                    float(heading) + float(angles[0]) + 2 * math.pi + self.max_span + 0.01)
            added += self._add_arc(sensor, float(heading), np.concatenate([angles[k:], angles[:k] + 2 * math.pi]),
                                   np.concatenate([rho[k:], rho[:k]]), float(max_range), seam, offset)
        if self._hits is not None:
            self._note_hits(sensor, float(heading), angles, recorded, float(max_range), offset)
        return added

    def _note_hits(self, sensor: np.ndarray, heading: float, angles: np.ndarray, rho: np.ndarray, max_range: float,
                   offset: float) -> None:
        """Static world: the earlier returns in the cells this scan marked, tested against the map as it is now
        (:meth:`free_returns`, each at its own odometer reading and time: the verifier's test of every return
        against the whole map, rawsafe.core.episode, made when the map changes), then this scan's returns kept."""
        lever, slack = offset + max_range, self.bounds.range_m + HIT_TOLERANCE_M
        marked = [(i, j) for i, j in self._marked if len(i)]
        if marked and self._hits and not self.vacated:
            i, j = np.concatenate([m[0] for m in marked]), np.concatenate([m[1] for m in marked])
            hit = self._hit_cells[i, j]
            cells = set(zip(i[hit].tolist(), j[hit].tolist(), strict=True))
            near: dict[int, set[int]] = {}
            for c in cells:
                for scan, ray in self._hits.get(c, ()):
                    near.setdefault(scan, set()).add(ray)
            for scan in sorted(near):
                points, reading, time = self._returns[scan]
                p = points[sorted(near[scan])]
                free, ij = self.free_returns(p, reading, time, lever, slack)
                if free.any():
                    cell = tuple(ij[int(np.flatnonzero(free)[0])].tolist())
                    self.vacated = (f"the world contradicts the map: a scan shows free cell {cell}, where an earlier "
                                    f"scan's return at {tuple(p[free][0].tolist())} lay (something moved away; the "
                                    "static world assumed)")
                    break
        _, p = scan_returns(sensor, heading, angles, rho, max_range)
        t = 0.0 if self.stamps is not None else slack if self.bounds.exact else \
            self.bounds.scan_margin(0.0, lever) + slack
        lo = np.floor((p - t - self.origin) / self.cell).astype(np.int64)
        hi = np.floor((p + t - self.origin) / self.cell).astype(np.int64)
        scan = len(self._returns)
        shape = self.known.shape
        for n in range(len(p)):
            for a in range(max(int(lo[n, 0]), 0), min(int(hi[n, 0]) + 1, shape[0])):
                for b in range(max(int(lo[n, 1]), 0), min(int(hi[n, 1]) + 1, shape[1])):
                    self._hits.setdefault((a, b), []).append((scan, n))
                    self._hit_cells[a, b] = True
        self._returns.append((p, self.odometer, self.clock))

    def _add_near_disc(self, sensor: np.ndarray, angles: np.ndarray, rho: np.ndarray) -> int:
        """A full circle's wedges (the seam's too) cover the disc of their smallest free radius about the sensor:
        stamp the cells that lie in it grown by each band's margin."""
        dphi = np.diff(np.append(angles, angles[0] + 2 * math.pi))
        d = np.minimum(rho, np.roll(rho, -1))
        depth = self.assumption.penetration(2 * d * np.sin(dphi / 2))
        radius = float(np.maximum((d - depth / np.cos(dphi / 2)) * np.cos(dphi / 2) - MARGIN_M, 0.0).min())
        if not radius > 0:
            return 0
        i, j, corners = self._cells_near(sensor, radius)
        far = np.max(np.hypot(*(corners - sensor).transpose(2, 0, 1)), axis=0) * (1 + 1e-12)
        added = int(np.count_nonzero((far <= radius - self.stamps.bands[0]) & ~self.known[i, j]))
        for band, mu in enumerate(self.stamps.bands):
            self._mark(i, j, far <= radius - mu, band)
        return added

    def _add_arc(self, sensor: np.ndarray, heading: float, ray_angles: np.ndarray, rho: np.ndarray,
                 max_range: float, sector: tuple[float, float] | None, offset: float) -> int:
        """One pass of the rays (spanning less than 2 pi), in the frame of their middle direction: bearings are
        wrapped to [-pi, pi) about it, so the wrap lies outside the rays' span and splits no wedge."""
        middle = 0.5 * (float(ray_angles[0]) + float(ray_angles[-1]))
        return self._add_wedges(sensor, heading + middle, ray_angles - middle, rho, max_range, sector, offset)

    def _add_wedges(self, sensor: np.ndarray, heading: float, ray_angles: np.ndarray, rho: np.ndarray,
                    max_range: float, sector: tuple[float, float] | None = None, offset: float = 0.0) -> int:
        dphi = np.diff(ray_angles)
        if (dphi <= 0).any():
            raise InvalidArgument("ray_angles", "must increase")
        d = np.minimum(rho[:-1], rho[1:])
        depth = self.assumption.penetration(2 * d * np.sin(dphi / 2))
        radius = np.maximum((d - depth / np.cos(dphi / 2)) * np.cos(dphi / 2) - MARGIN_M, 0.0)
        box = _sector_box(sensor, *(sector or (heading + ray_angles[0], heading + ray_angles[-1])), max_range)
        # known cells stay known; under odometry every cell in reach is looked at (its stamps are refreshed)
        i, j, corners = self._cells_in_box(*box, unknown_only=self.stamps is None)
        rel = corners - sensor
        if self.stamps is not None:
            return self._stamp_bands(i, j, rel, lambda r: self._in_wedges(heading, ray_angles, radius, r))
        if not self.bounds.exact:           # the cell grown by its scan margin (its farthest point's lever arm)
            reach = np.sqrt((rel[..., 0] ** 2 + rel[..., 1] ** 2).max(axis=0)) * (1 + 1e-12)
            margin = np.broadcast_to(np.asarray(self.bounds.scan_margin(offset, reach), float), reach.shape)
            rel = rel + margin[None, :, None] * _CORNER_SIGNS
        inside = self._in_wedges(heading, ray_angles, radius, rel)
        self._mark(i, j, inside)
        return int(np.count_nonzero(inside))      # the cells considered were all unknown

    def _stamp_bands(self, i: np.ndarray, j: np.ndarray, rel: np.ndarray, inside) -> int:
        """Stamp every band up to the widest whose margin keeps each cell inside (``inside(grown corners)``, a
        mask): a cell inside grown by a margin is inside grown by any smaller one (its bearing span and far
        corner only shrink), so the widest band is found by bisection -- after the widest band and the
        narrowest, which settle most cells (deep in free space, or not in it).  Cells stamped in every band
        within REFRESH_M of travel (a full circle's second pass, a shield called at 20 Hz) keep that evidence:
        a little older, as good.  Returns the cells newly known."""
        bands = np.asarray(self.stamps.bands)
        done = (self.stamps.readings(len(bands) - 1, i, j) >= self.odometer - REFRESH_M) & \
            (self.stamps.readings(len(bands) - 1, i, j, 1) >= self.clock)
        i, j, rel = i[~done], j[~done], rel[:, ~done]
        lo, hi = np.full(len(i), -1), np.full(len(i), len(bands) - 1)     # the widest band inside: lo <= w <= hi

        def probe(choose) -> None:          # test a band b in (lo, hi]: inside, w >= b; else w < b
            open_ = np.flatnonzero(lo < hi)
            if len(open_):
                b = choose(lo[open_], hi[open_])
                ok = inside(rel[:, open_] + bands[b][None, :, None] * _CORNER_SIGNS)
                lo[open_[ok]], hi[open_[~ok]] = b[ok], b[~ok] - 1

        probe(lambda low, high: high)
        probe(lambda low, high: low + 1)
        while (lo < hi).any():
            probe(lambda low, high: (low + high + 1) // 2)
        added = int(np.count_nonzero((lo >= 0) & ~self.known[i, j]))
        for band in range(len(bands)):
            self._mark(i, j, lo >= band, band)
        return added

    def _in_wedges(self, heading: float, ray_angles: np.ndarray, radius: np.ndarray, rel: np.ndarray) -> np.ndarray:
        """Mask over cells given by their (grown) corners relative to the sensor (``rel``, (4, k, 2)): inside one
        run of wedges, within its smallest free radius."""
        # cells whose every corner lies clearly beyond the largest free radius cannot be marked: dropped before
        # the bearings (a squared-distance test 1e-9 wide of it, so no cell that could be marked is dropped)
        near = (rel[..., 0] ** 2 + rel[..., 1] ** 2).max(axis=0) <= float(radius.max()) ** 2 * (1 + 1e-9) + 1e-12
        out = np.zeros(len(near), dtype=bool)
        rel = rel[:, near]
        bearing = np.arctan2(rel[..., 1], rel[..., 0]) - heading
        bearing = (bearing + math.pi) % (2 * math.pi) - math.pi
        lo, hi = bearing.min(axis=0), bearing.max(axis=0)
        far = np.max(np.hypot(rel[..., 0], rel[..., 1]), axis=0)
        ok = (lo >= ray_angles[0] + ANGLE_MARGIN_RAD) & (hi <= ray_angles[-1] - ANGLE_MARGIN_RAD) & \
            (hi - lo <= self.max_span)
        first = np.clip(np.searchsorted(ray_angles, lo - ANGLE_MARGIN_RAD, side="right") - 1, 0, len(radius) - 1)
        last = np.clip(np.searchsorted(ray_angles, hi + ANGLE_MARGIN_RAD, side="left") - 1, 0, len(radius) - 1)
        out[near] = ok & (far <= _range_min(radius, first, last))
        return out

    def _cells_near(self, centre: np.ndarray, radius: float):
        return self._cells_in_box(centre - radius, centre + radius)

    def _cells_in_box(self, box_lo: np.ndarray, box_hi: np.ndarray, unknown_only: bool = False):
        """Indices (i, j) and corners (4, k, 2) of the cells meeting the box (only the unknown ones, if asked), the
        grid's outer ring excluded; row by row."""
        lo = np.floor((box_lo - self.origin) / self.cell).astype(int)
        hi = np.ceil((box_hi - self.origin) / self.cell).astype(int)
        lo = np.maximum(lo, 1)
        hi = np.minimum(hi, np.array(self.known.shape) - 1)  # the outer ring stays unknown
        if unknown_only:
            ii, jj = np.nonzero(~self.known[lo[0]:max(hi[0], lo[0]), lo[1]:max(hi[1], lo[1])])
            i, j = ii + lo[0], jj + lo[1]
        else:
            ii, jj = np.meshgrid(np.arange(lo[0], hi[0]), np.arange(lo[1], hi[1]), indexing="ij")
            i, j = ii.ravel(), jj.ravel()
        base = self.origin + self.cell * np.stack([i, j], 1)
        offsets = self.cell * np.array([[0, 0], [1, 0], [0, 1], [1, 1]], float)
        return i, j, base[None] + offsets[:, None, :]

    def _mark(self, i: np.ndarray, j: np.ndarray, inside: np.ndarray, band: int = 0) -> None:
        """Mark cells known (band 0) and, under odometry, stamp them in ``band`` with the current reading."""
        if band == 0:
            self.known[i[inside], j[inside]] = True
            self._marked.append((i[inside], j[inside]))
        if self.stamps is not None:
            self.stamps.stamp(band, i[inside], j[inside], self.odometer, self.clock)

    # ------------------------------------------------------------------ frontier and the check
    def frontier(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """(k, 2) lower-left corners (world, m) of the frontier cells meeting the box [lo, hi]."""
        return self.origin + self.cell * self._frontier_cells(lo, hi).astype(float)

    def _frontier_cells(self, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
        """(k, 2) integer indices of the frontier cells meeting the box [lo, hi] (m; any finite or infinite
        floats: the box is clipped to the grid)."""
        shape = np.array(self.known.shape)
        with np.errstate(invalid="ignore"):
            lo_i = np.floor(np.clip((np.asarray(lo, float) - self.origin) / self.cell, -1, shape + 1))
            hi_i = np.ceil(np.clip((np.asarray(hi, float) - self.origin) / self.cell, -1, shape + 1))
        if not (np.isfinite(lo_i).all() and np.isfinite(hi_i).all()):
            lo_i, hi_i = np.array([-1.0, -1.0]), (shape + 1).astype(float)
        a = np.maximum(lo_i.astype(int) - 1, 0)
        b = np.minimum(hi_i.astype(int) + 1, shape)
        if (b <= a).any():
            return np.zeros((0, 2), dtype=int)
        pad = np.pad(self.known[max(a[0] - 1, 0):b[0] + 1, max(a[1] - 1, 0):b[1] + 1], 1)
        near = np.zeros_like(pad)
        for di in (-1, 0, 1):
            for dj in (-1, 0, 1):
                near |= np.roll(np.roll(pad, di, 0), dj, 1)
        win = (near & ~pad)[1:-1, 1:-1]
        off = np.array([max(a[0] - 1, 0), max(a[1] - 1, 0)])
        ii, jj = np.nonzero(win)
        ii, jj = ii + off[0], jj + off[1]
        keep = (ii >= a[0]) & (ii < b[0]) & (jj >= a[1]) & (jj < b[1])
        return np.stack([ii[keep], jj[keep]], 1)

    def frontier_points(self, centre: np.ndarray, radius: float) -> np.ndarray:
        """Corners of the frontier cells within ``radius`` of ``centre``: obstacle points for the SDP."""
        c = np.asarray(centre, float)
        cells = self.frontier(c - radius, c + radius)
        if not len(cells):
            return cells
        corners = (cells[:, None, :] + self.cell * np.array([[0, 0], [1, 0], [0, 1], [1, 1]], float)).reshape(-1, 2)
        corners = np.unique(corners, axis=0)
        return corners[np.hypot(*(corners - c).T) <= radius]

    def ellipse_clear(self, ellipse: Ellipse) -> tuple[Check, np.ndarray]:
        """Check ``inside_known_free``: {f <= 0} meets no frontier cell; also the offending cells' corners.

        The frontier cells are those in the ellipse's bounding box, computed from the exact Lambda and
        det P (each half-width the square root of a correctly rounded quotient, widened by 1e-12 relative
        and MARGIN_M); a cell passes the float filter when f's lower bound on it is certainly > 0 (an
        a-priori error bound, rawsafe.core.exact), else the exact test ``_meets`` decides.  Cells are the
        exact squares [origin + i h, origin + (i + 1) h] (h the cell side), which tile the plane.  Not for a map
        under odometry bounds (its evidence has ages; the ellipse argument has none): InvalidArgument.
        """
        if self.stamps is not None:
            raise InvalidArgument("bounds", "the ellipse check decides a map without evidence ages; under odometry "
                                            "drift or moving obstacles use motion_clear")
        pqr = exact.fraction_pqr(ellipse.coefficients)
        (p11, p12), (_, p22) = pqr[0]
        det = exact.det2(p11, p12, p22)
        q1, q2 = pqr[1]
        cx, cy = -(p22 * q1 - p12 * q2) / (2 * det), -(p11 * q2 - p12 * q1) / (2 * det)
        lam = exact.quadric_value(p11, p12, p22, q1, q2, pqr[2], cx, cy)
        if lam >= 0:
            return Check("inside_known_free", False, -math.inf, "cells", True, "an empty or one-point ellipse"), \
                np.zeros((0, 2))
        centre = np.array([_to_float(cx), _to_float(cy)])
        half = np.array([math.sqrt(_to_float(-lam * p22 / det)), math.sqrt(_to_float(-lam * p11 / det))])
        reach = half * (1 + 1e-12) + MARGIN_M + 4e-16 * np.abs(centre)
        cells = self._frontier_cells(centre - reach, centre + reach)
        lower_left = self.origin + self.cell * cells.astype(float)
        mid = lower_left + self.cell / 2
        P, q, r = ellipse.P, ellipse.q, ellipse.r
        with np.errstate(all="ignore"):
            fm = np.einsum("ni,ij,nj->n", mid, P, mid) + mid @ q + r
            grad = 2 * mid @ P + q
            lower = fm - (np.abs(grad[:, 0]) + np.abs(grad[:, 1])) * (_HALF_DIAGONAL * self.cell)
            am, aP = np.abs(mid), np.abs(P)
            mag = np.einsum("ni,ij,nj->n", am, aP, am) + am @ np.abs(q) + abs(r) + \
                np.sum(2 * am @ aP + np.abs(q), axis=1) * (_HALF_DIAGONAL * self.cell)
        certain = exact.filtered_sign(lower, mag, _CELL_BOUND_DEPTH) > 0
        hits = [k for k in np.flatnonzero(~certain) if self._meets(pqr, cells[k])]
        bad = lower_left[hits]
        detail = (f"{len(bad)} of {len(cells)} frontier cells in reach meet the ellipse, e.g. the cell at "
                  f"{bad[0].tolist()}" if len(bad) else f"{len(cells)} frontier cells in reach, none met")
        return Check("inside_known_free", not len(bad), float(len(cells) - 2 * len(bad)), "cells", True,
                     detail), bad

    def _meets(self, pqr: tuple, index: np.ndarray) -> bool:
        """Does the closed cell ``index`` meet {f <= 0}?  Exact: the centre in the cell, or f <= 0 somewhere
        on an edge."""
        h = Fraction(self.cell)
        x0 = Fraction(float(self.origin[0])) + int(index[0]) * h
        y0 = Fraction(float(self.origin[1])) + int(index[1]) * h
        return _meets(pqr, x0, y0, h)


    # ------------------------------------------------------------------ motions inside known-free cells
    def motion_clear(self, footprint: Footprint, motions: Sequence[Motion], extra: float = 0.0,
                     odometer: float | None = None, until: float | None = None) -> Check:
        """Check ``motion_in_known_free``: the region the body sweeps along ``motions`` meets no unknown cell,
        so it lies in known-free cells (they tile the plane), decided exactly: the sweep polygons of
        :mod:`rawsafe.core.sweep` (grown by a :class:`~rawsafe.core.footprint.Disc`'s radius), against each
        unknown cell in their box, by float filters with an error bound (clearly apart, clearly meeting) and
        by exact rational tests where they cannot decide.  The cells considered are those meeting the
        polygons' boxes widened by the radius and SEPARATION_M; a box reaching the grid's edge fails.  The
        margin is a lower bound (m) of the distance to the nearest unknown cell considered.  ``extra`` (m) grows
        the body further (a planner leaving room to re-localise: more margin, never less).  Under odometry
        bounds a cell counts when its evidence allows the drift from its scan to ``odometer`` (m; default the
        current reading, never less: a planner asking whether it could still move after a motion).  With moving
        obstacles ``until`` (s, required) is when the robot is at rest at the latest (rawsafe.core.moving.rest_by):
        a cell counts when nothing moving at the stated speed can have reached it by then."""
        reading = self.odometer if odometer is None else max(float(odometer), self.odometer)
        if self.bounds.moving:
            if until is None or not until >= self.clock:
                raise InvalidArgument("until", f"must be given with moving obstacles, the time (s) the robot is at "
                                               f"rest by, not before the clock ({self.clock!r} s), got {until!r}")
            until = float(until)
        margin, h = math.inf, Fraction(self.cell)
        ox, oy = Fraction(float(self.origin[0])), Fraction(float(self.origin[1]))
        radius = footprint.core_radius + self.bounds.motion_margin(footprint.circumradius, travel(motions)) \
            + max(extra, 0.0)
        start = motions[0].start.position if motions else np.zeros(2)
        shape = self.known.shape
        for i, m in enumerate(motions):
            pieces = sweep.swept_points_float(footprint, m)
            undecided = []
            for k, pts in enumerate(pieces):
                lo = np.floor((pts.min(axis=0) - (sweep.SEPARATION_M + radius) - self.origin) / self.cell).astype(int)
                hi = np.floor((pts.max(axis=0) + (sweep.SEPARATION_M + radius) - self.origin) / self.cell).astype(int)
                if lo.min() < 1 or hi[0] >= shape[0] - 1 or hi[1] >= shape[1] - 1:
                    return Check("motion_in_known_free", False, -math.inf, "m", True,
                                 f"segment {i} reaches the edge of the known-free grid")
                ii, jj = np.nonzero(~self._usable(lo, hi + 1, start, reading, until))
                if not len(ii):
                    continue
                cells = np.stack([ii + lo[0], jj + lo[1]], 1)
                corners = self.origin + self.cell * cells.astype(float)
                apart = sweep.clearly_apart(pts, corners, self.cell, radius)
                margin = min(margin, max(_separation(pts, corners, self.cell) - radius, 0.0))
                undecided += [(k, c) for c in cells[~apart]]
            if not undecided:
                continue
            exact_pieces = None                 # built only where neither float filter decides
            for k, c in undecided:
                if sweep.clearly_meet(pieces[k], self.origin + self.cell * c.astype(float), self.cell, radius)[0]:
                    meets = True
                else:
                    exact_pieces = exact_pieces or sweep.swept_polygons(footprint, m)
                    meets = sweep.polygon_meets_square(exact_pieces[k], ox + int(c[0]) * h, oy + int(c[1]) * h, h,
                                                       Fraction(radius))
                if meets:
                    return Check("motion_in_known_free", False, -max(0.0, margin), "m", True,
                                 f"segment {i} sweeps into the unknown cell at "
                                 f"{(self.origin + self.cell * c).tolist()}")
        return Check("motion_in_known_free", True, margin, "m", True, "")

    def _usable(self, lo: np.ndarray, hi: np.ndarray, start: np.ndarray, reading: float,
                until: float | None = None) -> np.ndarray:
        """Mask of the cells [lo, hi) (index box) a motion starting now at ``start`` (m) may sweep: the known
        ones, or under odometry those whose evidence the drift since allows for points as far from the start as
        the cell's farthest corner (rawsafe.core.drift), and with moving obstacles what they reach by ``until``
        (s) too (rawsafe.core.moving)."""
        if self.stamps is None:
            return self.known[lo[0]:hi[0], lo[1]:hi[1]]
        edges = [self.origin[k] + self.cell * np.arange(lo[k], hi[k] + 1) - start[k] for k in (0, 1)]
        far = [np.maximum(np.abs(e[:-1]), np.abs(e[1:])) for e in edges]
        lever = np.hypot(far[0][:, None], far[1][None, :]) * (1 + 1e-12)
        return self.stamps.usable(lo, hi, reading, lever, self.bounds.odometry, self.clock if until is None else until,
                                  self.bounds.obstacle_speed)

    def free_returns(self, points: np.ndarray, reading: float, time: float, lever: float, slack: float
                     ) -> tuple[np.ndarray, np.ndarray]:
        """Which returns (``points``, (k, 2) m, recorded at odometer ``reading`` and ``time``) lie where the map
        holds free space: no obstacle within the bounds can be there (rawsafe.core.moving).  ``lever`` (m) bounds
        the distance of the returns and of the cells from the scan's position, ``slack`` (m) the range error and
        rounding.  Exact: within ``slack`` of a known cell; map-frame bounds: the disc of the scan margin plus
        ``slack`` about it inside known cells (``slack`` holds the range error); odometry or moving obstacles:
        inside a cell whose latest evidence in some band, grown by its margin, holds the ball of the drift (over
        the age, D and its inverse: one more position term), V times the age and ``slack`` about the return.
        Also each return's cell index."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        ij = np.floor((p - self.origin) / self.cell).astype(np.int64)
        inside = (ij >= 0).all(axis=1) & (ij < self.known.shape).all(axis=1)
        if self.stamps is not None:
            depth = np.minimum(p - (self.origin + self.cell * ij), self.origin + self.cell * (ij + 1) - p).min(axis=1)
            out = np.zeros(len(p), dtype=bool)
            drift = self.bounds.odometry
            for band, mu in enumerate(self.stamps.bands):
                stamp, stamped_at = (np.full(len(p), -np.inf) for _ in range(2))
                stamp[inside] = self.stamps.readings(band, ij[inside, 0], ij[inside, 1])
                stamped_at[inside] = self.stamps.readings(band, ij[inside, 0], ij[inside, 1], 1)
                age = np.abs(reading - stamp)
                longer = lever if drift is None else lever + drift.jump_m(age[np.isfinite(age)].max(initial=0.0))
                reach = evidence_reach(drift, self.bounds.obstacle_speed, age, np.abs(time - stamped_at), longer)
                out |= inside & (reach + slack <= mu + np.maximum(depth, 0.0))
            return out, ij
        if not self.bounds.exact:           # the true return lies within the bounds of the recorded one
            return _deep_in_known(self, p, self.bounds.scan_margin(0.0, lever) + slack), ij
        out = np.zeros(len(p), dtype=bool)
        for dx in (-slack, slack):          # every cell within the slack of the return
            for dy in (-slack, slack):
                c = np.floor((p + (dx, dy) - self.origin) / self.cell).astype(np.int64)
                ok = (c >= 0).all(axis=1) & (c < self.known.shape).all(axis=1)
                near = np.zeros(len(p), dtype=bool)
                near[ok] = self.known[c[ok, 0], c[ok, 1]]
                ij[near & ~out] = c[near & ~out]
                out |= near
        return out, ij

    def world_change(self, sensor: np.ndarray, heading: float, ray_angles: np.ndarray, ranges: np.ndarray,
                     max_range: float, sensor_offset_m: float, region: tuple[np.ndarray, float],
                     odometer: float | None = None, time: float | None = None) -> str:
        """Why a scan (as for :meth:`add_scan`, at ``odometer`` m and ``time`` s, by default the current ones),
        before it is added, contradicts the map: a return (0 < range <= max_range) where the map holds free space
        (:meth:`free_returns`) or, in a static world, inside the free disc ``region`` (centre, radius m) the map
        started from by more than the return's error; "" when none does (rawsafe.core.moving)."""
        hit, p = scan_returns(sensor, heading, ray_angles, ranges, max_range)
        if not hit.any():
            return ""
        reading = self.odometer if odometer is None else float(odometer)
        lever = abs(float(sensor_offset_m)) + float(max_range)
        free, ij = self.free_returns(p, reading, self.clock if time is None else float(time), lever,
                                     self.bounds.range_m + HIT_TOLERANCE_M)
        speed = self.bounds.obstacle_speed
        in_disc = np.zeros(len(p), dtype=bool) if speed else self.in_region(p, region, reading, lever)
        if not (free | in_disc).any():
            return ""
        k = int(np.flatnonzero(free | in_disc)[0])
        where = (f"inside the disc the map started from (radius {float(region[1])!r} m about "
                 f"{tuple(np.asarray(region[0], float).tolist())!r})" if in_disc[k] else
                 f"in cell {tuple(ij[k].tolist())}, which the map holds free")
        return (f"the world contradicts the map: ray {int(np.flatnonzero(hit)[k])} (of {int((free | in_disc).sum())}) "
                f"returns at {tuple(p[k].tolist())}, {where} "
                + (f"of anything moving at <= {speed!r} m/s" if speed else "(the static world assumed)"))

    def in_region(self, points: np.ndarray, region: tuple[np.ndarray, float], reading: float, lever: float
                  ) -> np.ndarray:
        """Mask: returns (``points`` m, at odometer ``reading``) inside the free disc ``region`` (centre, radius m)
        by more than their error: the drift since the disc's reading 0 (odometry) or the scan margin (map-frame
        bounds) at ``lever`` m, the range error and HIT_TOLERANCE_M."""
        b = self.bounds
        if b.odometry is not None:
            t = float(b.odometry.margin(reading, lever)) + b.range_m
        elif not b.exact:
            t = b.scan_margin(0.0, lever) + b.range_m
        else:
            t = 0.0
        centre, radius = np.asarray(region[0], float), float(region[1])
        return np.hypot(*(np.asarray(points, float).reshape(-1, 2) - centre).T) < radius - t - HIT_TOLERANCE_M

    def clear_duration(self, footprint: Footprint, motions: Sequence[Motion], t_max: float,
                       resolution: float = CLEAR_RESOLUTION_M, until: float | None = None
                       ) -> tuple[float, list[Motion], Check]:
        """The longest prefix (s at 1 m/s, <= t_max) of ``motions`` whose swept region lies in known-free
        cells, to ``resolution`` metres (exact decisions; prefixes of a clear motion are clear), the
        truncated motions and their ``motion_in_known_free`` check (with moving obstacles, as the cells are at
        ``until``, s, for every prefix)."""
        total = min(t_max, sum(m.length for m in motions))
        kept = prefix(motions, total)
        check = self.motion_clear(footprint, kept, until=until)
        if check.passed:
            return total, kept, check
        lo, hi = 0.0, total
        best = (0.0, prefix(motions, 0.0), self.motion_clear(footprint, prefix(motions, 0.0), until=until))
        if not best[2].passed:
            return 0.0, best[1], best[2]
        while hi - lo > resolution:
            mid = 0.5 * (lo + hi)
            trial = prefix(motions, mid)
            c = self.motion_clear(footprint, trial, until=until)
            if c.passed:
                lo, best = mid, (mid, trial, c)
            else:
                hi = mid
        return best




def scan_returns(sensor: np.ndarray, heading: float, ray_angles: np.ndarray, ranges: np.ndarray, max_range: float
                 ) -> tuple[np.ndarray, np.ndarray]:
    """A scan's returns: the mask of its rays with 0 < range <= ``max_range`` and their points (m), from
    ``sensor`` (m) looking along ``heading`` (rad), rays at ``ray_angles`` (rad about it)."""
    rho, angles = np.asarray(ranges, float).ravel(), np.asarray(ray_angles, float).ravel()
    hit = (rho > 0) & (rho <= max_range)
    bearing = heading + angles[hit]
    return hit, np.asarray(sensor, float).reshape(2) + rho[hit, None] * np.stack([np.cos(bearing), np.sin(bearing)], 1)


def _deep_in_known(known: KnownFree, p: np.ndarray, t: float) -> np.ndarray:
    """Mask: every cell meeting the square [p - t, p + t] is known free (so is the disc B(p, t))."""
    h, origin = known.cell, known.origin
    lo = np.floor((p - t - origin) / h).astype(np.int64)
    hi = np.floor((p + t - origin) / h).astype(np.int64)
    inside = (lo >= 0).all(axis=1) & (hi < known.known.shape).all(axis=1)
    out = inside.copy()
    for a in range(int((hi - lo)[:, 0].max(initial=0)) + 1):
        for b in range(int((hi - lo)[:, 1].max(initial=0)) + 1):
            c = np.minimum(lo + (a, b), hi)
            c[~inside] = 0
            out &= known.known[c[:, 0], c[:, 1]]
    return out


def _sector_box(sensor: np.ndarray, a0: float, a1: float, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """A box (lo, hi; m) holding the disc sector of ``radius`` about ``sensor`` between the bearings a0 <= a1
    (rad, a1 - a0 < 2 pi): the sensor, the arc's ends and the axis directions between them, widened by MARGIN_M
    (far above the rounding of cos and sin)."""
    quarter = math.pi / 2
    angles = [a0, a1] + [k * quarter for k in range(math.ceil(a0 / quarter), math.floor(a1 / quarter) + 1)]
    pts = np.vstack([sensor, sensor + radius * np.stack([np.cos(angles), np.sin(angles)], 1)])
    return pts.min(axis=0) - MARGIN_M, pts.max(axis=0) + MARGIN_M


def _range_min(values: np.ndarray, first: np.ndarray, last: np.ndarray) -> np.ndarray:
    """min(values[first_k : last_k + 1]) for every k (inf where last_k < first_k), by a sparse table:
    row l holds the minima of the windows of 2^l values, and a range is covered by two such windows."""
    table = [np.asarray(values, dtype=float)]
    while 2 ** len(table) <= len(values):
        prev, step = table[-1], 2 ** (len(table) - 1)
        table.append(np.minimum(prev[:-step], prev[step:]))
    count = last - first + 1
    level = np.zeros(len(first), dtype=int)
    for lv in range(1, len(table)):
        level[count >= 2 ** lv] = lv
    out = np.full(len(first), np.inf)
    for lv, row in enumerate(table):
        sel = np.flatnonzero((level == lv) & (count >= 1))
        if len(sel):
            out[sel] = np.minimum(row[first[sel]], row[last[sel] - 2 ** lv + 1])
    return out


def _separation(points: np.ndarray, lower_left: np.ndarray, h: float) -> float:
    """A lower bound (m) of the distance between the points' box and squares (k, 2 lower-left corners)."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    gap = np.maximum(lower_left - hi, lo - (lower_left + h)).max(axis=1)
    return float(max(gap.min(), 0.0)) if len(gap) else math.inf


def _to_float(v: Fraction) -> float:
    """The nearest double (correctly rounded); +-inf beyond the range."""
    try:
        return float(v)
    except OverflowError:
        return math.inf if v > 0 else -math.inf


def _meets(pqr: tuple, x0: Fraction, y0: Fraction, h: Fraction) -> bool:
    """Does the closed square [x0, x0 + h] x [y0, y0 + h] meet {f <= 0}?  Exact: the centre in it, or f <= 0
    somewhere on an edge (f is convex: its minimum on the square is at the centre or on the boundary)."""
    P, q, r = pqr
    x1, y1 = x0 + h, y0 + h
    (p11, p12), (_, p22) = P
    det = exact.det2(p11, p12, p22)
    cx = -(p22 * q[0] - p12 * q[1]) / (2 * det)
    cy = -(p11 * q[1] - p12 * q[0]) / (2 * det)
    if x0 <= cx <= x1 and y0 <= cy <= y1:
        return True
    for w, d in (((x0, y0), (h, 0)), ((x0, y1), (h, 0)), ((x0, y0), (0, h)), ((x1, y0), (0, h))):
        a, b, c0 = exact.line_coefficients(P, q, r, w, d)
        if b >= 0:
            low = c0
        elif -b >= 2 * a:
            low = a + b + c0
        else:
            low = c0 - b * b / (4 * a)
        if low <= 0:
            return True
    return False
