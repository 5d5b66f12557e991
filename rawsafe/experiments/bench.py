"""``rawsafe bench``: medians over repeated runs, with baselines measured in the same run, one table each.

Filter: the structured back-end (compiled iteration and numpy iteration), the reference chain (cvxpy +
Clarabel, fallbacks), the reference program in Clarabel's own API (no cvxpy) and the paper's SDP transcribed
directly (PSD cone + log_det, objective as written, Clarabel defaults), on the same scenes.
Monitor: the exact checks against the same conditions evaluated in plain floating point, unchecked.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..core.checks import check_step
from ..core.ellipse import Ellipse
from ..core.footprint import Footprint, Pose
from ..core.motion import ArcMotion, LineMotion
from ..core.motion_check import check_motion, safe_duration
from ..filter import LocalScene, quadric_rows, safety_filter, structured
from ..filter.certify import certify
from .clarabel_direct import solve_clarabel_direct
from .scenes import random_scene


@dataclass
class Row:
    label: str
    ours: list[float]
    ours_ok: int
    base: list[float]
    base_ok: int


def direct_transcription(scene: LocalScene) -> tuple[bool, float]:
    """Solve the SDP exactly as written (PSD + log_det, Clarabel defaults); (optimal?, seconds)."""
    import cvxpy as cp

    P = cp.Variable((2, 2), symmetric=True)
    q = cp.Variable(2)
    r = cp.Variable()
    lam = cp.Variable(len(scene.grid), nonneg=True)
    nu = cp.Variable(nonneg=True)

    def f(pts: np.ndarray) -> cp.Expression:
        rows = quadric_rows(pts)
        return rows[:, 0] * P[0, 0] + rows[:, 1] * P[0, 1] + rows[:, 2] * P[1, 1] + pts @ q + r

    cons = [P >> np.eye(2), f(scene.footprint.vertices) <= -1, f(scene.grid) <= -1 + lam,
            f(scene.goal[None]) <= -1 + nu]
    if len(scene.obstacles):
        cons.append(f(scene.obstacles) >= 1)
    prob = cp.Problem(cp.Minimize(nu - cp.log_det(P) + cp.sum(lam)), cons)
    t0 = time.perf_counter()
    try:
        prob.solve(solver="CLARABEL")
        ok = prob.status == "optimal"
    except cp.error.SolverError:
        ok = False
    return ok, time.perf_counter() - t0


def _ms(values: list[float], digits: int = 1) -> str:
    return f"{np.median(values) * 1e3:8.{digits}f}" if values else "       -"


def _p95(values: list[float], digits: int = 1) -> str:
    return f"{np.percentile(values, 95) * 1e3:8.{digits}f}" if values else "       -"


@dataclass
class FilterRow:
    """One scene size: seconds per call of each back-end and of the SDP as written, and how many answers were
    certified (the direct transcription's: solved to optimality)."""

    points: int
    structured: list[float] = field(default_factory=list)
    numpy_iteration: list[float] = field(default_factory=list)
    reference: list[float] = field(default_factory=list)
    clarabel: list[float] = field(default_factory=list)
    written: list[float] = field(default_factory=list)
    ok: list[int] = field(default_factory=lambda: [0, 0, 0, 0])   # structured, reference, Clarabel's API, as written


def bench_filter(repeats: int, seed: int, progress: bool = True) -> list[FilterRow]:
    """Per size, on the same scenes in the same run: the structured back-end, the reference chain and the SDP
    as written (PSD cone + log_det, Clarabel defaults)."""
    from tqdm import tqdm

    rows = []
    sizes = (0, 20, 200, 1000)
    cold = FilterRow(-1)                  # the first call in the process: imports (scipy's LPs, cvxpy) included
    first = random_scene(np.random.default_rng(seed - 1), 0)
    for times, backend in ((cold.structured, "structured"), (cold.reference, "reference")):
        t0 = time.perf_counter()
        safety_filter(first, backend=backend)
        times.append(time.perf_counter() - t0)
    rows.append(cold)
    bar = tqdm(total=len(sizes) * repeats, desc="filter", disable=not progress, leave=False)
    for n in sizes:
        rng = np.random.default_rng(seed + n)
        row = FilterRow(n)
        for _ in range(repeats):
            scene = random_scene(rng, n)
            for k, (times, backend) in enumerate(((row.structured, "structured"), (row.reference, "reference"))):
                t0 = time.perf_counter()
                try:
                    row.ok[k] += int(safety_filter(scene, backend=backend).verdict.safe)
                except Exception:  # counted as a failure; bench must finish
                    pass
                times.append(time.perf_counter() - t0)
            if structured.compiled_iteration_available():
                structured.COMPILED = False
                t0 = time.perf_counter()
                safety_filter(scene, backend="structured")
                row.numpy_iteration.append(time.perf_counter() - t0)
                structured.COMPILED = True
            t0 = time.perf_counter()
            status, theta = solve_clarabel_direct(scene)
            row.clarabel.append(time.perf_counter() - t0)
            row.ok[2] += int(status == "Solved" and certify(scene, theta).accepted)
            solved, sec = direct_transcription(scene)
            row.written.append(sec)
            row.ok[3] += int(solved)
            bar.update()
        rows.append(row)
    bar.close()
    return rows


def format_filter_table(rows: list[FilterRow]) -> str:
    compiled = "compiled" if structured.compiled_iteration_available() else "numpy iteration, numba not installed"
    lines = [f"| obstacle points | structured ({compiled}) median ms | p95 ms | "
             "structured, numpy iteration median ms | reference chain median ms | p95 ms | "
             "Clarabel's own API median ms | SDP as written median ms | "
             "certified: structured / reference / Clarabel's API / as written | structured / reference | "
             "structured / Clarabel's API |", "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows[1:]:
        n = len(r.structured)
        lines.append(f"| {r.points} | {_ms(r.structured).strip()} | {_p95(r.structured).strip()} | "
                     f"{_ms(r.numpy_iteration).strip()} | {_ms(r.reference).strip()} | {_p95(r.reference).strip()} | "
                     f"{_ms(r.clarabel).strip()} | {_ms(r.written).strip()} | "
                     + " / ".join(f"{k}/{n}" for k in r.ok) + " | "
                     f"{np.median(r.structured) / np.median(r.reference):.3f} | "
                     f"{np.median(r.structured) / np.median(r.clarabel):.3f} |")
    cold = rows[0]
    lines.append(f"first call in a fresh process (0 points; imports, and loading or compiling the compiled iteration, "
                 f"included; not in the rows above): structured {_ms(cold.structured).strip()} ms, reference "
                 f"{_ms(cold.reference).strip()} ms")
    return "\n".join(lines)


def bench_monitor(repeats: int, seed: int) -> list[Row]:
    rng = np.random.default_rng(seed)
    scene = random_scene(rng, 1000)
    res = safety_filter(scene)
    e, fp, pose = res.ellipse, Footprint.square(1.0), Pose(0.0, 0.0, 0.0)

    def plain_step(e: Ellipse) -> bool:
        v = e(fp.at(pose))
        return bool(np.linalg.eigvalsh(e.P)[0] >= 1 and v.max() <= -1 and e(scene.obstacles).min() >= 1)

    # the motions a planner would execute: the certified prefixes of 1 m of driving
    line = [LineMotion(pose, safe_duration(e, fp, [LineMotion(pose, 1.0)])[0])]
    arc = [ArcMotion(pose, safe_duration(e, fp, [ArcMotion(pose, 1.0, 1, 1, 1.0)])[0], 1, 1, 1.0)]

    def plain_motion(motions: list) -> bool:
        m = motions[0]
        return bool(max(e(fp.at(m.pose_at(s))).max() for s in np.linspace(0, m.length, 32)) <= 0)

    # also time the Delta-T search itself (float proposal + exact certification)
    def tune() -> object:
        return safe_duration(e, fp, [ArcMotion(pose, 1.0, 1, 1, 1.0)])[1]

    rows = []
    cases = (("step, 1000 points", lambda: check_step(e, fp, pose, scene.obstacles), plain_step, (e,)),
             ("motion, line", lambda: check_motion(e, fp, line), plain_motion, (line,)),
             ("motion, arc", lambda: check_motion(e, fp, arc), plain_motion, (arc,)),
             ("step, 1000 points, and the arc", lambda: _both(check_step(e, fp, pose, scene.obstacles),
                                                              check_motion(e, fp, arc)),
              lambda m: plain_step(e) and plain_motion(m), (arc,)),
             ("safe_duration, 1 m arc", tune, plain_motion, (arc,)))
    for label, ours, base, args in cases:
        row = Row(label, [], 0, [], 0)
        for _ in range(repeats):
            t0 = time.perf_counter()
            row.ours_ok += int(ours().safe)
            row.ours.append(time.perf_counter() - t0)
            t0 = time.perf_counter()
            row.base_ok += int(base(*args))
            row.base.append(time.perf_counter() - t0)
        rows.append(row)
    return rows


def _both(a: object, b: object) -> object:
    """The verdict that is safe when both are (for timing two checks as one row)."""
    return a if not a.safe else b


def format_monitor_table(rows: list[Row]) -> str:
    lines = ["| monitor check | exact median ms | exact p95 ms | judged safe | float, unchecked median ms | "
             "float judged safe | exact / float |", "|---|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r.label} | {_ms(r.ours, 2).strip()} | {_p95(r.ours, 2).strip()} | "
                     f"{r.ours_ok}/{len(r.ours)} | {_ms(r.base, 2).strip()} | {r.base_ok}/{len(r.base)} | "
                     f"{np.median(r.ours) / np.median(r.base):.2f} |")
    return "\n".join(lines)


STAGES = ("sensing", "features", "sdp", "monitor", "policy", "path", "delta_t")


def bench_planner() -> str:
    """Per-stage medians of every planning cycle of one episode on the default world: the sound mode (memory
    policy), the paper-faithful RAW (paper mode and agent; also with the previous cycle's ellipse as warm
    start), the paper mode with the memory policy, and AWGS; with numba, the sound mode and RAW again with
    every loop in numpy (the solver's iteration and the planner's), the baseline of the compiled ones.
    ``delta_t`` holds the sound mode's swept-region search, ``policy`` the memory policy's ranking and
    manoeuvre search."""
    import dataclasses

    from ..filter import structured
    from ..io.scenario import default_scenario_path, load_scenario
    from ..planning import PlannerConfig, compiled, run_episode

    sc = load_scenario(default_scenario_path())
    t0 = time.perf_counter()
    compiled.warm_up()
    load_s = time.perf_counter() - t0
    lines = ["| planning cycle (default world) | steps | " + " | ".join(STAGES) + " | total median ms | total p95 ms |",
             "|---|---:|" + "---:|" * (len(STAGES) + 2)]
    totals = {}
    from ..core.bounds import ErrorBounds
    from ..core.drift import OdometryDrift

    typical = dict(range_m=0.03, tracking_m=0.02, decel=1.0)
    runs = [("sound", "sound", "memory", False, True),
            ("sound, map-frame bounds", "sound", "memory", False, True,
             ErrorBounds(pose_m=0.05, pose_rad=math.radians(1.0), **typical)),
            ("sound, odometry drift", "sound", "memory", False, True,
             ErrorBounds(pose_m=0.05, pose_rad=math.radians(1.0), **typical,
                         odometry=OdometryDrift(0.01, 0.02, math.radians(0.5), math.radians(1.0)))),
            ("RAW", "paper", "paper", False, True),
            ("RAW, warm start", "paper", "paper", True, True),
            ("paper mode, memory policy", "paper", "memory", False, True), ("AWGS", "awgs", "paper", False, True)]
    if compiled.AVAILABLE:
        runs += [("sound, numpy loops", "sound", "memory", False, False), ("RAW, numpy loops", "paper", "paper", False,
                                                                            False)]
    for label, mode, policy, warm, use_compiled, *bounds in runs:
        cfg = dataclasses.replace(PlannerConfig.from_scenario(sc, mode, policy), warm_start=warm,
                                  **({"bounds": bounds[0]} if bounds else {}))
        saved = structured.COMPILED, compiled.AVAILABLE
        structured.COMPILED, compiled.AVAILABLE = use_compiled and saved[0], use_compiled and saved[1]
        try:
            res = run_episode(sc.world, sc.start, sc.goal, cfg)
        finally:
            structured.COMPILED, compiled.AVAILABLE = saved
        per = {k: [s.timings_ms.get(k, 0.0) for s in res.steps] for k in STAGES}
        tot = [sum(s.timings_ms.values()) for s in res.steps]
        totals[label] = float(np.median(tot))
        lines.append(f"| {label} ({res.status}) | {len(res.steps)} | "
                     + " | ".join(f"{np.median(per[k]):.1f}" for k in STAGES)
                     + f" | {np.median(tot):.1f} | {np.percentile(tot, 95):.1f} |")
    warm = totals["RAW, warm start"] / totals["RAW"]
    lines.append(f"RAW / AWGS cycle time (same run): {totals['RAW'] / totals['AWGS']:.1f}x, sound / RAW "
                 f"{totals['sound'] / totals['RAW']:.1f}x, warm / cold start {warm:.2f}x; "
                 "the paper reports 98.36 +- 8.68 ms per RAW step (MATLAB/CVX).")
    lines.append(f"sound cycle with odometry drift (1 cm + 2 %, 0.5 deg + 1 deg/m; range 3 cm, tracking 2 cm, braking "
                 f"1 m/s^2) / without bounds (same run): {totals['sound, odometry drift'] / totals['sound']:.2f}x; "
                 f"with the same errors as a map-frame pose bound (5 cm / 1 deg): "
                 f"{totals['sound, map-frame bounds'] / totals['sound']:.2f}x")
    if compiled.AVAILABLE:
        lines.append(f"compiled / numpy loops (same run): sound {totals['sound'] / totals['sound, numpy loops']:.2f}x, "
                     f"RAW {totals['RAW'] / totals['RAW, numpy loops']:.2f}x; the planner's compiled loops loaded (or "
                     f"compiled) in {load_s:.2f} s before the first episode")
    return "\n".join(lines)


def bench_shield(calls: int = 300, seed: int = 7) -> str:
    """The command shield's call (add_scan + filter) with a 360-ray 0.5 deg lidar (180 deg) and a 720-ray one
    (full circle), both at 5 m, exact, under odometry drift and with a stated obstacle speed, on a drive among
    random discs, beside what the simulated world costs in the same run: ray casting the same scan (the
    simulator's share of a step) -- the cost a user adds by shielding a controller."""
    import math

    from ..planning.sensing import Lidar, RangeSensor
    from ..shield import Shield
    from ..world import Circle, World

    rng = np.random.default_rng(seed)
    discs: list[Circle] = []
    while len(discs) < 40:
        c = rng.uniform(-15, 15, 2)
        if np.hypot(*c) > 2.5:
            discs.append(Circle(c, float(rng.uniform(0.3, 1.0))))
    world = World((-20, -20, 20, 20), tuple(discs))
    from ..core.bounds import EXACT, ErrorBounds
    from ..core.drift import OdometryDrift

    drift = ErrorBounds(range_m=0.03, tracking_m=0.02,
                        odometry=OdometryDrift(0.01, 0.02, math.radians(0.5), math.radians(1.0)))
    moving = ErrorBounds(decel=1.0, obstacle_speed=1.5)
    rows, notes = [], []
    for count, bounds in ((360, EXACT), (720, EXACT), (720, drift), (720, moving)):
        lidar = Lidar(angle_min=-math.radians(0.5) * count / 2, angle_increment=math.radians(0.5), count=count,
                      range_max=5.0)
        sensor, body = RangeSensor(lidar=lidar), Footprint.rectangle(0.4, 0.3, 0.2)
        shield = Shield(body, lidar, Pose(0.0, 0.0, 0.0), no_return="free", bounds=bounds)
        pose, call, cast, actions = Pose(0.0, 0.0, 0.0), [], [], {}
        for k in range(calls):
            t0 = time.perf_counter()
            ranges = sensor.ranges(world, pose)
            t1 = time.perf_counter()
            shield.add_scan(ranges, pose)
            d = shield.filter(0.5, 0.6 * math.sin(k / 15), 0.05, pose)
            t2 = time.perf_counter()
            cast.append(t1 - t0)
            call.append(t2 - t1)
            actions[d.action] = actions.get(d.action, 0) + 1
            if d.motions:
                end = d.motions[-1].end
                pose = Pose(end.x, end.y, math.remainder(end.theta, 2 * math.pi))
        name = f"{count} rays ({count // 2} deg)" + ("" if bounds.exact else ", obstacle speed 1.5 m/s, braking 1 m/s^2"
                                                   if bounds.moving else ", odometry drift + range, tracking")
        rows.append(f"| {name}: add_scan + filter | {calls} | {_ms(call, 2)} | {_p95(call, 2)} |\n"
                    f"| {name}: ray casting the scan alone | {calls} | {_ms(cast, 2)} | {_p95(cast, 2)} |\n")
        notes.append(f"{name}: {', '.join(f'{k} {v}' for k, v in sorted(actions.items()))}, "
                     f"shield / ray-cast median {np.median(call) / np.median(cast):.1f}x")
    return ("| shield (0.5 deg lidar, 5 m; 20 Hz commands) | calls | median ms | p95 ms |\n|---|---:|---:|---:|\n"
            + "".join(rows) + "decisions: " + "; ".join(notes))


def run(repeats: int = 10, monitor_repeats: int = 200, seed: int = 7, progress: bool = True,
        planner: bool = True, maps: tuple[str, str] | None = None, map_table: bool = True) -> str:
    from .map_bench import bench_maps

    out = (format_filter_table(bench_filter(repeats, seed, progress)) + "\n\n"
           + format_monitor_table(bench_monitor(monitor_repeats, seed)) + "\n\n" + bench_shield(seed=seed))
    return out + ("\n\n" + bench_planner() if planner else "") + \
        ("\n\n" + bench_maps(*(maps or ()), seed=seed) if map_table else "")
