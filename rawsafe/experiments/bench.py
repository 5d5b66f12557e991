"""``rawsafe bench``: medians over repeated runs, with a baseline measured in the same run.

Filter baseline: the paper's SDP transcribed directly (PSD cone + log_det, objective
as written) for cvxpy + Clarabel with default settings, on the same scenes.
Monitor baseline: the same conditions evaluated in plain floating point, unchecked.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..core.checks import check_step
from ..core.ellipse import Ellipse
from ..core.footprint import Footprint, Pose
from ..core.motion import ArcMotion, LineMotion
from ..core.motion_check import check_motion, safe_duration
from ..filter import LocalScene, quadric_rows, safety_filter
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


def _ms(values: list[float]) -> str:
    return f"{np.median(values) * 1e3:8.1f}" if values else "       -"


def _p95(values: list[float]) -> str:
    return f"{np.percentile(values, 95) * 1e3:8.1f}" if values else "       -"


def bench_filter(repeats: int, seed: int, progress: bool = True) -> list[Row]:
    """Per size: the reference chain against the direct transcription, and the structured
    back-end against the reference chain, all on the same scenes in the same run."""
    from tqdm import tqdm

    rows = []
    sizes = (0, 20, 200, 1000)
    bar = tqdm(total=len(sizes) * repeats, desc="filter", disable=not progress, leave=False)
    for n in sizes:
        rng = np.random.default_rng(seed + n)
        ref = Row(f"filter reference, {n} points", [], 0, [], 0)
        st = Row(f"filter structured, {n} points", [], 0, [], 0)
        for _ in range(repeats):
            scene = random_scene(rng, n)
            for row, backend in ((ref, "reference"), (st, "structured")):
                t0 = time.perf_counter()
                try:
                    res = safety_filter(scene, backend=backend)
                    row.ours_ok += int(res.verdict.safe)
                except Exception:  # counted as a failure; bench must finish
                    pass
                row.ours.append(time.perf_counter() - t0)
            st.base.append(ref.ours[-1])
            st.base_ok = ref.ours_ok
            ok, sec = direct_transcription(scene)
            ref.base.append(sec)
            ref.base_ok += int(ok)
            bar.update()
        rows += [ref, st]
    bar.close()
    return rows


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
    cases = (("monitor step, 1000 points", lambda: check_step(e, fp, pose, scene.obstacles), plain_step, (e,)),
             ("monitor motion, line", lambda: check_motion(e, fp, line), plain_motion, (line,)),
             ("monitor motion, arc", lambda: check_motion(e, fp, arc), plain_motion, (arc,)),
             ("monitor safe_duration, 1 m arc", tune, plain_motion, (arc,)))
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


def format_table(rows: list[Row]) -> str:
    head = ("| case | rawsafe median ms | p95 ms | ok | baseline median ms | baseline ok | ratio |\n"
            "|---|---:|---:|---:|---:|---:|---:|")
    lines = [head]
    for r in rows:
        n = len(r.ours)
        ratio = np.median(r.ours) / np.median(r.base) if r.base else float("nan")
        lines.append(f"| {r.label} | {_ms(r.ours).strip()} | {_p95(r.ours).strip()} | {r.ours_ok}/{n} | "
                     f"{_ms(r.base).strip()} | {r.base_ok}/{len(r.base)} | {ratio:.2f} |")
    return "\n".join(lines)


STAGES = ("sensing", "features", "sdp", "monitor", "policy", "path", "delta_t")


def bench_planner() -> str:
    """Per-stage medians of every planning cycle of one episode on the default world: the sound mode (memory
    policy), the paper-faithful RAW (paper mode and agent; also with the previous cycle's ellipse as warm
    start), the paper mode with the memory policy, and AWGS.  ``delta_t`` holds the sound mode's swept-region
    search, ``policy`` the memory policy's ranking and manoeuvre search."""
    import dataclasses

    from ..io.scenario import default_scenario_path, load_scenario
    from ..planning import PlannerConfig, run_episode

    sc = load_scenario(default_scenario_path())
    lines = ["| planning cycle (default world) | steps | " + " | ".join(STAGES) + " | total median ms | total p95 ms |",
             "|---|---:|" + "---:|" * (len(STAGES) + 2)]
    totals = {}
    for label, mode, policy, warm in (("sound", "sound", "memory", False), ("RAW", "paper", "paper", False),
                                      ("RAW, warm start", "paper", "paper", True),
                                      ("paper mode, memory policy", "paper", "memory", False),
                                      ("AWGS", "awgs", "paper", False)):
        cfg = dataclasses.replace(PlannerConfig.from_scenario(sc, mode, policy), warm_start=warm)
        res = run_episode(sc.world, sc.start, sc.goal, cfg)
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
    return "\n".join(lines)


def run(repeats: int = 10, monitor_repeats: int = 200, seed: int = 7, progress: bool = True,
        planner: bool = True) -> str:
    rows = bench_filter(repeats, seed, progress) + bench_monitor(monitor_repeats, seed)
    note = ("baseline: filter reference = the SDP as written (PSD + log_det) with Clarabel defaults; filter "
            "structured = the reference chain; monitor = the same conditions in plain floats (sampled for "
            "motions), unchecked; 'ok' = certified answers (filter) / judged safe (monitor).")
    out = format_table(rows) + "\n" + note
    return out + ("\n\n" + bench_planner() if planner else "")
