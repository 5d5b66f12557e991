"""The RAW loop (paper Algorithm 1) and the AWGS baseline, with every step recorded and checked.

Each cycle runs five named stages: **sense** (FOV ray casting; in sound mode the known-free map
grows) -> **filter** (SDP safety filter -> certified ellipse, feasible mask) -> **choose** (features,
policy -> waypoint) -> **path** (Reeds–Shepp path to it) -> **certify** (Delta-T and the motion
verdict from the monitor).  The robot acts only on a safe verdict; any doubt (infeasible SDP,
solver failure, no feasible waypoint, Delta-T = 0, a failed check) stops it with the reason.  A
ground-truth collision check of the real body against the real world judges every executed motion,
independently of what the robot sensed.

Decisions (docs/site/decisions.md): the heading at a waypoint is the bearing of the waypoint
from the robot; the goal itself is a candidate action when it lies in the FOV (and, for RAW, inside
the ellipse); grid points inside the body are never waypoints (the robot is already there); Delta-T
stops ``SHORT_OF_WAYPOINT_M`` short of a waypoint that is not the goal; AWGS drives
min(1 s, path - that) with no ellipse.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from ..core import exact
from ..core.certificate import certificate
from ..core.checks import Verdict, check_step, check_transition
from ..core.ellipse import Ellipse
from ..core.episode import MAX_GRID_CELLS
from ..core.footprint import Pose
from ..core.known_free import KnownFree, SensorAssumption
from ..core.motion import ArcMotion, LineMotion, Motion, TurnMotion, motion_to_dict, prefix
from ..core.motion_check import safe_duration
from ..errors import InfeasibleScene, InvalidArgument, SolverFailed
from ..filter.api import safety_filter
from ..filter.certify import scale_until_accepted
from ..filter.grid import FieldOfView
from ..filter.result import FilterResult
from ..filter.scene import LocalScene
from ..io.episode_log import EpisodeLog, Signer
from ..modes import Mode
from ..world import World, motion_collides, obstacle_distance, validate_start_goal
from ..world.assumption import sensor_assumption_violations
from ..world.walkers import Crowd, Walker
from .config import Kinematics, PlannerConfig, PolicyKind
from .maneuver import PROGRESS_M, ManeuverSearch
from .navigation import MemoryPolicy, NavigationMap
from .policy import LinearPolicy, features, shipped_policy
from .records import EpisodeResult, EpisodeStatus, StepRecord, Stopwatch
from .reeds_shepp import shortest_path
from .sensing import NoReturn, RangeScan, RangeSensor, Sensor, check_scan
from .simulated_error import ErrorModel, SimulatedError

#: Delta-T ends this far (m of path) short of a waypoint that is not the goal (paper Lemma 3).
SHORT_OF_WAYPOINT_M = 0.05
#: Scale factors tried on the world-frame ellipse when float rounding of the frame change fails a check.
WORLD_FRAME_SCALES = (1.0, 1.0 + 1e-7, 1.0 + 1e-4)
#: Sound mode: the known-free map spans the start +- min(steps * dt_max + FOV radius + this, KNOWN_FREE_MAX_M) and
#: the goal +- (FOV radius + this), never more than a log may ask the verifier for (MAX_GRID_CELLS).
KNOWN_FREE_PAD_M = 2.0
KNOWN_FREE_MAX_M = 150.0
#: under error bounds a motion ending this near (m and rad) an earlier cycle's start returns to it
RETURN_NEAR = 0.05
#: step-record fields the episode log keeps as ``info`` (recorded, not verified)
_LOGGED_INFO = ("step", "n_points", "waypoint", "dt", "ellipse", "solve", "timings_ms", "note", "known_free")
#: memory policy: the navigation map blocks cells whose centre lies within the body's circumradius plus this (m)
#: of a sensed obstacle point (routes the whole body clear; the monitor decides what it may actually do)
BLOCK_MARGIN_M = 0.1
#: the speed (m/s, rad/s) the planner's motions are driven at: its time budget is their length
PLANNER_SPEED = 1.0
#: under stated braking, the speeds it may drive a motion at (m/s, fastest first): slower near the unknown
PLANNER_SPEEDS = (1.0, 0.5, 0.25)
#: with moving obstacles: a cycle lasts its motion's length at its speed, and at least this (s: sensing and
#: planning), so the clock of a robot standing still runs too
CYCLE_MIN_S = 0.1
#: ... and drives at most this far (m): with moving obstacles a long cycle asks the world to hold still longer
MOVING_STEP_M = 0.1
#: ... and counts a step from this length (m; creeping near what it has not seen free)
MOVING_MIN_M = 0.01


@dataclass(frozen=True)
class Scan:
    """One cycle's sensing: per-ray ranges (m, inf = no hit) and the hit points in the robot frame."""

    ranges: np.ndarray
    points: np.ndarray


@dataclass(frozen=True)
class Filtered:
    """The filter stage: the robot-frame result, the world-frame ellipse Psi_t, the monitor's step and
    transition verdicts on it, the known-free check's note (sound mode), and the feasible mask over the grid
    (f(gamma_j) < 0 decided exactly on the result's ellipse: the filter's own mask is not trusted)."""

    result: FilterResult
    ellipse: Ellipse
    step: Verdict
    transition: Verdict | None
    note: str
    feasible: np.ndarray

    @property
    def safe(self) -> bool:
        return self.step.safe and (self.transition is None or self.transition.safe)

    def certificates(self) -> list[dict]:
        return [certificate(self.step)] + ([] if self.transition is None else [certificate(self.transition)])


@dataclass(frozen=True)
class Cycle:
    """The outcome of one planning cycle: its record, the certified motions to execute (empty when the
    robot stops), the world-frame ellipse they were certified in, and the stop reason ("" to move)."""

    record: StepRecord
    motions: tuple[Motion, ...]
    ellipse: Ellipse | None
    stop: str
    #: the scan's range per ray (m, inf: nothing within range), for the episode log
    ranges: np.ndarray


class _Stop(Exception):
    """A stage's fail-safe stop, with the reason and what the cycle had produced so far."""

    def __init__(self, reason: str, filtered: Filtered | None = None, note: str = "") -> None:
        super().__init__(reason)
        self.reason, self.filtered, self.note = reason, filtered, note


class Planner:
    """One episode's planning state: the world (sensed through the simulated sensor), the goal, the
    configuration, the policy, the FOV grid, the known-free map (sound mode, and the memory policy's map)
    and the motions driven so far.

    ``cycle(k, pose, previous_ellipse)`` runs one planning cycle from ``pose``; ``run_episode`` loops it.
    """

    def __init__(self, world: World, start: Pose, goal: object, config: PlannerConfig | None = None,
                 policy: LinearPolicy | None = None) -> None:
        cfg = config or PlannerConfig()
        self.world, self.config, self.policy = world, cfg, policy or shipped_policy()
        self.goal = np.array(goal, dtype=float).reshape(2)
        validate_start_goal(world, start, self.goal, cfg.footprint)
        self.sensor = RangeSensor(cfg.fov, cfg.sensor_resolution, cfg.lidar)
        self.read: Sensor = cfg.sensor or (lambda pose, k: self.sensor.read(world, pose, k))
        self.last_stamp: float | None = None
        self.solve = cfg.safety_filter or safety_filter
        self.grid = cfg.fov.grid()
        self.known: KnownFree | None = None
        self.nav: NavigationMap | None = None
        self.driven: list[list[Motion]] = []     # the certified motions of each cycle, for backing out
        #: the clock (s): this cycle's scan time (with moving obstacles its evidence ages with it)
        self.clock = 0.0
        self.visited: set[tuple[int, int, int]] = set()   # the poses cycles started at (_pose_key)
        self.started: list[Pose] = []                      # ... and the poses themselves
        if cfg.mode == Mode.SOUND or cfg.policy == PolicyKind.MEMORY:
            self.known = _known_free_map(world, start, self.goal, cfg, self.sensor.ray_angles)
            self.start_region = (start.position, cfg.start_region_radius)
        self.plan: list[Motion] = []              # the rest of a manoeuvre under way
        self.cramped = False                      # choosing without room for the next pose's error
        if cfg.policy == PolicyKind.MEMORY:
            self.nav = NavigationMap(self.known, start.position, self.goal,
                                     cfg.footprint.circumradius + BLOCK_MARGIN_M)
            drift = cfg.bounds.odometry if cfg.mode == Mode.SOUND else None
            self.memory = MemoryPolicy(drift.turn_radius_m if drift is not None else 0.0)
            self.maneuvers = ManeuverSearch(self.known, self.nav, cfg.footprint, None if cfg.kinematics ==
                                            Kinematics.DIFF_DRIVE else cfg.turning_radius)

    def retarget(self, goal: object) -> None:
        """Move the goal (m, the planning frame): under odometry bounds the planner plans in the odometry frame
        and the localiser places the map's goal in it anew each cycle.  The cost-to-go is recomputed when the
        goal changes coarse cell."""
        self.goal = np.array(goal, dtype=float).reshape(2)
        if self.nav is not None:
            self.nav.move_goal(self.goal)

    # ------------------------------------------------------------------ one cycle
    def cycle(self, k: int, pose: Pose, previous: Ellipse | None) -> Cycle:
        """One planning cycle from ``pose``; ``previous`` is Psi_{t-1} (world frame) or None.

        Every stage runs behind one guard: a stage's stop, and any exception an untrusted stage (or the
        monitor, on what it was given) raises, ends the cycle without a motion, the stage and cause named."""
        cfg, watch = self.config, Stopwatch()
        base = {"step": k, "pose": pose.as_tuple(), "n_points": 0, "timings_ms": watch.ms}
        filtered, note = None, ""
        ranges = np.zeros(len(self.sensor.ray_angles))      # a refused scan shows nothing
        try:
            with watch.stage("sensing"):
                scan = self.sense(pose, k)
            ranges, base["n_points"] = scan.ranges, len(scan.points)
            goal_local = pose.to_local(self.goal)[0]
            goal_in_fov = _in_fov(goal_local, cfg.fov)
            candidates = np.vstack([self.grid, goal_local[None]]) if goal_in_fov else self.grid
            feasible = np.ones(len(candidates), dtype=bool)
            if cfg.mode != Mode.AWGS:
                filtered = self.filter(pose, scan, goal_local, previous, watch)
                if filtered is not None:
                    feasible = filtered.feasible
                    if goal_in_fov:
                        feasible = np.append(feasible, filtered.result.ellipse(goal_local) < 0)
                    note = filtered.note
            order = self.choose(pose, scan, candidates, goal_local, feasible, watch)
            self.visited.add(_pose_key(pose))
            self.started.append(pose)
            waypoint, dt, executed, verdict, kf = self.first_certified(pose, candidates, order, goal_in_fov,
                                                                       filtered, watch)
            if not _chained(pose, executed):
                raise _Stop("the motion to drive does not start where the robot is (planner error)")
        except Exception as exc:  # fail safe on anything a stage raises
            stop = exc if isinstance(exc, _Stop) else \
                _Stop(f"{watch.failed or 'planning'} stage failed: {type(exc).__name__}: {exc}")
            filtered = stop.filtered or filtered
            rec = StepRecord(**base, waypoint=None, dt=0.0,
                             ellipse=None if filtered is None else filtered.ellipse.to_dict(),
                             solve=None if filtered is None else filtered.result.report.to_dict(), safe=False,
                             certificates=tuple(filtered.certificates()) if filtered else (),
                             note=stop.note or note)
            return Cycle(rec, (), None, stop.reason, ranges)
        certs = filtered.certificates() if filtered is not None else []
        if verdict is not None:
            certs.append(certificate(verdict))
        rec = StepRecord(**base, waypoint=waypoint, dt=dt,
                         ellipse=None if filtered is None else filtered.ellipse.to_dict(),
                         solve=None if filtered is None else filtered.result.report.to_dict(),
                         safe=True, certificates=tuple(certs), note=note,
                         known_free=None if kf is None else kf.to_dict(),
                         motions=tuple(motion_to_dict(m) for m in executed))
        self.driven.append(list(executed))
        return Cycle(rec, tuple(executed), None if filtered is None else filtered.ellipse, "", ranges)

    # ------------------------------------------------------------------ the stages
    def sense(self, pose: Pose, k: int = 0) -> Scan:
        """Read the sensor at ``pose`` (cycle ``k``), refuse a scan that breaks the contract
        (:func:`~rawsafe.planning.sensing.check_scan`: stale, other rays, wrong shape, NaN or negative
        ranges), add it to the known-free map (no return read as the scan states) and its hits to the
        navigation map."""
        raw = self.read(pose, k)
        try:
            ranges = check_scan(raw, self.sensor.ray_angles, self.last_stamp)
        except InvalidArgument as exc:
            raise _Stop(f"scan refused: {exc}") from None
        self.last_stamp = raw.stamp
        hits = np.asarray(raw.ranges, dtype=float).ravel()
        if self.config.mode == Mode.PAPER and raw.no_return == NoReturn.UNKNOWN and np.isinf(hits).any():
            raise _Stop(f"scan refused: {int(np.isinf(hits).sum())} rays without a return of unknown meaning (the "
                        "paper's argument needs every obstacle in the FOV sensed)")
        if self.known is not None:
            origin, heading = self.sensor.lidar.sensor_pose(pose)
            offset = float(np.hypot(*self.sensor.lidar.offset[:2]))
            changed = self.config.mode == Mode.SOUND and \
                self.known.world_change(origin, heading, self.sensor.ray_angles, ranges, self.config.trusted_range,
                                        offset, self.start_region)
            self.known.add_scan(origin, heading, self.sensor.ray_angles, ranges, self.config.trusted_range,
                                self.sensor.lidar.full_circle, offset)
            changed = changed or self.config.mode == Mode.SOUND and self.known.vacated
            if changed:                 # the map's static world is false here: nothing is certified from it
                raise _Stop(f"{changed}: stopped")
        scan = Scan(ranges, self.sensor.points(pose, hits))
        if self.nav is not None:
            if self.config.bounds.moving:       # things move: the way is blocked where the last scan says
                self.nav.hits[:] = False
            self.nav.add_hits(pose.to_world(scan.points))
            self.nav.visit(pose.position)
        return scan

    def filter(self, pose: Pose, scan: Scan, goal_local: np.ndarray, previous: Ellipse | None,
               watch: Stopwatch) -> Filtered | None:
        """The SDP on the sensed points, the ellipse moved to the world frame, and the monitor's step and
        transition verdicts there.  In paper mode the robot moves only inside that ellipse, so any failure
        stops it; in sound mode the ellipse only ranks waypoints (the known-free check certifies the
        motion), so a failure leaves every waypoint in play (None)."""
        cfg = self.config
        with watch.stage("sdp"):
            warm = in_frame(previous, pose) if cfg.warm_start and previous is not None else None
            t0 = time.perf_counter()
            try:
                res = self.solve(LocalScene(cfg.footprint, scan.points, self.grid, goal_local),
                                 backend=cfg.backend, warm_start=warm)
                late = cfg.solver_deadline is not None and time.perf_counter() - t0 > cfg.solver_deadline
                if late:
                    raise SolverFailed(f"no answer within the solver deadline of {cfg.solver_deadline:g} s")
            except (InfeasibleScene, SolverFailed) as exc:
                if cfg.mode == Mode.SOUND:
                    return None
                raise _Stop(f"{type(exc).__name__}: {exc}") from None
            if not isinstance(res, FilterResult) or not isinstance(res.ellipse, Ellipse):
                raise _Stop(f"the safety filter returned a {type(res).__name__}, not a FilterResult with an Ellipse")
        with watch.stage("monitor"):
            ellipse, step_v = _world_frame(res.ellipse, pose, cfg, pose.to_world(scan.points))
            transition = None
            if previous is not None and cfg.mode == Mode.PAPER:
                transition = check_transition(previous, ellipse, cfg.footprint, pose)
        feasible = exact.quadric_sign(res.ellipse.P, res.ellipse.q, res.ellipse.r, self.grid, 0.0)[1] < 0
        filtered = Filtered(res, ellipse, step_v, transition, "", feasible)
        if not filtered.safe:
            if cfg.mode == Mode.SOUND:
                return None
            raise _Stop("monitor rejected the ellipse in the world frame", filtered)
        return filtered

    def choose(self, pose: Pose, scan: Scan, candidates: np.ndarray, goal_local: np.ndarray,
               feasible: np.ndarray, watch: Stopwatch) -> np.ndarray:
        """Candidate indices to try, best first: the paper's agent's single greedy choice among the feasible
        ones, or the memory policy's ranking (feasible ones first).  Candidates inside the body (the grid
        starts at 0.2 m, inside the 1 x 1 m body) are never waypoints: the robot is there already."""
        cfg = self.config
        feasible = feasible & ~cfg.footprint.contains(candidates)
        if cfg.policy == PolicyKind.PAPER:
            with watch.stage("features"):
                phi = features(candidates, scan.points, goal_local, cfg.fov.radius)
            with watch.stage("policy"):
                j = self.policy.choose(phi, feasible)
            if j is None:
                raise _Stop("no feasible waypoint")
            if isinstance(j, bool) or not isinstance(j, (int, np.integer)) or not 0 <= j < len(candidates) \
                    or not feasible[j]:
                raise _Stop(f"the policy chose {j!r}, not one of the {int(feasible.sum())} feasible waypoints")
            return np.array([j])
        with watch.stage("policy"):
            order = self.memory.rank(self.nav, pose.to_world(candidates), pose.position, pose.theta, feasible).order
        if cfg.mode == Mode.PAPER:          # the robot moves only inside the ellipse: no waypoint outside it
            order = order[feasible[order]]
        if not len(order):
            raise _Stop("no waypoint has a finite cost-to-go: no route to the goal in what the robot has seen")
        return order[:cfg.candidates]

    def first_certified(self, pose: Pose, candidates: np.ndarray, order: np.ndarray, goal_in_fov: bool,
                        filtered: Filtered | None, watch: Stopwatch):
        """The certified motion to drive (:meth:`_choose`); under error bounds, when no choice leaves the room
        the bounds' next pose may need, the choice again without that room (the next cycle starts wherever the
        robot then is: a certified motion still, only not one certain to leave another)."""
        if self.config.bounds.exact:
            return self._choose(pose, candidates, order, goal_in_fov, filtered, watch)
        plan, driven = list(self.plan), [list(d) for d in self.driven]
        try:
            return self._choose(pose, candidates, order, goal_in_fov, filtered, watch)
        except _Stop:
            self.plan, self.driven, self.cramped = plan, driven, True
            try:
                return self._choose(pose, candidates, order, goal_in_fov, filtered, watch)
            finally:
                self.cramped = False

    def _choose(self, pose: Pose, candidates: np.ndarray, order: np.ndarray, goal_in_fov: bool,
                filtered: Filtered | None, watch: Stopwatch):
        """The certified motion to drive.  The paper's agent offers one waypoint.  The memory policy, in turn:
        the rest of a manoeuvre under way; of the ranked waypoints' paths, the certified prefix (at least
        ``min_step``, or reaching the goal) ending where the map values least, if that makes progress; a
        manoeuvre (:mod:`rawsafe.planning.maneuver`); that waypoint prefix even without progress; a motion
        primitive; backing out along the last driven motion.  Returns (waypoint, dt, motions, ellipse
        verdict or None, known-free check or None)."""
        cfg = self.config
        if self.plan and not _chained(pose, self.plan):     # re-localised since: the plan starts elsewhere
            self.plan = []
        if self.plan:
            found = self._certified(self.plan, filtered, watch)
            self.plan = _rest_of_plan(self.plan, found[2]) if found is not None else []
            if found is not None:
                return found
        best, best_key = None, (True, (math.inf, math.inf))   # (returns to an earlier pose, value, rank)
        for rank, j in enumerate(order):
            is_goal = goal_in_fov and j == len(candidates) - 1
            waypoint, motions, budget = self.path(pose, candidates[j], is_goal, watch)
            if motions is None:
                continue
            with watch.stage("delta_t"):
                dt, executed, verdict, kf = self.certify(motions, budget, filtered)
            if self.nav is None:            # the paper's agent: its one waypoint, down to paper_min_step
                if dt >= cfg.paper_min_step:
                    return waypoint, dt, executed, verdict, kf
                if dt > 0:
                    raise _Stop(f"Delta-T = {dt:.2g} s is below paper_min_step = {cfg.paper_min_step:g} m "
                                "(creeping toward an obstacle)")
                continue
            if not (dt > 0 and dt >= min(cfg.min_step, budget, MOVING_MIN_M if cfg.bounds.moving else math.inf)):
                continue
            value = (-math.inf, rank) if is_goal and dt >= budget else (self._value(executed[-1].end), rank)
            key = (self._returns(executed), value)
            if key < best_key:
                best, best_key = (waypoint, dt, executed, verdict, kf), key
        if self.nav is None:
            raise _Stop("no safe motion (Delta-T = 0)")
        now = self._value(pose)
        if best is not None and not best_key[0] and best_key[1][0] < now - PROGRESS_M:
            return self._finish_turn(best)
        with watch.stage("policy"):
            plan = self.maneuvers.plan(pose)
        if plan:
            found = self._certified(plan, filtered, watch)
            if found is not None:
                self.plan = _rest_of_plan(plan, found[2])
                return found
        if best is not None and not best_key[0]:
            return self._finish_turn(best)
        waypoint_best = best
        for m in self.primitives(pose):
            found = self._certified([m], filtered, watch)
            if found is not None:
                key = (self._returns(found[2]), (self._value(found[2][-1].end), 0))
                if key < best_key:
                    best, best_key = found, key
        if best is not None:
            return self._finish_turn(best) if best is waypoint_best else best
        if self.driven:
            self.nav.mark_stuck(pose.position)
            found = self._certified(_backwards(self.driven.pop(), pose), filtered, watch)
            if found is not None:
                return found
        raise _Stop(f"no certified motion toward any of the {len(order)} best waypoints, no manoeuvre, no way back")

    def _returns(self, motions: list[Motion]) -> bool:
        """The motions end where an earlier cycle started (to the millimetre and milliradian): the robot would
        go round in a loop it has driven before (a diff-drive base turning back and forth between two headings
        in a tight spot).  Such a choice is taken only when every other choice does the same.  Under error bounds
        the robot never comes back exactly: within the next pose's error, and at least RETURN_NEAR, counts."""
        end = motions[-1].end
        if self.config.bounds.exact:
            return _pose_key(end) in self.visited
        near_m, near_rad = (max(e, RETURN_NEAR) for e in self.config.bounds.jump(motions))
        return any(d <= near_m and turned <= near_rad for d, turned in (p.gap(end) for p in self.started))

    def _finish_turn(self, found):
        """A differential-drive base that turned only part of the way to its waypoint keeps turning to it next
        cycle (its turn and line become the plan, certified afresh then), rather than choosing anew half-turned
        -- which made it turn back and forth in tight spots."""
        waypoint, _, executed = found[:3]
        if self.config.kinematics == Kinematics.DIFF_DRIVE and isinstance(executed[-1], TurnMotion):
            end = executed[-1].end
            self.plan = _turn_then_drive(end, end.to_local(np.array([waypoint[:2]]))[0])
        return found

    def _value(self, pose: Pose) -> float:
        """What the memory policy's map says a pose is worth (m; lower is better), heading included."""
        return float(self.maneuvers.value(np.array([pose.as_tuple()]))[0])

    def _certified(self, motions: list[Motion], filtered: Filtered | None, watch: Stopwatch):
        """The certified prefix (at most dt_max, at least min_step) of ``motions``, as first_certified returns
        it, or None."""
        cfg = self.config
        with watch.stage("delta_t"):
            dt, executed, verdict, kf = self.certify(motions, min(cfg.dt_max, sum(m.length for m in motions)),
                                                     filtered)
        if not dt >= cfg.min_step:
            return None
        end = executed[-1].end
        return (end.x, end.y, end.theta), dt, executed, verdict, kf

    def primitives(self, pose: Pose) -> list[Motion]:
        """One second of driving straight or at full lock, forward and in reverse (a differential-drive base:
        straight, or turning on the spot either way): options that need no waypoint (to leave a cramped start,
        or to make room for a turn)."""
        cfg = self.config
        out: list[Motion] = []
        for gear in (1, -1):
            out.append(LineMotion(pose, cfg.dt_max, gear))
            if cfg.kinematics == Kinematics.CAR:
                out += [ArcMotion(pose, cfg.dt_max, gear, steer, cfg.turning_radius) for steer in (1, -1)]
            else:
                out.append(TurnMotion(pose, cfg.dt_max, gear))       # dt_max rad either way
        return out

    def path(self, pose: Pose, waypoint_local: np.ndarray, is_goal: bool, watch: Stopwatch):
        """The path to the waypoint -- a car's Reeds–Shepp path (heading: its bearing), a differential-drive
        base's turn on the spot to face it and the line to it -- its motions and the time budget (None for a
        path too short to drive; a turn's radians count as a line's metres, 1 rad/s and 1 m/s)."""
        cfg = self.config
        wp = pose.to_world(waypoint_local[None])[0]
        heading = pose.theta + math.atan2(waypoint_local[1], waypoint_local[0])
        with watch.stage("path"):
            if cfg.kinematics == Kinematics.DIFF_DRIVE:
                motions = _turn_then_drive(pose, waypoint_local)
                length = sum(m.length for m in motions)
            else:
                path = shortest_path(pose, Pose(wp[0], wp[1], heading), cfg.turning_radius)
                motions, length = path.motions(), path.length
        budget = min(cfg.dt_max, length if is_goal else max(0.0, length - SHORT_OF_WAYPOINT_M))
        waypoint = (float(wp[0]), float(wp[1]), heading)
        return waypoint, (motions if motions and budget > 0 else None), budget

    def certify(self, motions: list[Motion], budget: float, filtered: Filtered | None):
        """Delta-T and what certifies it: in sound mode the longest prefix whose swept body stays in known-free
        cells (``KnownFree.clear_duration``); in paper mode the largest time the body stays in Psi_t
        (``safe_duration``, with its motion verdict); AWGS drives the whole budget unchecked.
        Returns (dt, executed motions, the ellipse motion verdict or None, the known-free check or None)."""
        cfg = self.config
        if cfg.mode == Mode.SOUND:      # moving obstacles: the soonest it can be at rest; braking_speed decides
            budget = min(budget, MOVING_STEP_M) if cfg.bounds.moving else budget
            dt, kept, check = self.known.clear_duration(cfg.footprint, motions, budget,
                                                        until=self.clock + CYCLE_MIN_S)
            if not cfg.bounds.exact and dt > 0:
                dt, kept = self._leaves_room(motions, dt, kept)
            return dt, [m for m in kept if m.length > 0] if dt > 0 else [], None, check
        if cfg.mode == Mode.AWGS:
            return budget, prefix(motions, budget), None, None
        dt, verdict = safe_duration(filtered.ellipse, cfg.footprint, motions, t_max=budget)
        return dt, list(verdict.inputs["motions"]) if verdict.safe else [], verdict, None


    def braking_speed(self, driven: list[Motion]) -> float | None:
        """The fastest of PLANNER_SPEEDS (m/s) at which ``driven`` ends with its stopping motion in known-free
        cells (the speed the log records and the verifier checks it at): the planner slows near the unknown
        rather than stopping short of it.  None: not even the slowest; PLANNER_SPEED when braking is not stated."""
        b, fp = self.config.bounds, self.config.footprint
        if not b.decel > 0:
            return PLANNER_SPEED
        for speed in PLANNER_SPEEDS:
            until = self.clock + self.duration(driven, speed) + b.rest_time(speed) if b.moving else None
            if self.known.motion_clear(fp, driven + [b.stopping_motion(driven[-1], speed)], until=until).passed:
                return speed
        return None

    @staticmethod
    def duration(driven: list[Motion], speed: float) -> float:
        """How long (s) a cycle lasts that drives ``driven`` at ``speed`` (m/s, rad/s turning): at least
        CYCLE_MIN_S."""
        return max(sum(m.length for m in driven) / speed, CYCLE_MIN_S)

    def _leaves_room(self, motions: list[Motion], dt: float, kept: list[Motion]):
        """Under stated bounds, the longest prefix (to 1 cm) whose stopping motion (braking from one of the
        planner's speeds, :meth:`braking_speed`) lies in known-free cells with it, and whose end
        leaves the body room for the next step's re-localisation jump (under odometry: at the reading after it,
        the evidence aged by its travel) -- so that the next cycle can certify anything at all."""
        b, fp = self.config.bounds, self.config.footprint
        jump_m, jump_rad = b.jump([m for m in prefix(motions, dt) if m.length > 0])
        room = 0.0 if self.cramped else jump_m + jump_rad * fp.circumradius

        def fits(t: float) -> bool:
            driven = [m for m in prefix(motions, t) if m.length > 0]
            if not driven:
                return True
            if self.braking_speed(driven) is None:
                return False
            # the odometer reads the true path: up to the tracking bound more than the commanded one
            after = self.known.odometer + b.odometry.travel(driven) + b.tracking_m if b.odometry is not None else None
            return (room == 0 and after is None) or \
                self.known.motion_clear(fp, [LineMotion(driven[-1].end, 0.0)], extra=room, odometer=after,
                                        until=self.clock).passed

        if fits(dt):
            return dt, kept
        lo, hi = 0.0, dt
        while hi - lo > 0.01:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if fits(mid) else (lo, mid)
        return (lo, prefix(motions, lo)) if lo > 0 else (0.0, [])


def run_episode(world: World, start: Pose, goal: object, config: PlannerConfig | None = None,
                policy: LinearPolicy | None = None, on_step: Callable[[StepRecord], None] | None = None,
                log: Callable[[bytes], None] | None = None, signer: Signer | None = None,
                error: SimulatedError | None = None, walkers: Sequence[Walker] = (),
                world_lacks: Sequence[str] = ()) -> EpisodeResult:
    """Run one RAW (or AWGS) episode from ``start`` to ``goal`` (world frame, metres).  ``on_step`` receives
    each cycle's record, ``log`` each line (bytes, without its newline) of the episode log
    (rawsafe.core.episode) as it is sealed; a ``signer`` (rawsafe.signing) signs the log.  ``error``
    (rawsafe.planning.simulated_error): the simulated robot errs by that much -- the scans, the motions and the
    ground truth use its true pose, the planner and the log its believed one (the trajectory is the true one).
    Under odometry bounds (sound mode) the planner plans from, and the log records, the odometry pose and
    reading; the believed (localiser's) pose only places the goal in the odometry frame.  ``walkers``
    (rawsafe.world.walkers): people and robots moving through the world, sensed where they are at each cycle's
    time; a contact that begins while the robot moves is a collision, one with the robot at rest is recorded
    (``contacts_at_rest``).  With a stated obstacle speed every cycle lasts its motion at the recorded speed (at
    least CYCLE_MIN_S) and the log records each step's time.  ``world_lacks``: what the world is assumed to lack
    (a world file's models not imported, :meth:`rawsafe.io.WorldImport.lacks`), stated in the log's header."""
    planner = Planner(world, start, goal, config, policy)
    cfg = planner.config
    crowd = Crowd(walkers, world.bounds) if walkers else None
    if crowd is not None and cfg.sensor is None:
        planner.read = lambda p, k: planner.sensor.read(crowd.world(world), p, k)
    moving = cfg.mode == Mode.SOUND and cfg.bounds.moving
    clock, at_rest = 0.0, []
    pose, traj, steps, length = start, [start], [], 0.0
    true, logged_end = start, start             # the true pose; where the last recorded motion ended
    errors = ErrorModel(error, world) if error is not None else None
    drift = cfg.bounds.odometry if cfg.mode == Mode.SOUND else None
    odometer, localised, goal_map = 0.0, start, planner.goal     # under odometry: the reading, the localiser
    if errors is not None:
        read = planner.read
        planner.read = lambda believed, k: _with_range_error(read(true, k), errors)
    previous: Ellipse | None = None
    assumptions = cfg.assumptions(start)
    chain = EpisodeLog(log, signer=signer) if log is not None else None
    if chain:
        chain.header(mode=cfg.mode.value, policy=cfg.policy.value, footprint=cfg.footprint, start=start,
                     goal=planner.goal, goal_tolerance=cfg.goal_tolerance, known=planner.known,
                     start_region=(start.position, cfg.start_region_radius),
                     ray_angles=planner.sensor.ray_angles, max_range=cfg.trusted_range,
                     full_circle=planner.sensor.lidar.full_circle, sensor_offset=planner.sensor.lidar.offset[:2],
                     world_lacks=world_lacks)

    def end(status: EpisodeStatus, reason: str, hit: Pose | None = None) -> EpisodeResult:
        result = EpisodeResult(status, reason, tuple(steps), tuple(traj), length, hit, assumptions, planner.known,
                               tuple(at_rest), clock if crowd is not None or moving else None)
        if chain:
            chain.final(logged_end, str(status), reason, {"path_length_m": length, "collision_pose": None if hit is
                                                          None else list(hit.as_tuple())},
                        time=clock if moving else None)
        return result

    for k in range(cfg.max_steps):
        planner.clock = clock
        if moving:
            planner.known.advance(odometer, clock)
        if drift is not None:
            planner.known.advance(odometer)
            planner.retarget(pose.to_world(localised.to_local(goal_map))[0])
        if math.hypot(*(planner.goal - logged_end.position)) <= cfg.goal_tolerance:
            return end(EpisodeStatus.REACHED, "within goal tolerance")
        cyc = planner.cycle(k, pose, previous)
        if k == 0:
            cyc = replace(cyc, record=replace(cyc.record, assumptions=assumptions))
        steps.append(cyc.record)
        if on_step:
            on_step(cyc.record)
        timed = chain is not None or crowd is not None or moving      # what the speed is needed for
        speed = planner.braking_speed(list(cyc.motions)) if timed and cyc.motions and cfg.mode == Mode.SOUND \
            and cfg.bounds.decel > 0 else None
        if chain:
            rec = cyc.record
            chain.step(Pose(*rec.pose), cyc.motions, ranges=cyc.ranges if cfg.mode == Mode.SOUND else None,
                       certificates=rec.certificates if cfg.mode == Mode.PAPER else (),
                       info={k: getattr(rec, k) for k in _LOGGED_INFO}, speed=speed,
                       odometer=odometer if drift is not None else None, time=clock if moving else None)
        logged_end = pose                       # the step's (re-localised) pose, until a motion moves it
        if cyc.stop:
            return end(EpisodeStatus.STOPPED_SAFE, cyc.stop)
        driven = list(cyc.motions) if errors is None else errors.executed(list(cyc.motions), pose, true)
        hit = motion_collides(world, cfg.footprint, driven)
        period = planner.duration(list(cyc.motions), speed or PLANNER_SPEED)
        if crowd is not None:
            contact = crowd.advance(period, cfg.footprint, driven, true if errors is not None else pose)
            if contact is not None and contact[2]:
                hit = hit or contact[1]
            elif contact is not None:
                at_rest.append(contact[:2])
        clock += period
        length += sum(m.distance for m in driven)
        last = cyc.motions[-1].end
        pose = logged_end = Pose(last.x, last.y, math.remainder(last.theta, 2 * math.pi))
        if errors is not None:
            end_true = driven[-1].end
            true = Pose(end_true.x, end_true.y, math.remainder(end_true.theta, 2 * math.pi))
            pose = errors.believed(true)
        if drift is not None:       # the odometer counts the driven path, the tracking shift included
            travelled = drift.travel(cyc.motions) + (errors.shift if errors is not None else 0.0)
            odometer += travelled
            if errors is not None:
                localised, pose = pose, errors.odometry(true, travelled)
            else:
                localised = pose
        if hit is not None:
            traj.append(hit)
            return end(EpisodeStatus.COLLIDED, "ground truth: the body touched an obstacle (or a walker, while it "
                                               "moved)" if crowd is not None else
                       "ground truth: the body touched an obstacle", hit)
        traj.append(true if errors is not None else pose)
        previous = cyc.ellipse
        w = cfg.oscillation_window * (round(1.0 / MOVING_STEP_M) if moving else 1)    # steps of <= 0.1 m, not 1 m
        if len(traj) > w and max(math.hypot(p.x - pose.x, p.y - pose.y) for p in traj[-w:]) < cfg.oscillation_radius:
            return end(EpisodeStatus.OSCILLATION, f"stayed within {cfg.oscillation_radius} m for {w} steps")
    return end(EpisodeStatus.STEP_LIMIT, f"{cfg.max_steps} steps")


def _with_range_error(scan: RangeScan, errors: ErrorModel) -> RangeScan:
    return replace(scan, ranges=errors.ranges(scan.ranges))


def _known_free_map(world: World, start: Pose, goal: np.ndarray, cfg: PlannerConfig,
                    ray_angles: np.ndarray) -> KnownFree:
    """The known-free map, with the "feasible start" disc marked free: radius ``initial_free_radius``, or by
    default the body's circumradius plus ``start_free_margin`` (room to turn on the spot).  The planner
    assumes it; the simulation refuses a world in which it does not hold (the guarantee would not apply)."""
    radius = cfg.start_region_radius
    clear = float(obstacle_distance(world, start.position[None], within=radius + 1.0)[0])
    if clear < radius:
        raise InvalidArgument("start_free_margin" if cfg.initial_free_radius is None else "initial_free_radius",
                              f"the assumed free start disc (radius {radius:.3f} m) is not free here: the nearest "
                              f"obstacle is {clear:.3f} m from the start; state a smaller start region")
    assumption = cfg.sensor_assumption
    full = cfg.lidar.full_circle if cfg.lidar is not None else cfg.fov.full_circle
    gaps = np.diff(np.append(ray_angles, ray_angles[0] + 2 * math.pi) if full else ray_angles)
    ray_gap = 2 * cfg.trusted_range * math.sin(float(gaps.max()) / 2)
    if ray_gap > assumption.min_width:
        if cfg.mode == Mode.SOUND:
            raise InvalidArgument("sensor_resolution" if cfg.lidar is None else "lidar.trusted_range",
                                  f"{math.degrees(float(gaps.max())):g} deg leaves "
                                  f"{ray_gap * 100:.1f} cm between rays at the trusted range "
                                  f"{cfg.trusted_range:g} m, wider than the sensor assumption's "
                                  f"{assumption.min_width * 100:g} cm (sound mode): "
                                  f"{_ray_gap_fix(cfg, float(gaps.max()), assumption.min_width)}")
        # the memory policy's map only guides a planner without the sound argument: obstacles are taken to be
        # as wide as the ray gap
        assumption = SensorAssumption(assumption.min_corner_angle, ray_gap * (1 + 1e-9))
    if cfg.mode == Mode.SOUND and cfg.check_sensor_assumption:
        bad = sensor_assumption_violations(world, assumption)
        if bad:
            widths = [v.width for v in bad if v.width is not None]
            rays = _ray_gap_fix(cfg, float(gaps.max()), min(widths)) if widths else ""
            fix = (f"S holds with min_width {min(widths):.3g} m, the narrowest of them (rawsafe run --min-width "
                   f"{math.floor(min(widths) * 1e4 + 1e-6) / 1e4:g}{'; at that width, ' + rays if rays else ''})"
                   if len(widths) == len(bad) else "an obstacle's corner is sharper than S allows")
            raise InvalidArgument(f"world.obstacles[{bad[0].index}]",
                                  f"{bad[0].reason}: the sound mode's sensor assumption S does not hold "
                                  f"({len(bad)} obstacle(s) break it); {fix}; check_sensor_assumption=False "
                                  "(rawsafe run --ignore-sensor-assumption) drives without its guarantee")
    sensing = max(cfg.fov.radius, cfg.lidar.range_max) if cfg.lidar is not None else cfg.fov.radius
    # and never more cells than a log may ask the verifier for (with room for the goal's part)
    most = 0.45 * cfg.known_free_cell * math.sqrt(MAX_GRID_CELLS)
    reach = min(cfg.max_steps * cfg.dt_max + sensing + KNOWN_FREE_PAD_M, KNOWN_FREE_MAX_M, most)
    around_goal = sensing + KNOWN_FREE_PAD_M        # the goal's surroundings, however few the steps
    known = KnownFree((min(start.x - reach, goal[0] - around_goal), min(start.y - reach, goal[1] - around_goal),
                       max(start.x + reach, goal[0] + around_goal), max(start.y + reach, goal[1] + around_goal)),
                      cfg.known_free_cell, assumption, cfg.bounds, cfg.evidence_bands)
    known.add_disc(start.position, radius)
    return known


def _ray_gap_fix(cfg: PlannerConfig, gap: float, width: float) -> str:
    """How a sensor of widest ray gap ``gap`` (rad) meets obstacles ``width`` (m) wide: the range it may be
    trusted to, or the ray spacing that would meet it at today's trusted range ("" when it meets it)."""
    reach = width / (2 * math.sin(gap / 2))
    if reach >= cfg.trusted_range:
        return ""
    finer = math.degrees(2 * math.asin(min(1.0, width / (2 * cfg.trusted_range))))
    r = f"{math.floor(reach * 1e3) / 1e3:g}"
    if cfg.lidar is None:
        cmd = (f"rawsafe run --lidar {-cfg.fov.half_angle:.6g} {cfg.sensor_resolution:.6g} "
               f"{round(2 * cfg.fov.half_angle / cfg.sensor_resolution) + 1} 0 {cfg.fov.radius:g} --trusted-range {r}: "
               "the default sensor as a lidar")
        finer_how = "sensor_resolution_deg"
    else:
        cmd, finer_how = f"rawsafe run --trusted-range {r}", "--lidar"
    return f"a trusted range of {reach:.3g} m meets it ({cmd}), or rays at most {finer:.3g} deg apart ({finer_how})"


def _backwards(motions: list[Motion], pose: Pose) -> list[Motion]:
    """The motions that drive ``motions`` backwards from ``pose`` (their end): the same path, the other gear,
    each starting where the one before ends (so the chain is continuous on the numbers)."""
    out: list[Motion] = []
    for m in reversed(motions):
        out.append(_moved(m, pose, m.length, reverse=True))
        pose = out[-1].end
    return out


def _moved(m: Motion, pose: Pose, length: float, reverse: bool = False) -> Motion:
    """``m``'s kind of motion from ``pose``, ``length`` long (m; a turn's rad), in its gear or the other."""
    sign = -1 if reverse else 1
    if isinstance(m, LineMotion):
        return LineMotion(pose, length, sign * m.gear)
    if isinstance(m, TurnMotion):
        return TurnMotion(pose, length, sign * m.turn)
    return ArcMotion(pose, length, sign * m.gear, m.steer, m.turning_radius)


def _turn_then_drive(pose: Pose, waypoint_local: np.ndarray) -> list[Motion]:
    """A differential-drive base's way to a waypoint (robot frame, m): turn on the spot to face it, then drive
    straight to it (the turn left out when it faces it already)."""
    bearing = math.atan2(float(waypoint_local[1]), float(waypoint_local[0]))
    out: list[Motion] = []
    if bearing != 0.0:
        out.append(TurnMotion(pose, abs(bearing), 1 if bearing > 0 else -1))
        pose = out[-1].end
    out.append(LineMotion(pose, float(np.hypot(*waypoint_local)), 1))
    return out


def _pose_key(pose: Pose) -> tuple[int, int, int]:
    """A pose rounded to the millimetre and the milliradian (heading modulo 2 pi)."""
    heading = round(pose.theta % (2 * math.pi) * 1e3)
    return round(pose.x * 1e3), round(pose.y * 1e3), 0 if heading == round(2 * math.pi * 1e3) else heading


def _same_pose(a: Pose, b: Pose) -> bool:
    """The same position exactly and the same heading modulo 2 pi (as run_episode normalises it)."""
    return a.x == b.x and a.y == b.y and math.remainder(a.theta, 2 * math.pi) == math.remainder(b.theta, 2 * math.pi)


def _chained(pose: Pose, motions: list[Motion]) -> bool:
    """Each motion starts exactly where the previous one ends, the first at ``pose``."""
    for m in motions:
        if not _same_pose(m.start, pose):
            return False
        pose = m.end
    return bool(motions)


def _rest_of_plan(plan: list[Motion], executed: list[Motion]) -> list[Motion]:
    """What is left of a manoeuvre after ``executed`` (a prefix of it, its last motion perhaps cut short by the
    cycle's time or the known-free check): the rest of the cut motion and the motions after it, each restarted
    where the one before ends (the chain continuous on the numbers)."""
    k = len(executed)
    cut, pose = plan[k - 1], executed[-1].end
    rest = ([_moved(cut, pose, cut.length - executed[-1].length)] if executed[-1].length < cut.length else []) + \
        plan[k:]
    out: list[Motion] = []
    for m in rest:
        out.append(_moved(m, pose, m.length))
        pose = out[-1].end
    return out


def _world_frame(local: Ellipse, pose: Pose, cfg: PlannerConfig, sensed: np.ndarray) -> tuple[Ellipse, Verdict]:
    """The robot-frame ellipse moved to the world frame, and the monitor's verdict there.

    The move is in floats: far from the world origin the coefficients grow and rounding can push an
    active body corner (f = -1 - 1e-9 in the robot frame) just past -1.  Scaling (P, q, r) by t > 1
    keeps {f <= 0} and makes every check easier, so up to two scaled copies are tried; the monitor
    decides each exactly.
    """
    e = local.transformed(*pose.as_tuple())
    found = scale_until_accepted(np.array(e.coefficients), WORLD_FRAME_SCALES,
                                 lambda c: check_step(c, cfg.footprint, pose, sensed))
    if found.verdict is None:   # a scaled copy could not be built: judge the unscaled one
        return e, check_step(e, cfg.footprint, pose, sensed)
    return found.ellipse, found.verdict


def in_frame(world: Ellipse, pose: Pose) -> Ellipse:
    """A world-frame ellipse in the frame of ``pose`` (the inverse of ``Ellipse.transformed``)."""
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    return world.transformed(-(c * pose.x + s * pose.y), s * pose.x - c * pose.y, -pose.theta)



def _in_fov(p: np.ndarray, fov: FieldOfView) -> bool:
    r = math.hypot(*p)
    return 0 < r <= fov.radius and abs(math.atan2(p[1], p[0])) <= fov.half_angle
