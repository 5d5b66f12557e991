"""The command shield: the last thing between someone else's controller and the motors (untrusted glue around
the trusted known-free check).

Each cycle the robot's lidar scan goes in (:meth:`Shield.add_scan`) and the controller's proposed command
(v m/s, w rad/s, held for dt s) comes out as the command to send (:meth:`Shield.filter`): the proposal itself
when the motion the plant executes for it sweeps only cells the scans have shown free, else the same
command slowed down (v and w scaled by one factor, the largest that is certified), else a certified turn on
the spot (w alone, slowed if need be), else stop.  Every command it lets through is certified exactly by
:meth:`rawsafe.core.known_free.KnownFree.motion_clear` on the very motion the plant executes -- the same
known-free map, sensor assumption and swept-region check as the sound planner -- and recorded in an
episode log that ``rawsafe verify`` certifies (the planner's :class:`~rawsafe.io.EpisodeLog`).

**The plant** -- what the robot executes for a command held for dt (``plant``):

* ``"arc"``: the exact unicycle (x' = v cos theta, y' = v sin theta, theta' = w): a line (w = 0), a turn on
  the spot (v = 0) or an arc of radius |v / w|;
* ``"line-then-turn"``: a line of v dt along the current heading, then a turn on the spot by w dt (IR-SIM's
  differential-drive step, and any simulator integrating with one explicit Euler step).

**What it assumes** (stated in the log): the start region is free, the obstacles meet the sensor assumption
S, each scan is taken where the robot is, and the plant executes the sent command exactly -- or, with error
``bounds`` (rawsafe.core.bounds.ErrorBounds: pose, range and path-tracking errors), that the truth is within
them: scans are believed only that far inside their free sectors, bodies are grown for every motion, and a
call may give a re-localised pose up to the jump the bounds allow from where the last certified motion ended
(recorded as such; the verifier checks it).  Without bounds the pose given with each call must be that end
(to POSE_TOLERANCE: the plant's own float integration).  A larger difference stops the shield for good,
saying why.  Braking (``bounds.decel``, the "arc" plant): every command let through leaves its stopping motion
in known-free space, so the robot stays safe if the shield is never called again.  Latency
(``bounds.latency``): a command takes effect that long after its scan; the last one drives meanwhile and is
certified and recorded with it (a stop drives it too).

**Odometry** (``bounds.odometry``, rawsafe.core.drift): give the shield the odometry's pose (``/odom``), not the
localiser's.  Scans are placed at it, each remembers the odometer reading (the travel of every motion the shield
let through), and each motion counts a scan's evidence only with the margin the drift since allows; a pose may
differ from where the last motion ended by the drift over it plus tracking, and the poses given while nothing
is driven must lie within the drift at standstill of each other.  The localiser's pose (``map_pose``) is only
recorded.

**People and other robots** (rawsafe.core.moving).  Every scan is first tested against the map: a return where
the map holds free space (beyond what the stated errors explain) means the world has changed.  In a static world
(the default) the shield stops in that cycle, recording why ("the world contradicts the map: ray ... returns at
..."), and lets nothing through afterwards -- or, with ``on_change="rebuild"``, starts a new map from that scan
and the body's disc (``start_region_radius`` about the pose, assumed free again and recorded).  With
``bounds.obstacle_speed`` V anything may move at up to V: evidence ages with time (the shield's clock, the sum
of the ``dt`` of its calls), and each command is let through only if the robot, braking, is at rest before
anything moving at V can reach any cell it sweeps (passive safety); a return that V cannot explain stops it as
above.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .core.bounds import EXACT, ErrorBounds
from .core.checks import Check
from .core.episode import STATUSES
from .core.footprint import Footprint, Pose
from .core.known_free import KnownFree, SensorAssumption, scan_returns
from .core.motion import ArcMotion, LineMotion, Motion, TurnMotion
from .core.moving import rest_by
from .core.validate import as_scalar, require_type
from .errors import InvalidArgument
from .io.episode_log import EpisodeLog, Signer
from .planning.sensing import Lidar, NoReturn
from .tolerances import MIN_TURNING_RADIUS_M

PLANTS = ("arc", "line-then-turn")
#: what the shield does when a scan contradicts its map
ON_CHANGE = ("stop", "rebuild")
#: the pose given with a call may differ from the end of the last certified motion by this much (m, rad): the
#: plant's own float integration of the same motion (IR-SIM's differs in the last bits)
POSE_TOLERANCE = 1e-9
#: a velocity this small (m/s, rad/s) counts as zero
ZERO_VELOCITY = 1e-12
#: scale factors are searched to this resolution
SCALE_RESOLUTION = 1 / 64
#: the known-free grid reaches this far (m) about the start, unless ``extent`` is given
DEFAULT_REACH_M = 50.0


@dataclass(frozen=True)
class ShieldStatus:
    """Where the shield stands: ``lost`` (stopped for good: a pose the bounds cannot explain; ``reason`` says
    which), ``stopped`` (its last decision was a stop), ``stuck`` (lost, the world changed, or no command at all
    -- a slow line or turn either way -- would be certified from here until a scan shows more),
    ``stops_in_a_row``, the ``reason`` of the last stop ("" if it did not stop) and ``world_changed`` (a scan
    contradicted the map and the shield stopped for good, ``on_change="stop"``)."""

    lost: bool
    stopped: bool
    stuck: bool
    stops_in_a_row: int
    reason: str
    world_changed: bool = False


@dataclass(frozen=True)
class Decision:
    """What the shield lets through: the command to send (``v`` m/s, ``w`` rad/s for ``dt`` s), the ``action``
    ("pass": the proposal; "slow": the proposal scaled by ``scale``; "turn": its turn alone; "stop"), the
    motions the plant executes for it, the known-free check that certifies them (``check.passed``; for a stop
    it says whether the robot is inside known-free space at all), and why it is not the proposal."""

    v: float
    w: float
    dt: float
    action: str
    scale: float
    motions: tuple[Motion, ...]
    check: Check
    reason: str = ""

    @property
    def certified(self) -> bool:
        return self.check.passed


class Shield:
    """A command shield for a robot with ``footprint``, ``lidar`` and a ``plant``, starting at ``start``.

    ``start_region_radius`` (m): the disc about the start assumed free (default the footprint's circumradius
    plus two cells: the cells the body touches must lie in it, since a scan marks no cell at the sensor;
    under ``bounds`` the body's growth too, and at least the distance within which a cell grown by the scan
    margin spans more than 30 deg from the sensor);
    ``assumption`` the sensor assumption S (default 20 deg, 5 cm); ``cell`` (m) the known-free grid's cell,
    ``extent`` (x0, y0, x1, y1 in m) its extent (default the start +- 50 m); ``no_return`` what a ray without
    a return means (``"unknown"`` by default, the cautious reading; ``"free"``: nothing within range_max);
    ``kinematics`` "diff-drive" (any command) or "car" (turns on the spot refused, arcs of at least
    ``turning_radius``); ``limits`` (v_min, v_max m/s, w_min, w_max rad/s) the plant's velocity limits, to
    which a proposal is clipped before it is certified (a plant that clips a command executes another motion
    than the one certified); ``on_change`` what it does when a scan contradicts its map (``"stop"`` for good, or
    ``"rebuild"`` from that scan; module docstring); ``log`` receives the episode log's lines (bytes), signed
    with ``signer`` (rawsafe.signing.Signer) when given.

    Examples
    --------
    >>> import math
    >>> from rawsafe import Footprint, Lidar, Pose, Shield
    >>> lidar = Lidar(angle_min=-math.pi, angle_increment=math.radians(0.5), count=720, range_max=4.0)
    >>> shield = Shield(Footprint.rectangle(0.4, 0.3, 0.2), lidar, Pose(0.0, 0.0, 0.0), no_return="free")
    >>> shield.add_scan([math.inf] * 720, Pose(0.0, 0.0, 0.0))        # nothing within 4 m
    >>> d = shield.filter(0.5, 0.0, 0.1, Pose(0.0, 0.0, 0.0))
    >>> d.action, d.v, d.certified
    ('pass', 0.5, True)
    """

    def __init__(self, footprint: Footprint, lidar: Lidar, start: Pose, *, plant: str = "arc",
                 kinematics: str = "diff-drive", turning_radius: float = MIN_TURNING_RADIUS_M,
                 start_region_radius: float | None = None, assumption: SensorAssumption | None = None,
                 cell: float = 0.1, extent: Sequence[float] | None = None, no_return: NoReturn | str = "unknown",
                 limits: Sequence[float] | None = None, goal: Sequence[float] | None = None,
                 goal_tolerance: float = 0.5,
                 log: Callable[[bytes], None] | None = None, signer: Signer | None = None,
                 policy: str = "shielded controller", bounds: ErrorBounds = EXACT, on_change: str = "stop") -> None:
        require_type(footprint, Footprint, "footprint")
        require_type(lidar, Lidar, "lidar")
        require_type(start, Pose, "start")
        if plant not in PLANTS:
            raise InvalidArgument("plant", f"must be one of {list(PLANTS)}, got {plant!r}")
        if on_change not in ON_CHANGE:
            raise InvalidArgument("on_change", f"must be one of {list(ON_CHANGE)}, got {on_change!r}")
        self.on_change = on_change
        if kinematics not in ("diff-drive", "car"):
            raise InvalidArgument("kinematics", f"must be 'diff-drive' or 'car', got {kinematics!r}")
        self.footprint, self.lidar, self.plant, self.kinematics = footprint, lidar, plant, kinematics
        require_type(bounds, ErrorBounds, "bounds")
        if bounds.decel > 0 and plant != "arc":
            raise InvalidArgument("bounds.decel", "braking is certified for the \"arc\" plant (it brakes along the "
                                                  f"motion it executes); the {plant!r} plant's stop is not modelled")
        self.turning_radius = as_scalar(turning_radius, "turning_radius", low=MIN_TURNING_RADIUS_M, high=1e3)
        self.no_return = NoReturn(no_return)
        self.limits = None
        if limits is not None:
            if len(limits) != 4:
                raise InvalidArgument("limits", f"must be (v_min, v_max, w_min, w_max), got {limits!r}")
            lo_v, hi_v, lo_w, hi_w = (as_scalar(x, f"limits[{i}]", low=-1e3, high=1e3) for i, x in enumerate(limits))
            if not (lo_v <= 0 <= hi_v and lo_w <= 0 <= hi_w):
                raise InvalidArgument("limits", f"must bracket 0: v_min <= 0 <= v_max, w_min <= 0 <= w_max, got "
                                                f"{limits!r}")
            self.limits = (lo_v, hi_v, lo_w, hi_w)
        assumption = assumption or SensorAssumption()
        self.trusted_range = lidar.trusted(assumption.min_width)
        radius = _default_start_radius(footprint, lidar, self.trusted_range, cell, bounds) \
            if start_region_radius is None else as_scalar(start_region_radius, "start_region_radius", low=0.0, high=1e3)
        reach = DEFAULT_REACH_M
        box = tuple(extent) if extent is not None else (start.x - reach, start.y - reach, start.x + reach,
                                                         start.y + reach)
        cell = as_scalar(cell, "cell", low=0.0, low_open=True, high=10.0)
        bands = None if bounds.odometry is None or bounds.moving else \
            bounds.odometry.bands(footprint.circumradius, footprint.circumradius + 1.0)
        self._new_map = lambda: KnownFree(box, cell, assumption, bounds, bands)
        self.known = self._new_map()
        self.bounds, self._driven, self.relocalised = bounds, [], 0
        #: the disc (m) about the start assumed free
        self.start_region_radius = radius
        #: the odometer (m): the travel of every motion let through (rawsafe.core.drift; 0 without odometry bounds)
        self.odometer = 0.0
        #: the clock (s): the sum of the ``dt`` of every call so far; scans are stamped with it
        self.clock = 0.0
        #: why a scan contradicted the map ("" while none did; on_change="rebuild" clears it once rebuilt)
        self.changed = ""
        self._region, self._restart = (start.position, radius), None    # the disc the current map started from
        self._still: list[Pose] = [start]           # the poses given since the robot last moved
        self._last_stop, self._stops = "", 0
        self.latency, self._sent = bounds.latency, (0.0, 0.0)       # the last command sent (v, w)
        self.known.add_disc(start.position, radius)
        self.pose, self.lost, self.steps = start, "", 0
        self._scan: np.ndarray | None = None
        self._chain = EpisodeLog(log, signer=signer) if log is not None else None
        if self._chain:
            self._chain.header(mode="sound", policy=policy, footprint=footprint, start=start,
                               goal=list(goal) if goal is not None else [start.x, start.y],
                               goal_tolerance=goal_tolerance, known=self.known,
                               start_region=(start.position, radius), ray_angles=lidar.ray_angles,
                               max_range=self.trusted_range, full_circle=lidar.full_circle,
                               sensor_offset=lidar.offset[:2])

    # ------------------------------------------------------------------ scans
    def add_scan(self, ranges: Sequence[float], pose: Pose) -> None:
        """Add a scan (m per lidar ray, as the LaserScan lists them; inf, or anything >= range_max, for
        no return; below range_min a return too close to measure) taken at ``pose`` (the robot's, world frame;
        under odometry bounds the odometry's pose).
        The known-free map believes it up to the trusted range; the next :meth:`filter` call records it.  A scan
        taken away from where the last certified motion ended is not added (the shield has stopped for good)."""
        rho = np.asarray(ranges, dtype=float).ravel()
        n = len(self.lidar.ray_angles)
        if rho.size not in (n, self.lidar.count):
            raise InvalidArgument("ranges", f"must hold one range per ray ({self.lidar.count}), got {rho.size}")
        rho = rho[:n]                               # a full circle's repeated last ray left out
        if np.isnan(rho).any():
            raise InvalidArgument("ranges", "has NaN (a ray that measured nothing): give inf for no return")
        rho = np.where(rho >= self.lidar.range_max, np.inf, rho)
        rho = np.where(rho < self.lidar.range_min, 0.0, rho)          # too close: a return at the sensor
        if self.no_return == NoReturn.UNKNOWN:
            rho = np.where(np.isinf(rho), 0.0, rho)                    # a ray of length 0 shows nothing
        if not self._at(pose, "add_scan"):
            return
        if self._scan is not None:
            self._record([], "")                                       # the previous scan, without a motion
        origin, heading = self.lidar.sensor_pose(self.pose)
        offset = float(np.hypot(*self.lidar.offset[:2]))
        args = (origin, heading, self.lidar.ray_angles, rho, self.trusted_range)
        why = "" if self.changed else self.known.world_change(*args, offset, self._region, self.odometer, self.clock)
        self.known.add_scan(*args, self.lidar.full_circle, offset, self.odometer, self.clock)
        why = why or ("" if self.changed else self.known.vacated)
        if why and self.on_change == "rebuild":          # a new map: this scan and the body's disc, clear of it
            self._region = self._restart = (self.pose.position, self._clear_disc(origin, heading, rho))
            self.known = self._new_map()
            self.known.advance(self.odometer, self.clock)
            self.known.add_disc(*self._region)
            self.known.add_scan(*args, self.lidar.full_circle, offset, self.odometer, self.clock)
        elif why:
            self.changed = why
        self._scan = rho

    def _clear_disc(self, origin: np.ndarray, heading: float, rho: np.ndarray) -> float:
        """The radius (m) of the disc about the pose a rebuilt map assumes free: start_region_radius, less where
        this scan's returns lie nearer (the disc the verifier checks them against)."""
        _, p = scan_returns(origin, heading, self.lidar.ray_angles, rho, self.trusted_range)
        nearest = float(np.hypot(*(p - self.pose.position).T).min(initial=math.inf))
        return max(min(self.start_region_radius, nearest - 1e-6), 0.0)

    # ------------------------------------------------------------------ commands
    def filter(self, v: float, w: float, dt: float, pose: Pose, map_pose: Pose | None = None) -> Decision:
        """The command to send instead of (v m/s, w rad/s) held for ``dt`` s, at ``pose`` (see the module
        docstring; under odometry bounds the odometry's pose, and ``map_pose`` the localiser's, recorded only):
        the proposal, a certified slower one, a certified turn, or stop."""
        if map_pose is not None:
            require_type(map_pose, Pose, "map_pose")
        v = as_scalar(v, "v", low=-1e3, high=1e3)
        w = as_scalar(w, "w", low=-1e3, high=1e3)
        dt = as_scalar(dt, "dt", low=0.0, low_open=True, high=10.0)
        if not self.latency < dt:
            raise InvalidArgument("dt", f"must exceed the stated latency {self.latency!r} s (a command takes effect "
                                        f"that long after its scan), got {dt!r}")
        if not self._at(pose, "filter"):
            return self._stop(self.lost)
        if self.limits is not None:                 # what the plant would do with a command beyond its limits
            v = min(max(v, self.limits[0]), self.limits[1])
            w = min(max(w, self.limits[2]), self.limits[3])
        decision = self._decide(v, w, dt)
        rate = (decision.v, decision.w) if decision.action != "stop" else self._sent
        self._last_stop, self._stops = (decision.reason, self._stops + 1) if decision.action == "stop" else ("", 0)
        self._record(list(decision.motions), decision.reason, *rate, map_pose=map_pose)
        self._sent = (decision.v, decision.w)
        self.clock += dt
        self.known.advance(self.odometer, self.clock)
        if decision.motions:
            end = decision.motions[-1].end
            self.pose = Pose(end.x, end.y, math.remainder(end.theta, 2 * math.pi))
        return decision

    @property
    def status(self) -> ShieldStatus:
        """Why the shield stopped and whether it is stuck (see :class:`ShieldStatus`)."""
        stopped = bool(self.lost or self.changed) or self._stops > 0
        stuck = bool(self.lost or self.changed)
        if stopped and not stuck:           # probe the slowest line and turn either way over the last cycle
            probes = [(g * 0.05, 0.0) for g in (1, -1)] + ([(0.0, t * 0.05) for t in (1, -1)]
                                                          if self.kinematics == "diff-drive" else [])
            stuck = not any(self._clear(self._plant(self.pose, pv, pw, 1.0), pv, pw, 1.0).passed for pv, pw in probes)
        return ShieldStatus(bool(self.lost), stopped, stuck, self._stops, self.lost or self._last_stop,
                            bool(self.changed))

    def close(self, status: str = "stopped-safe", reason: str = "") -> None:
        """End the episode log with its final record (and, signed, its signature): ``status`` as the caller saw
        the episode end ("reached", "stopped-safe", "collided", ...; a collision must be closed as
        "collided": the verifier then reports the log's argument contradicted)."""
        if status not in STATUSES:
            raise InvalidArgument("status", f"must be one of {list(STATUSES)}, got {status!r}")
        if self._scan is not None:
            self._record([], "")
        if self._chain:
            self._chain.final(self.pose, status, reason or self.lost or self.changed,
                              time=self.clock if self.bounds.moving else None)
            self._chain = None

    # ------------------------------------------------------------------ internals
    def _decide(self, v: float, w: float, dt: float) -> Decision:
        if self.changed:
            return self._stop(f"{self.changed}: stopped for good (on_change=\"stop\")")
        refused = self._executable(v, w)
        if refused:
            return self._stop(refused)
        scale, found, check = self._largest_scale(v, w, dt)
        if scale == 1.0:
            return Decision(v, w, dt, "pass", 1.0, tuple(found[0]), found[1])
        if found is not None and scale > 0:
            return Decision(v * scale, w * scale, dt, "slow", scale, tuple(found[0]), found[1],
                            f"the proposal sweeps unknown space ({check.detail}); slowed to {scale:.3g} of it")
        if abs(w) > ZERO_VELOCITY and abs(v) > ZERO_VELOCITY and self.kinematics == "diff-drive":
            scale, found, _ = self._largest_scale(0.0, w, dt)
            if found is not None and scale > 0:
                return Decision(0.0, w * scale, dt, "turn", scale, tuple(found[0]), found[1],
                                f"no certified motion along the proposal ({check.detail}); its turn alone")
        return self._stop(f"no certified motion along the proposal ({check.detail})")

    def motions(self, v: float, w: float, dt: float) -> list[Motion]:
        """What the plant executes for (v, w) held for dt from the current pose."""
        return self._plant(self.pose, v, w, dt)

    def _lead(self) -> list[Motion]:
        """What the robot drives before a command sent now takes effect: the last one sent, for the latency."""
        v, w = self._sent
        if not self.latency > 0 or max(abs(v), abs(w)) <= ZERO_VELOCITY:
            return []
        return self._plant(self.pose, v, w, self.latency)

    def _plant(self, p: Pose, v: float, w: float, dt: float) -> list[Motion]:
        if self.plant == "line-then-turn":
            line = LineMotion(p, abs(v) * dt, 1 if v >= 0 else -1)
            if abs(w) <= ZERO_VELOCITY:
                return [line]
            return [line, TurnMotion(line.end, abs(w) * dt, 1 if w > 0 else -1)]
        if abs(w) <= ZERO_VELOCITY:
            return [LineMotion(p, abs(v) * dt, 1 if v >= 0 else -1)]
        if abs(v) <= ZERO_VELOCITY:
            return [TurnMotion(p, abs(w) * dt, 1 if w > 0 else -1)]
        gear = 1 if v > 0 else -1
        return [ArcMotion(p, abs(v) * dt, gear, (1 if w > 0 else -1) * gear, abs(v) / abs(w))]

    def _executable(self, v: float, w: float) -> str:
        """Why the plant cannot be told (v, w), or ""."""
        if abs(w) <= ZERO_VELOCITY or self.plant == "line-then-turn" and self.kinematics == "diff-drive":
            return ""
        radius = abs(v) / abs(w) if abs(v) > ZERO_VELOCITY else 0.0
        if self.kinematics == "car" and radius < self.turning_radius:
            return f"|v / w| = {radius:.3g} m is tighter than the car's turning radius {self.turning_radius:g} m"
        if 0.0 < radius < MIN_TURNING_RADIUS_M:
            return f"|v / w| = {radius:.3g} m: an arc tighter than {MIN_TURNING_RADIUS_M:g} m (send v = 0 to turn)"
        return ""

    def _largest_scale(self, v: float, w: float, dt: float
                       ) -> tuple[float, tuple[list[Motion], Check] | None, Check]:
        """The largest s in (0, 1] (to SCALE_RESOLUTION) whose command (s v, s w) over dt the plant executes
        inside known-free cells, with its motions and check (every answer certified on its own motions), and
        the check of the unscaled command; 0 when even s = SCALE_RESOLUTION is refused (then no s is tried:
        for the arc plant a longer command's motion contains the shorter one's).  The motions are those driven
        until the next call (see ``_command``)."""
        full, motions = self._command(v, w, dt)
        if full.passed:
            return 1.0, (motions, full), full
        check, motions = self._command(v * SCALE_RESOLUTION, w * SCALE_RESOLUTION, dt)
        if not check.passed:        # the shortest is refused: for the arc plant every longer one contains it
            return 0.0, None, full
        lo, hi, best = SCALE_RESOLUTION, 1.0, (motions, check)
        while hi - lo > SCALE_RESOLUTION:
            mid = 0.5 * (lo + hi)
            check, motions = self._command(v * mid, w * mid, dt)
            if check.passed:
                lo, best = mid, (motions, check)
            else:
                hi = mid
        return lo, best, full

    def _command(self, v: float, w: float, dt: float) -> tuple[Check, list[Motion]]:
        """A command's check and the motions driven until the next call.  With a latency the robot first drives
        the last command for it, then this one; this one holds until the next takes effect, a latency into the
        next cycle, so what is certified is the lead and this command for the whole dt (and its stopping motion),
        and what is driven until the next call is the lead and dt - latency of it."""
        lead = self._lead()
        start = lead[-1].end if lead else self.pose
        check = self._clear(lead + self._plant(start, v, w, dt), v, w, dt)
        return check, lead + self._plant(start, v, w, dt - self.latency)

    def _clear(self, motions: list[Motion], v: float, w: float, dt: float) -> Check:
        """The known-free check of ``motions`` (with their stopping motion from the command's speed, when the
        bounds state braking: what the log records and the verifier checks; with moving obstacles every cell
        they sweep as it will be when the robot is at rest -- the latency, dt, braking, and with a latency one
        more dt: a stop in the next cycle brakes from the end of the part it drives, and the verifier dates that
        from the next call); under error bounds also room at their end for the next call's re-localised pose (a
        check that fails there is returned failed: that command is not taken)."""
        speed = _speed(motions, v, w)
        stop = self.bounds.stopping_motion(motions[-1], speed)
        until = rest_by(self.clock, dt, self.latency, self.bounds.rest_time(speed), dt if self.latency > 0 else 0.0)
        check = self.known.motion_clear(self.footprint, motions + ([stop] if stop is not None else []), until=until)
        if not check.passed or self.bounds.exact:
            return check
        jump_m, jump_rad = self.bounds.jump(motions)
        room = jump_m + jump_rad * self.footprint.circumradius
        after = None if self.bounds.odometry is None else self.odometer + self.bounds.odometry.travel(motions)
        # room to re-localise is for the next call to find a motion, not for this one's safety: today's evidence
        rest = self.known.motion_clear(self.footprint, [LineMotion(motions[-1].end, 0.0)], extra=room, odometer=after,
                                       until=self.clock)
        return check if rest.passed else Check(check.name, False, -0.0, check.unit, True,
                                               f"no room at its end for the next pose's {room * 100:.3g} cm of drift "
                                               f"and tracking beyond the body ({rest.detail})")

    def _stop(self, reason: str) -> Decision:
        """Stop.  With a latency the last command still drives for it (certified by the call that sent it, which
        covered it and its stopping motion); those are the stop's motions."""
        lead = [] if self.lost else self._lead()
        until = rest_by(self.clock, 0.0, self.latency, self.bounds.rest_time(max(map(abs, self._sent))))
        check = self.known.motion_clear(self.footprint, lead or [LineMotion(self.pose, 0.0)], until=until)
        return Decision(0.0, 0.0, 0.0, "stop", 0.0, tuple(lead), check, reason)

    def _record(self, motions: list[Motion], note: str, v: float = 0.0, w: float = 0.0,
                map_pose: Pose | None = None) -> None:
        self._driven = motions
        if self._chain:
            ranges = self._scan if self._scan is not None else np.zeros(len(self.lidar.ray_angles))
            speed = _speed(motions, v, w) if motions and self.bounds.decel > 0 else None
            info = ({"note": note} if note else {}) | ({"map_pose": list(map_pose.as_tuple())} if map_pose else {})
            self._chain.step(self.pose, motions, ranges=ranges.tolist(), info=info, speed=speed,
                             odometer=self.odometer if self.bounds.odometry is not None else None,
                             time=self.clock if self.bounds.moving else None, restart=self._restart)
        self._restart = None
        if self.bounds.odometry is not None and motions:
            self.odometer += self.bounds.odometry.travel(motions)
            self.known.advance(self.odometer)
        self._scan = None
        self.steps += 1

    def _at(self, pose: Pose, where: str) -> bool:
        """Whether the given pose is where the last certified motion ended (to POSE_TOLERANCE) or, under error
        bounds, a re-localisation within the jump they allow from it (then the shield's pose is the given one);
        once it was neither, never again (``lost`` says why)."""
        require_type(pose, Pose, "pose")
        moved, turned = pose.gap(self.pose)
        gap = max(moved, turned)
        driven = [] if self._scan is not None else self._driven      # a pending scan is a step without motion
        if driven:
            self._still = []                        # a new standstill run starts at this pose
        jump_m, jump_rad = self.bounds.jump(driven)
        if gap > POSE_TOLERANCE and not self.lost and not self.bounds.exact \
                and moved <= jump_m and turned <= jump_rad and self._still_within(pose):
            if self._scan is not None:
                self._record([], "")                # the scan pending belongs to the pose before the jump
            self.pose, self.relocalised, self._driven = pose, self.relocalised + 1, []
            self._still.append(pose)
            return True
        if gap > POSE_TOLERANCE and not self.lost:
            self.lost = (f"{where}: the robot is at {pose.as_tuple()}, {gap:.3g} m/rad from where the certified "
                         f"motion ended ({self.pose.as_tuple()}) or from a pose given since it last moved: more "
                         f"than the stated bounds allow ({self.bounds.describe()}); stopped for good")
        if not self.lost:
            self._still.append(self.pose)
        return not self.lost

    def _still_within(self, pose: Pose) -> bool:
        """The pose lies within the bounds' standstill distance of every pose given since the robot last moved
        (one true pose; the verifier checks the same)."""
        far_m, far_rad = self.bounds.standstill
        return all(d <= far_m and turned <= far_rad for d, turned in (p.gap(pose) for p in self._still))


def _speed(motions: list[Motion], v: float, w: float) -> float:
    """The rate at the end of ``motions``: |w| (rad/s) after a turn on the spot, else |v| (m/s)."""
    return abs(w) if motions and isinstance(motions[-1], TurnMotion) else abs(v)


def _default_start_radius(footprint: Footprint, lidar: Lidar, trusted_range: float, cell: float,
                          bounds: ErrorBounds) -> float:
    """The start region the shield assumes free unless told: the body (grown under bounds) and two cells, and
    the near zone no scan marks -- a square of side s spans 30 deg or more within s / (sqrt 2 sin 15 deg) of
    the sensor, s the cell grown by the scan margin on each side."""
    body = footprint.circumradius + bounds.motion_margin(footprint.circumradius, 0.0) + 2 * cell
    if bounds.odometry is not None:         # its cells count grown by the first evidence band
        body += bounds.odometry.bands(footprint.circumradius, footprint.circumradius + 1.0)[0]
    if bounds.exact:
        return body
    offset, near = float(np.hypot(*lidar.offset[:2])), trusted_range
    for _ in range(8):                  # the margin grows with the distance: its fixed point, from above
        near = min(near, (cell + 2 * bounds.scan_margin(offset, near)) / (math.sqrt(2) * math.sin(math.radians(15))))
    return max(body, near + offset + cell)
