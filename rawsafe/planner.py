"""The RAW loop (paper Algorithm 1) and the AWGS baseline, with every step recorded and checked.

Each cycle: sense O_t -> features -> SDP safety filter -> feasible mask -> policy
-> waypoint -> Reeds–Shepp path -> Delta-T (monitor) -> verdicts -> execute.
The robot acts only on a safe verdict; any doubt (infeasible SDP, solver failure,
no feasible waypoint, Delta-T = 0, a failed check) stops it with the reason.
A ground-truth collision check of the real body against the real world judges
every executed motion, independently of what the robot sensed.

Decisions (README, "Paper ambiguities"): the heading at a waypoint is the bearing
of the waypoint from the robot; the goal itself is a candidate action when it lies
in the FOV (and, for RAW, inside the ellipse); grid points inside the body are never
waypoints (the robot is already there); Delta-T stops 5 cm short of a
waypoint that is not the goal; AWGS drives min(1 s, path - 5 cm) with no ellipse.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .certificate import certificate
from .ellipse import Ellipse
from .errors import InfeasibleScene, InvalidArgument, SolverFailed
from .footprint import Footprint, Pose
from .grid import FieldOfView
from .known_free import KnownFree, SensorAssumption
from .monitor import check_step, check_transition, safe_duration
from .policy import GOAL_REACHED_M, LinearPolicy, features, shipped_policy
from .reeds_shepp import shortest_path
from .sdp import LocalScene, safety_filter
from .sensing import RangeSensor
from .world import World, motion_collides

MODES = ("raw", "sound", "awgs")
#: Rounds of adding frontier cells the ellipse met as obstacle points before sound mode stops.
SOUND_ROUNDS = 4
SHORT_OF_WAYPOINT_M = 0.05
#: Scale factors tried on the world-frame ellipse when float rounding of the frame change fails a check.
WORLD_FRAME_SCALES = (1.0, 1.0 + 1e-7, 1.0 + 1e-4)


@dataclass(frozen=True)
class PlannerConfig:
    """Parameters of an episode (paper §V defaults).

    ``mode``: "sound" (the default: the ellipse stays in space sensed free, :mod:`rawsafe.known_free`),
    "raw" or its alias "paper" (the paper-faithful RAW), "awgs" (no filter, the paper's baseline).
    """

    mode: str = "sound"
    fov: FieldOfView = FieldOfView()
    sensor_resolution: float = math.radians(0.5)
    footprint: Footprint = field(default_factory=lambda: Footprint.square(1.0))
    dt_max: float = 1.0
    goal_tolerance: float = GOAL_REACHED_M
    max_steps: int = 400
    turning_radius: float = 1.0
    oscillation_window: int = 40
    oscillation_radius: float = 1.0
    backend: str = "structured"
    #: start each cycle's solve from the previous cycle's ellipse moved into the new frame (same optimum)
    warm_start: bool = False
    #: sound mode: radius (m) of the disc about the start known to be free (the "feasible start")
    initial_free_radius: float = 1.5
    known_free_cell: float = 0.1
    sensor_assumption: SensorAssumption = SensorAssumption()

    def __post_init__(self) -> None:
        if self.mode == "paper":  # the paper-faithful RAW, also called "raw"
            object.__setattr__(self, "mode", "raw")
        if self.mode not in MODES:
            raise InvalidArgument("mode", f"must be one of {MODES}, got {self.mode!r}")
        if not 0 < self.dt_max <= 1.0:
            raise InvalidArgument("dt_max", f"must lie in (0, 1] s, got {self.dt_max!r}")
        if not isinstance(self.max_steps, int) or self.max_steps < 1:
            raise InvalidArgument("max_steps", f"must be a positive integer, got {self.max_steps!r}")
        if not self.goal_tolerance > 0:
            raise InvalidArgument("goal_tolerance", f"must be > 0 m, got {self.goal_tolerance!r}")


@dataclass
class StepRecord:
    step: int
    pose: tuple[float, float, float]
    n_points: int
    waypoint: tuple[float, float, float] | None
    dt: float
    ellipse: dict | None
    solve: dict | None
    safe: bool
    certificates: list[dict]
    timings_ms: dict[str, float]
    note: str = ""

    def to_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass
class EpisodeResult:
    """status: "reached", "stopped-safe", "step-limit", "oscillation" or "collided"."""

    status: str
    reason: str
    steps: list[StepRecord]
    trajectory: list[Pose]
    path_length: float
    collision_pose: Pose | None = None

    def summary(self) -> dict:
        times = [sum(s.timings_ms.values()) for s in self.steps]
        return {"status": self.status, "reason": self.reason, "steps": len(self.steps),
                "path_length_m": self.path_length, "collision_pose": None if self.collision_pose is None
                else list(self.collision_pose.as_tuple()),
                "step_ms_mean": float(np.mean(times)) if times else 0.0,
                "step_ms_sd": float(np.std(times)) if times else 0.0,
                "all_steps_certified": all(s.safe for s in self.steps)}


def validate_start_goal(world: World, start: Pose, goal: np.ndarray, fp: Footprint) -> None:
    """Raise InvalidArgument when the start pose collides or the goal is not free space."""
    if world.collides(fp, start):
        raise InvalidArgument("start", f"{start.as_tuple()} puts the body in collision or outside the bounds")
    if not world.point_is_free(goal):
        raise InvalidArgument("goal", f"{goal.tolist()} lies inside an obstacle or outside the bounds")


def _validate_initial_free(world: World, start: Pose, radius: float) -> None:
    """Sound mode's "feasible start": the disc it assumes free must be free (judged by the ground truth)."""
    from .clearance import obstacle_distance

    clear = float(obstacle_distance(world, start.position[None])[0])
    if clear < radius:
        raise InvalidArgument("initial_free_radius", f"{radius} m, but the nearest obstacle is {clear:.3f} m from "
                              "the start: sound mode's feasible-start assumption fails in this world")


def run_episode(world: World, start: Pose, goal: object, config: PlannerConfig | None = None,
                policy: LinearPolicy | None = None, on_step: Callable[[StepRecord], None] | None = None
                ) -> EpisodeResult:
    """Run one RAW (or AWGS) episode from ``start`` to ``goal`` (world frame, metres)."""
    cfg = config or PlannerConfig()
    fp = cfg.footprint
    goal_w, pol, sensor, grid, known = _prepare(world, start, goal, cfg, policy)
    pose = start
    traj = [pose]
    steps: list[StepRecord] = []
    length = 0.0
    prev_ellipse: Ellipse | None = None
    for k in range(cfg.max_steps):
        if math.hypot(*(goal_w - pose.position)) <= cfg.goal_tolerance:
            return EpisodeResult("reached", "within goal tolerance", steps, traj, length)
        rec, motions, next_ellipse, stop = _one_step(k, world, pose, goal_w, cfg, pol, sensor, grid, prev_ellipse,
                                                     known)
        steps.append(rec)
        if on_step:
            on_step(rec)
        if stop:
            return EpisodeResult("stopped-safe", stop, steps, traj, length)
        hit = motion_collides(world, fp, motions)
        end = motions[-1].end
        length += sum(m.length for m in motions)
        if hit is not None:
            traj.append(hit)
            return EpisodeResult("collided", "ground truth: the body touched an obstacle", steps, traj, length, hit)
        pose = Pose(end.x, end.y, math.remainder(end.theta, 2 * math.pi))
        traj.append(pose)
        prev_ellipse = next_ellipse
        w = cfg.oscillation_window
        if len(traj) > w and max(math.hypot(p.x - pose.x, p.y - pose.y) for p in traj[-w:]) < cfg.oscillation_radius:
            return EpisodeResult("oscillation", f"stayed within {cfg.oscillation_radius} m for {w} steps",
                                 steps, traj, length)
    return EpisodeResult("step-limit", f"{cfg.max_steps} steps", steps, traj, length)


def _prepare(world: World, start: Pose, goal: object, cfg: PlannerConfig, policy: LinearPolicy | None):
    """Validate an episode's inputs; the goal (world frame), policy, sensor, FOV grid and known-free map."""
    pol = policy or shipped_policy()
    goal_w = np.array(goal, dtype=float).reshape(2)
    validate_start_goal(world, start, goal_w, cfg.footprint)
    sensor = RangeSensor(cfg.fov, cfg.sensor_resolution)
    known = None
    if cfg.mode == "sound":
        _validate_initial_free(world, start, cfg.initial_free_radius)
        ray_gap = 2 * cfg.fov.radius * math.sin(cfg.sensor_resolution / 2)
        if ray_gap > cfg.sensor_assumption.min_width:
            raise InvalidArgument("sensor_resolution", f"{math.degrees(cfg.sensor_resolution):g} deg leaves "
                                  f"{ray_gap * 100:.1f} cm between rays at the FOV radius, wider than the sensor "
                                  f"assumption's {cfg.sensor_assumption.min_width * 100:g} cm (sound mode)")
        reach = min(cfg.max_steps * cfg.dt_max + cfg.fov.radius + 2.0, 150.0)  # m: as far as the robot can see
        known = KnownFree((start.x - reach, start.y - reach, start.x + reach, start.y + reach),
                          cfg.known_free_cell, cfg.sensor_assumption)
        known.add_disc(start.position, cfg.initial_free_radius)
    return goal_w, pol, sensor, cfg.fov.grid(), known


def _one_step(k: int, world: World, pose: Pose, goal_w: np.ndarray, cfg: PlannerConfig, pol: LinearPolicy,
              sensor: RangeSensor, grid: np.ndarray, prev_ellipse: Ellipse | None, known: KnownFree | None):
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    ranges = sensor.ranges(world, pose)
    pts_local = sensor.points(pose, ranges)
    if known is not None:
        known.add_scan(pose.position, pose.theta, sensor.ray_angles, ranges, cfg.fov.radius)
    timings["sensing"] = (time.perf_counter() - t0) * 1e3
    goal_local = pose.to_local(goal_w)[0]
    candidates = grid
    goal_in_fov = _in_fov(goal_local, cfg.fov)
    if goal_in_fov:
        candidates = np.vstack([grid, goal_local[None]])
    t0 = time.perf_counter()
    phi = features(candidates, pts_local, goal_local, cfg.fov.radius)
    timings["features"] = (time.perf_counter() - t0) * 1e3
    rec = StepRecord(k, pose.as_tuple(), len(pts_local), None, 0.0, None, None, False, [], timings)
    ellipse_w: Ellipse | None = None
    certs: list[dict] = []
    if cfg.mode in ("raw", "sound"):
        t0 = time.perf_counter()
        obstacles = pts_local
        if known is not None:  # the frontier of sensed-free space is an obstacle too
            obstacles = np.unique(np.vstack([pts_local, pose.to_local(
                known.frontier_points(pose.position, cfg.fov.radius + 3.0))]), axis=0)
        warm = _in_frame(prev_ellipse, pose) if cfg.warm_start and prev_ellipse is not None else None
        for _ in range(SOUND_ROUNDS):
            try:
                res = safety_filter(LocalScene(cfg.footprint, obstacles, grid, goal_local), backend=cfg.backend,
                                    warm_start=warm)
            except (InfeasibleScene, SolverFailed) as exc:
                timings["sdp"] = (time.perf_counter() - t0) * 1e3
                return rec, [], None, f"{type(exc).__name__}: {exc}"
            if known is None:
                break
            clear, met = known.ellipse_clear(res.ellipse.transformed(*pose.as_tuple()))
            rec.note = clear.detail
            if clear.passed:
                break
            met_corners = (met[:, None, :] + known.cell * np.array([[0, 0], [1, 0], [0, 1], [1, 1], [.5, .5]])
                           ).reshape(-1, 2)
            obstacles = np.unique(np.vstack([obstacles, pose.to_local(met_corners)]), axis=0)
            warm = res.ellipse if cfg.warm_start else None
        else:
            timings["sdp"] = (time.perf_counter() - t0) * 1e3
            return rec, [], None, f"the ellipse still reaches unsensed space after {SOUND_ROUNDS} rounds"
        timings["sdp"] = (time.perf_counter() - t0) * 1e3
        rec.solve = res.report.to_dict()
        feasible = res.feasible
        if goal_in_fov:
            feasible = np.append(feasible, res.ellipse(goal_local) < 0)
        t0 = time.perf_counter()
        # The monitor certifies against what was sensed; in sound mode the frontier (SDP inputs too) is
        # judged by the exact known-free check above, not by the level f >= 1 at its corners.
        ellipse_w, step_v = _world_frame(res.ellipse, pose, cfg.footprint, pose.to_world(pts_local))
        rec.ellipse = ellipse_w.to_dict()
        certs.append(certificate(step_v))
        if prev_ellipse is not None:
            tr = check_transition(prev_ellipse, ellipse_w, cfg.footprint, pose)
            certs.append(certificate(tr))
            step_ok = step_v.safe and tr.safe
        else:
            step_ok = step_v.safe
        timings["monitor"] = (time.perf_counter() - t0) * 1e3
        if not step_ok:
            rec.certificates = certs
            return rec, [], None, "monitor rejected the ellipse in the world frame"
    else:
        feasible = np.ones(len(candidates), dtype=bool)
    # Grid points inside the body (the grid starts at 0.2 m) are not waypoints: the robot is there already.
    feasible = feasible & ~cfg.footprint.contains(candidates)
    t0 = time.perf_counter()
    j = pol.choose(phi, feasible)
    timings["policy"] = (time.perf_counter() - t0) * 1e3
    if j is None:
        rec.certificates = certs
        return rec, [], None, "no feasible waypoint"
    wp_local = candidates[j]
    is_goal = goal_in_fov and j == len(candidates) - 1
    wp_world = pose.to_world(wp_local[None])[0]
    heading = pose.theta + math.atan2(wp_local[1], wp_local[0])
    t0 = time.perf_counter()
    path = shortest_path(pose, Pose(wp_world[0], wp_world[1], heading), cfg.turning_radius)
    timings["path"] = (time.perf_counter() - t0) * 1e3
    rec.waypoint = (float(wp_world[0]), float(wp_world[1]), heading)
    budget = min(cfg.dt_max, path.length if is_goal else max(0.0, path.length - SHORT_OF_WAYPOINT_M))
    motions = path.motions()
    if not motions or budget <= 0:
        rec.certificates = certs
        return rec, [], None, "waypoint reached without motion (path too short)"
    t0 = time.perf_counter()
    if cfg.mode in ("raw", "sound"):
        dt, motion_v = safe_duration(ellipse_w, cfg.footprint, motions, t_max=budget)
        certs.append(certificate(motion_v))
        executed = list(motion_v.inputs["motions"])
        ok = motion_v.safe and dt > 0
    else:
        dt, executed, ok = budget, _truncate(motions, budget), True
    timings["delta_t"] = (time.perf_counter() - t0) * 1e3
    rec.dt, rec.certificates, rec.safe = dt, certs, ok
    if not ok:
        return rec, [], None, "no safe motion (Delta-T = 0)"
    return rec, executed, ellipse_w, ""


def _world_frame(local: Ellipse, pose: Pose, footprint: Footprint, sensed: np.ndarray):
    """The robot-frame ellipse moved to the world frame, and the monitor's verdict there.

    The move is in floats: far from the world origin the coefficients grow and rounding can push an
    active body corner (f = -1 - 1e-9 in the robot frame) just past -1.  Scaling (P, q, r) by t > 1
    keeps {f <= 0} and makes every check easier, so up to two scaled copies are tried; the monitor
    decides each exactly.
    """
    e = local.transformed(*pose.as_tuple())
    for t in WORLD_FRAME_SCALES:
        scaled = e if t == 1.0 else Ellipse(e.P * t, e.q * t, e.r * t)
        verdict = check_step(scaled, footprint, pose, sensed)
        if verdict.safe:
            break
    return scaled, verdict


def _in_frame(world: Ellipse, pose: Pose) -> Ellipse:
    """A world-frame ellipse in the frame of ``pose`` (the inverse of ``Ellipse.transformed``)."""
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    return world.transformed(-(c * pose.x + s * pose.y), s * pose.x - c * pose.y, -pose.theta)


def _in_fov(p: np.ndarray, fov: FieldOfView) -> bool:
    r = math.hypot(*p)
    return 0 < r <= fov.radius and abs(math.atan2(p[1], p[0])) <= fov.half_angle


def _truncate(motions: list, duration: float) -> list:
    out, left = [], duration
    for m in motions:
        if left <= 0:
            break
        out.append(m.truncated(left))
        left -= out[-1].length
    return out
