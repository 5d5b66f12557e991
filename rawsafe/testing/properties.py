"""The named safety properties (filter, degenerate, step, episode), as checks that return their violations.

Each check re-derives what it asserts from the raw numbers, in rational arithmetic, rather than
trusting the monitor's verdict alone, so a monitor bug shows up as a violation:

* ``filter``  -- on a local scene, the SDP's ellipse has every body corner at f <= -1, every
  obstacle point at f >= 1 and P - I >= 0 (all decided exactly), the monitor accepts it, and
  the feasible mask equals f(gamma_j) < 0 decided exactly (on 64 sampled grid points).
* ``degenerate`` -- the filter property on a degenerate scene (``rawsafe.experiments.scenes``: 1-3
  points, collinear points, points at the grid's edge or far outside it, hugging one side, repeated),
  where a certified ellipse obviously exists, and the structured back-end answered it itself (no
  fallback, no ``SolverFailed``).
* ``step``    -- from a random pose, one planning cycle's executed motion touches no obstacle (ground
  truth) and every certificate re-verifies; in paper mode it keeps every body corner at f_t <= 0
  (sampled every 1 cm, each sample decided exactly) and the next body C_{t+1} lies in Gamma_t^{t+1}
  (corners at f_t <= 0 and f_{t+1} <= -1, the next cycle's ellipse); in sound mode the body's outline,
  sampled every 1 cm along the motion, lies in cells the known-free map knows free.
* ``episode`` -- an episode has no ground-truth collision, every certificate of an executed motion
  re-verifies (a step the monitor rejected must re-verify to the same failed checks), and it ends
  with a stated status.

An empty list means the property holds.  A stop (``InfeasibleScene``, a fail-safe stop) is a
safe outcome, never a violation.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

from ..core import exact
from ..core.certificate import verify_certificate
from ..core.ellipse import Ellipse
from ..core.motion import motion_from_dict
from ..errors import InfeasibleScene, SolverFailed
from ..filter import LocalScene, safety_filter
from ..io.scenario import Scenario
from ..modes import Mode
from ..planning import Planner, PlannerConfig, run_episode
from ..planning.records import EpisodeStatus
from ..world import motion_collides

#: the properties rawsafe fuzz runs (``faults``: rawsafe.testing.faults)
PROPERTIES = ("filter", "degenerate", "step", "episode", "faults", "errors", "moving")
#: the bounds the errors property states: 5 cm and 1 deg of pose, 3 cm of range, 2 cm of path tracking
TYPICAL_BOUNDS = {"pose_m": 0.05, "pose_deg": 1.0, "range_m": 0.03, "tracking_m": 0.02}
#: ... and with odometry: drift of 1 cm + 2 % of travel, 0.5 deg + 1 deg/m (the localiser's pose error as above)
TYPICAL_DRIFT = [0.01, 0.02, 0.5, 1.0]
#: The end states a safe episode may have (collided is a violation).
EPISODE_STATUSES = tuple(s for s in EpisodeStatus if s != EpisodeStatus.COLLIDED)
MOTION_SAMPLE_M = 0.01
OUTLINE_SAMPLE_M = 0.02


def _f_exact(e: Ellipse, points: np.ndarray) -> list[Fraction]:
    F = e.exact_coefficients()
    return [exact.quadric_value(*F, Fraction(float(x)), Fraction(float(y))) for x, y in np.asarray(points)]


def _cone_exact(e: Ellipse) -> bool:
    """P - I >= 0, exactly."""
    p11, p12, p22 = (Fraction(float(v)) for v in (e.P[0, 0], e.P[0, 1], e.P[1, 1]))
    return p11 >= 1 and p22 >= 1 and (p11 - 1) * (p22 - 1) - p12 * p12 >= 0


def _outcomes(checks) -> dict:
    """{check name: passed} of Check objects or of their JSON records."""
    return {c["name"] if isinstance(c, dict) else c.name: c["passed"] if isinstance(c, dict) else c.passed
            for c in checks}


def filter_property(scene: LocalScene, backend: str = "structured") -> list[str]:
    """The filter-level property on one local scene (robot frame)."""
    try:
        res = safety_filter(scene, backend=backend)
    except InfeasibleScene:
        return []
    return _filter_violations(scene, res)


def degenerate_property(scene: LocalScene) -> list[str]:
    """The degenerate-scene property: a certified ellipse from the structured back-end itself."""
    try:
        res = safety_filter(scene, backend="structured")
    except (InfeasibleScene, SolverFailed) as exc:
        return [f"{type(exc).__name__} on a scene with an obvious certified ellipse: {exc}"]
    out = _filter_violations(scene, res)
    if res.report.attempts[-1].solver != "STRUCTURED":
        out.append("the structured back-end fell back to the reference: "
                   + "; ".join(f"{a.settings}: {a.status} {a.reason}" for a in res.report.attempts[:-1]))
    return out


def _filter_violations(scene: LocalScene, res) -> list[str]:
    e, out = res.ellipse, []
    if not res.verdict.safe:
        out.append(f"the monitor rejected the returned ellipse: {res.verdict}")
    worst_corner = max(_f_exact(e, scene.footprint.vertices))
    if worst_corner > -1:
        out.append(f"a body corner has f = {float(worst_corner):.6g} > -1")
    if len(scene.obstacles):
        worst_obstacle = min(_f_exact(e, scene.obstacles))
        if worst_obstacle < 1:
            out.append(f"an obstacle point has f = {float(worst_obstacle):.6g} < 1")
    if not _cone_exact(e):
        out.append(f"P - I is not positive semidefinite: P = {e.P.tolist()}")
    idx = np.random.default_rng(len(scene.grid)).choice(len(scene.grid), min(64, len(scene.grid)), replace=False)
    for j, f in zip(idx, _f_exact(e, scene.grid[idx]), strict=True):
        if bool(res.feasible[j]) != (f < 0):
            out.append(f"grid point {j} = {scene.grid[j].tolist()}: mask {bool(res.feasible[j])}, f = {float(f):.3g}")
            break
    return out


def step_property(sc: Scenario, mode: str | None = None) -> list[str]:
    """The step-level property: one cycle from ``sc.start`` and, in paper mode, the next cycle's ellipse."""
    cfg = PlannerConfig.from_scenario(sc, mode)
    if cfg.mode == Mode.AWGS:
        raise ValueError("the step-level property needs a safety argument: mode 'paper' or 'sound'")
    planner = Planner(sc.world, sc.start, sc.goal, cfg)
    first = planner.cycle(0, sc.start, None)
    if first.stop:
        return []
    rec, motions, ellipse = first.record, first.motions, first.ellipse
    out = [f"certificate {c.get('kind')} does not re-verify" for c in rec.certificates
           if not verify_certificate(c).valid] + _chain_violations(sc.start.as_tuple(), [rec])
    fp = cfg.footprint
    if motion_collides(sc.world, fp, list(motions)) is not None:
        out.append("the executed motion touches an obstacle (ground truth)")
    if cfg.mode == Mode.SOUND:
        return out + _known_free_violations(planner.known, fp, motions, rec.known_free)
    for m in motions:
        n = max(2, math.ceil(m.length / MOTION_SAMPLE_M) + 1)
        for s in np.linspace(0.0, m.length, n):
            worst = max(_f_exact(ellipse, fp.at(m.pose_at(s))))
            if worst > 0:
                out.append(f"the executed motion leaves the ellipse: f = {float(worst):.3g} at s = {s:.3f} m")
                break
    end = motions[-1].end
    corners = fp.at(end)
    if max(_f_exact(ellipse, corners)) > 0:
        out.append("C_{t+1} is not inside Psi_t")
    second = planner.cycle(1, end, ellipse)
    rec2, ellipse2 = second.record, second.ellipse
    if ellipse2 is not None and max(_f_exact(ellipse2, corners)) > -1:
        out.append("C_{t+1} is not inside Psi_{t+1} at the body level f <= -1")
    out += [f"certificate {c.get('kind')} of cycle t+1 does not re-verify" for c in rec2.certificates
            if not verify_certificate(c).valid]
    return out


def _known_free_violations(known, footprint, motions, recorded: dict | None) -> list[str]:
    """Sound mode: the recorded known-free check passed, and the body's outline sampled every 1 cm along the
    motion (every OUTLINE_SAMPLE_M along its edges) lies in cells the map knows free, each point's cell found
    in exact arithmetic."""
    out = [] if recorded and recorded.get("passed") else ["the executed motion has no passing known-free check"]
    h, ox, oy = Fraction(known.cell), Fraction(float(known.origin[0])), Fraction(float(known.origin[1]))
    v = footprint.vertices
    e = np.roll(v, -1, axis=0) - v
    outline = np.vstack([v[k] + np.outer(np.linspace(0, 1, max(2, math.ceil(np.hypot(*e[k]) / OUTLINE_SAMPLE_M)),
                                                     endpoint=False), e[k]) for k in range(len(v))])
    for m in motions:
        for s in np.linspace(0.0, m.length, max(2, math.ceil(m.length / MOTION_SAMPLE_M) + 1)):
            for x, y in m.pose_at(s).to_world(outline):
                u, w = (Fraction(float(x)) - ox) / h, (Fraction(float(y)) - oy) / h
                i, j = math.floor(u), math.floor(w)
                # a point on a cell boundary belongs to the cells on both sides (closed cells)
                cells = [(i - a, j - b) for a in ((0, 1) if u == i else (0,)) for b in ((0, 1) if w == j else (0,))]
                if not any(0 <= ci < known.known.shape[0] and 0 <= cj < known.known.shape[1] and known.known[ci, cj]
                           for ci, cj in cells):
                    return out + [f"the body at s = {s:.3f} m of a motion reaches the unknown point ({x:.3f}, {y:.3f})"]
    return out


def _same_pose(a: tuple, b: tuple) -> bool:
    return a[0] == b[0] and a[1] == b[1] and math.remainder(a[2], 2 * math.pi) == math.remainder(b[2], 2 * math.pi)


def _chain_violations(start: tuple, steps) -> list[str]:
    """The robot never jumps: each cycle starts where the last executed motion ended, and each executed motion
    starts exactly where the one before it ended (positions exactly, headings modulo 2 pi)."""
    out, here = [], start
    for s in steps:
        if not _same_pose(s.pose, here):
            out.append(f"step {s.step}: the cycle starts at {s.pose}, the robot is at {here}")
        for k, d in enumerate(s.motions):
            m = motion_from_dict(d)
            if not _same_pose(m.start.as_tuple(), here):
                out.append(f"step {s.step}: motion {k} starts at {m.start.as_tuple()}, the robot is at {here}")
            here = m.end.as_tuple()
    return out


def episode_property(sc: Scenario, mode: str | None = None) -> tuple[list[str], dict]:
    """The episode-level property; also returns the episode's summary (status, steps, length)."""
    res = run_episode(sc.world, sc.start, sc.goal, PlannerConfig.from_scenario(sc, mode))
    out = _chain_violations(sc.start.as_tuple(), res.steps)
    if res.status == EpisodeStatus.COLLIDED:
        out.append(f"ground-truth collision at {res.collision_pose.as_tuple()} after {len(res.steps)} steps")
    elif res.status not in EPISODE_STATUSES:
        out.append(f"unexpected status {res.status!r}")
    for s in res.steps:
        for c in s.certificates:
            v = verify_certificate(c)
            if s.safe and not v.valid:
                out.append(f"step {s.step}: the {c.get('kind')} certificate of an executed motion does not re-verify")
            elif not s.safe and _outcomes(v.checks) != _outcomes(c.get("checks", [])):
                out.append(f"step {s.step}: the recorded {c.get('kind')} verdict is not reproduced")
    return out, {"status": str(res.status), "steps": len(res.steps), "length_m": res.path_length, "reason": res.reason}


def errors_property(sc: Scenario, seed: int, worst: bool, scale: float = 1.0, odometry: bool = False
                    ) -> tuple[list[str], dict]:
    """The errors property: the sound planner states TYPICAL_BOUNDS (with ``odometry``, also TYPICAL_DRIFT: the
    certificate then rests on odometry) and the simulated robot errs by ``scale`` times them (random, or
    worst-case-seeking; with ``odometry`` its odometry drifts too), its scans and collisions judged at its true
    pose.  Within the
    bounds (scale <= 1) a collision or a log that does not verify is a violation; beyond them the outcome is
    only reported (the summary's status) -- how often that collides is what the bounds are for."""
    import math

    from ..core.episode import verify_episode
    from ..io.scenario import scenario_bounds
    from ..planning.simulated_error import SimulatedError

    bounds = scenario_bounds({**TYPICAL_BOUNDS, **({"odometry": TYPICAL_DRIFT} if odometry else {})})
    cfg = PlannerConfig.from_scenario(sc, "sound")
    cfg = type(cfg)(**{**{f: getattr(cfg, f) for f in cfg.__dataclass_fields__}, "bounds": bounds})
    drift = bounds.odometry
    error = SimulatedError(scale * bounds.pose_m, scale * bounds.pose_rad, scale * bounds.range_m,
                           scale * bounds.tracking_m, seed=seed, worst=worst,
                           **({"drift_m": scale * drift.position_m, "drift_per_m": scale * drift.position_per_m,
                               "drift_rad": scale * drift.heading_rad,
                               "drift_rad_per_m": scale * drift.heading_rad_per_m} if drift else {}))
    lines: list[bytes] = []
    res = run_episode(sc.world, sc.start, sc.goal, cfg, log=lines.append, error=error)
    verdict = verify_episode(lines).verdict
    out = []
    if scale <= 1.0:
        if res.status == EpisodeStatus.COLLIDED:
            out.append(f"ground-truth collision at {res.collision_pose.as_tuple()} after {len(res.steps)} steps "
                       f"with {error.describe()} inside the stated bounds")
        if verdict != "certified":
            out.append(f"the log with errors inside its stated bounds is {verdict}")
    return out, {"status": str(res.status), "steps": len(res.steps), "length_m": res.path_length,
                 "reason": res.reason, "verdict": verdict, "scale": scale, "worst": worst, "odometry": odometry,
                 "pose_error_deg": math.degrees(error.pose_rad)}
