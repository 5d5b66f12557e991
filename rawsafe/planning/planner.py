"""The RAW loop (paper Algorithm 1) and the AWGS baseline, with every step recorded and checked.

Each cycle runs five named stages: **sense** (FOV ray casting; in sound mode the known-free map
grows) -> **filter** (SDP safety filter -> certified ellipse, feasible mask) -> **choose** (features,
policy -> waypoint) -> **path** (Reeds–Shepp path to it) -> **certify** (Delta-T and the motion
verdict from the monitor).  The robot acts only on a safe verdict; any doubt (infeasible SDP,
solver failure, no feasible waypoint, Delta-T = 0, a failed check) stops it with the reason.  A
ground-truth collision check of the real body against the real world judges every executed motion,
independently of what the robot sensed.

Decisions (README, "Paper ambiguities"): the heading at a waypoint is the bearing of the waypoint
from the robot; the goal itself is a candidate action when it lies in the FOV (and, for RAW, inside
the ellipse); grid points inside the body are never waypoints (the robot is already there); Delta-T
stops ``SHORT_OF_WAYPOINT_M`` short of a waypoint that is not the goal; AWGS drives
min(1 s, path - that) with no ellipse.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..core.certificate import certificate
from ..core.checks import Verdict, check_step, check_transition
from ..core.ellipse import Ellipse
from ..core.footprint import Pose
from ..core.known_free import KnownFree
from ..core.motion import Motion
from ..core.motion_check import safe_duration
from ..errors import InfeasibleScene, InvalidArgument, SolverFailed
from ..filter.api import safety_filter
from ..filter.certify import scale_until_accepted
from ..filter.grid import FieldOfView
from ..filter.result import FilterResult
from ..filter.scene import LocalScene
from ..modes import Mode
from ..world import World, motion_collides, obstacle_distance, validate_start_goal
from .config import PlannerConfig
from .policy import LinearPolicy, features, shipped_policy
from .records import EpisodeResult, EpisodeStatus, StepRecord, Stopwatch
from .reeds_shepp import shortest_path
from .sensing import RangeSensor

#: Rounds of adding frontier cells the ellipse met as obstacle points before sound mode stops.
SOUND_ROUNDS = 4
#: Delta-T ends this far (m of path) short of a waypoint that is not the goal (paper Lemma 3).
SHORT_OF_WAYPOINT_M = 0.05
#: Scale factors tried on the world-frame ellipse when float rounding of the frame change fails a check.
WORLD_FRAME_SCALES = (1.0, 1.0 + 1e-7, 1.0 + 1e-4)
#: Sound mode: frontier cells are SDP obstacle points within the FOV radius plus this (m).
FRONTIER_REACH_M = 3.0
#: Sound mode: the known-free map spans the start +- min(steps * dt_max + FOV radius + this, KNOWN_FREE_MAX_M).
KNOWN_FREE_PAD_M = 2.0
KNOWN_FREE_MAX_M = 150.0
#: Corners and centre of a unit cell: where a met frontier cell becomes obstacle points.
_CELL_POINTS = np.array([[0, 0], [1, 0], [0, 1], [1, 1], [0.5, 0.5]])


@dataclass(frozen=True)
class Scan:
    """One cycle's sensing: per-ray ranges (m, inf = no hit) and the hit points in the robot frame."""

    ranges: np.ndarray
    points: np.ndarray


@dataclass(frozen=True)
class Filtered:
    """The filter stage: the robot-frame result, the world-frame ellipse Psi_t, the monitor's step and
    transition verdicts on it, and the known-free check's note (sound mode)."""

    result: FilterResult
    ellipse: Ellipse
    step: Verdict
    transition: Verdict | None
    note: str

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


class _Stop(Exception):
    """A stage's fail-safe stop, with the reason and what the cycle had produced so far."""

    def __init__(self, reason: str, filtered: Filtered | None = None, note: str = "") -> None:
        super().__init__(reason)
        self.reason, self.filtered, self.note = reason, filtered, note


class Planner:
    """One episode's planning state: the world (sensed through the simulated sensor), the goal, the
    configuration, the policy, the FOV grid and, in sound mode, the known-free map.

    ``cycle(k, pose, previous_ellipse)`` runs one planning cycle from ``pose``; ``run_episode`` loops it.
    """

    def __init__(self, world: World, start: Pose, goal: object, config: PlannerConfig | None = None,
                 policy: LinearPolicy | None = None) -> None:
        cfg = config or PlannerConfig()
        self.world, self.config, self.policy = world, cfg, policy or shipped_policy()
        self.goal = np.array(goal, dtype=float).reshape(2)
        validate_start_goal(world, start, self.goal, cfg.footprint)
        self.sensor = RangeSensor(cfg.fov, cfg.sensor_resolution)
        self.grid = cfg.fov.grid()
        self.known: KnownFree | None = None
        if cfg.mode == Mode.SOUND:
            self.known = _known_free_map(world, start, cfg)

    # ------------------------------------------------------------------ one cycle
    def cycle(self, k: int, pose: Pose, previous: Ellipse | None) -> Cycle:
        """One planning cycle from ``pose``; ``previous`` is Psi_{t-1} (world frame) or None."""
        cfg, watch = self.config, Stopwatch()
        with watch.stage("sensing"):
            scan = self.sense(pose)
        goal_local = pose.to_local(self.goal)[0]
        goal_in_fov = _in_fov(goal_local, cfg.fov)
        candidates = np.vstack([self.grid, goal_local[None]]) if goal_in_fov else self.grid
        with watch.stage("features"):
            phi = features(candidates, scan.points, goal_local, cfg.fov.radius)
        base = {"step": k, "pose": pose.as_tuple(), "n_points": len(scan.points), "timings_ms": watch.ms}
        filtered, certs, note = None, [], ""
        try:
            if cfg.mode != Mode.AWGS:
                filtered = self.filter(pose, scan, goal_local, previous, watch)
                certs, note = filtered.certificates(), filtered.note
                feasible = filtered.result.feasible
                if goal_in_fov:
                    feasible = np.append(feasible, filtered.result.ellipse(goal_local) < 0)
            else:
                feasible = np.ones(len(candidates), dtype=bool)
            with watch.stage("policy"):
                j = self.choose(candidates, phi, feasible)
            is_goal = goal_in_fov and j == len(candidates) - 1
            waypoint, motions, budget = self.path(pose, candidates[j], is_goal, watch)
            with watch.stage("delta_t"):
                dt, executed, motion_v = self.certify(motions, budget, filtered)
        except _Stop as stop:
            filtered = stop.filtered or filtered
            rec = StepRecord(**base, waypoint=None, dt=0.0,
                             ellipse=None if filtered is None else filtered.ellipse.to_dict(),
                             solve=None if filtered is None else filtered.result.report.to_dict(), safe=False,
                             certificates=tuple(filtered.certificates()) if filtered else (),
                             note=stop.note or note)
            return Cycle(rec, (), None, stop.reason)
        if motion_v is not None:
            certs.append(certificate(motion_v))
        ok = dt > 0 and (motion_v is None or motion_v.safe)
        rec = StepRecord(**base, waypoint=waypoint, dt=dt,
                         ellipse=None if filtered is None else filtered.ellipse.to_dict(),
                         solve=None if filtered is None else filtered.result.report.to_dict(),
                         safe=ok, certificates=tuple(certs), note=note)
        if not ok:
            return Cycle(rec, (), None, "no safe motion (Delta-T = 0)")
        return Cycle(rec, tuple(executed), None if filtered is None else filtered.ellipse, "")

    # ------------------------------------------------------------------ the stages
    def sense(self, pose: Pose) -> Scan:
        """Ray-cast the FOV from ``pose``; in sound mode, add the scan to the known-free map."""
        ranges = self.sensor.ranges(self.world, pose)
        if self.known is not None:
            self.known.add_scan(pose.position, pose.theta, self.sensor.ray_angles, ranges, self.config.fov.radius)
        return Scan(ranges, self.sensor.points(pose, ranges))

    def filter(self, pose: Pose, scan: Scan, goal_local: np.ndarray, previous: Ellipse | None,
               watch: Stopwatch) -> Filtered:
        """The SDP on the sensed points (sound mode: plus the frontier of sensed-free space, re-solved with
        every frontier cell the ellipse still meets, up to SOUND_ROUNDS), the ellipse moved to the world
        frame, and the monitor's step and transition verdicts there."""
        cfg, known = self.config, self.known
        note = ""
        with watch.stage("sdp"):
            obstacles = scan.points
            if known is not None:  # the frontier of sensed-free space is an obstacle too
                frontier = known.frontier_points(pose.position, cfg.fov.radius + FRONTIER_REACH_M)
                obstacles = np.unique(np.vstack([scan.points, pose.to_local(frontier)]), axis=0)
            warm = in_frame(previous, pose) if cfg.warm_start and previous is not None else None
            for _ in range(SOUND_ROUNDS):
                try:
                    res = safety_filter(LocalScene(cfg.footprint, obstacles, self.grid, goal_local),
                                        backend=cfg.backend, warm_start=warm)
                except (InfeasibleScene, SolverFailed) as exc:
                    raise _Stop(f"{type(exc).__name__}: {exc}", note=note) from None
                if known is None:
                    break
                clear, met = known.ellipse_clear(res.ellipse.transformed(*pose.as_tuple()))
                note = clear.detail
                if clear.passed:
                    break
                met_points = (met[:, None, :] + known.cell * _CELL_POINTS).reshape(-1, 2)
                obstacles = np.unique(np.vstack([obstacles, pose.to_local(met_points)]), axis=0)
                warm = res.ellipse if cfg.warm_start else None
            else:
                raise _Stop(f"the ellipse still reaches unsensed space after {SOUND_ROUNDS} rounds", note=note)
        with watch.stage("monitor"):
            # The monitor certifies against what was sensed; in sound mode the frontier (SDP inputs too) is
            # judged by the exact known-free check above, not by the level f >= 1 at its corners.
            ellipse, step_v = _world_frame(res.ellipse, pose, cfg, pose.to_world(scan.points))
            transition = None if previous is None else check_transition(previous, ellipse, cfg.footprint, pose)
        filtered = Filtered(res, ellipse, step_v, transition, note)
        if not filtered.safe:
            raise _Stop("monitor rejected the ellipse in the world frame", filtered, note)
        return filtered

    def choose(self, candidates: np.ndarray, phi: np.ndarray, feasible: np.ndarray) -> int:
        """The policy's waypoint among the feasible candidates that are not inside the body (the grid starts
        at 0.2 m, inside the 1 x 1 m body: the robot is there already)."""
        j = self.policy.choose(phi, feasible & ~self.config.footprint.contains(candidates))
        if j is None:
            raise _Stop("no feasible waypoint")
        return j

    def path(self, pose: Pose, waypoint_local: np.ndarray, is_goal: bool, watch: Stopwatch
             ) -> tuple[tuple[float, float, float], list[Motion], float]:
        """The Reeds–Shepp path to the waypoint (heading: its bearing), its motions and the time budget."""
        cfg = self.config
        wp = pose.to_world(waypoint_local[None])[0]
        heading = pose.theta + math.atan2(waypoint_local[1], waypoint_local[0])
        with watch.stage("path"):
            path = shortest_path(pose, Pose(wp[0], wp[1], heading), cfg.turning_radius)
        budget = min(cfg.dt_max, path.length if is_goal else max(0.0, path.length - SHORT_OF_WAYPOINT_M))
        motions = path.motions()
        if not motions or budget <= 0:
            raise _Stop("waypoint reached without motion (path too short)")
        return (float(wp[0]), float(wp[1]), heading), motions, budget

    def certify(self, motions: list[Motion], budget: float, filtered: Filtered | None
                ) -> tuple[float, list[Motion], Verdict | None]:
        """Delta-T: the largest time <= budget the monitor certifies the body stays in Psi_t, with its
        verdict; AWGS drives the whole budget unchecked (verdict None)."""
        if filtered is None:
            return budget, _truncate(motions, budget), None
        dt, verdict = safe_duration(filtered.ellipse, self.config.footprint, motions, t_max=budget)
        return dt, list(verdict.inputs["motions"]), verdict


def run_episode(world: World, start: Pose, goal: object, config: PlannerConfig | None = None,
                policy: LinearPolicy | None = None, on_step: Callable[[StepRecord], None] | None = None
                ) -> EpisodeResult:
    """Run one RAW (or AWGS) episode from ``start`` to ``goal`` (world frame, metres)."""
    planner = Planner(world, start, goal, config, policy)
    cfg = planner.config
    pose, traj, steps, length = start, [start], [], 0.0
    previous: Ellipse | None = None

    def end(status: EpisodeStatus, reason: str, hit: Pose | None = None) -> EpisodeResult:
        return EpisodeResult(status, reason, tuple(steps), tuple(traj), length, hit)

    for k in range(cfg.max_steps):
        if math.hypot(*(planner.goal - pose.position)) <= cfg.goal_tolerance:
            return end(EpisodeStatus.REACHED, "within goal tolerance")
        cyc = planner.cycle(k, pose, previous)
        steps.append(cyc.record)
        if on_step:
            on_step(cyc.record)
        if cyc.stop:
            return end(EpisodeStatus.STOPPED_SAFE, cyc.stop)
        hit = motion_collides(world, cfg.footprint, list(cyc.motions))
        length += sum(m.length for m in cyc.motions)
        if hit is not None:
            traj.append(hit)
            return end(EpisodeStatus.COLLIDED, "ground truth: the body touched an obstacle", hit)
        last = cyc.motions[-1].end
        pose = Pose(last.x, last.y, math.remainder(last.theta, 2 * math.pi))
        traj.append(pose)
        previous = cyc.ellipse
        w = cfg.oscillation_window
        if len(traj) > w and max(math.hypot(p.x - pose.x, p.y - pose.y) for p in traj[-w:]) < cfg.oscillation_radius:
            return end(EpisodeStatus.OSCILLATION, f"stayed within {cfg.oscillation_radius} m for {w} steps")
    return end(EpisodeStatus.STEP_LIMIT, f"{cfg.max_steps} steps")


def _known_free_map(world: World, start: Pose, cfg: PlannerConfig) -> KnownFree:
    """Sound mode's map, with the "feasible start" disc marked free (and checked against the world)."""
    clear = float(obstacle_distance(world, start.position[None])[0])
    if clear < cfg.initial_free_radius:
        raise InvalidArgument("initial_free_radius", f"{cfg.initial_free_radius} m, but the nearest obstacle is "
                              f"{clear:.3f} m from the start: sound mode's feasible-start assumption fails in "
                              "this world")
    ray_gap = 2 * cfg.fov.radius * math.sin(cfg.sensor_resolution / 2)
    if ray_gap > cfg.sensor_assumption.min_width:
        raise InvalidArgument("sensor_resolution", f"{math.degrees(cfg.sensor_resolution):g} deg leaves "
                              f"{ray_gap * 100:.1f} cm between rays at the FOV radius, wider than the sensor "
                              f"assumption's {cfg.sensor_assumption.min_width * 100:g} cm (sound mode)")
    reach = min(cfg.max_steps * cfg.dt_max + cfg.fov.radius + KNOWN_FREE_PAD_M, KNOWN_FREE_MAX_M)
    known = KnownFree((start.x - reach, start.y - reach, start.x + reach, start.y + reach),
                      cfg.known_free_cell, cfg.sensor_assumption)
    known.add_disc(start.position, cfg.initial_free_radius)
    return known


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


def _truncate(motions: list[Motion], duration: float) -> list[Motion]:
    out, left = [], duration
    for m in motions:
        if left <= 0:
            break
        out.append(m.truncated(left))
        left -= out[-1].length
    return out
