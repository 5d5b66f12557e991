"""The structured back-end against the reference on the same scene (the agreement tests).

Agreement: objectives within 1e-7 relative, feasible masks identical except at grid points whose
lambda_j lies within 1e-6 of 1, both answers certified.  Where the reference chain had to fall back
to SCS (first order, accurate to about 1e-6) the structured objective must not be higher.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import InfeasibleScene, SolverFailed
from ..filter import LocalScene, safety_filter
from .scenes import corpus, random_scene


@dataclass(frozen=True)
class Agreement:
    points: int
    infeasible: str               # "" | "both" | "reference only" | "structured only"
    paper_optimum: bool           # the reference found the paper's optimum (not an unbounded-scene rule)
    relative_error: float         # (structured - reference objective) / max(1, |reference objective|)
    reference_solver: str         # the solver whose answer the reference chain accepted
    mask_mismatch: int            # grid points with different masks and neither lambda within 1e-6 of 1
    structured_answered: bool     # the structured back-end's own answer was accepted (no fallback)
    first_status: str             # the structured back-end's status
    safe: bool                    # both answers certified by the monitor
    seconds_reference: float
    seconds_structured: float
    solver_failed: str = ""       # "" | "reference" | "structured" | "reference and structured": SolverFailed
    program: str = ""             # what the structured answer solved (the paper's program or a rule)


def degenerate_scenes(rng: np.random.Generator) -> list[LocalScene]:
    """50 scenes: obstacles hugging one side of the body, collinear points, empty clouds."""
    out = []
    for _ in range(20):
        side = rng.uniform(0.52, 0.6)
        ys = rng.uniform(-0.45, 0.45, rng.integers(1, 30))
        out.append(LocalScene.build(np.stack([np.full(len(ys), side), ys], axis=1), goal=rng.uniform(-40, 40, 2)))
    for _ in range(20):
        a, b = rng.uniform(1, 4, 2) * rng.choice([-1, 1], 2), rng.uniform(-3, 3, 2)
        t = np.unique(rng.uniform(0, 1, rng.integers(2, 200)))
        out.append(LocalScene.build(a + t[:, None] * b, goal=rng.uniform(-40, 40, 2)))
    out += [random_scene(rng, 0) for _ in range(10)]
    return out


def agreement_corpus(count: int = 500, seed: int = 7007, high: int = 5000) -> list[LocalScene]:
    """The seeded agreement corpus: the 50 degenerate scenes, then random scenes with 0-``high`` points."""
    scenes = degenerate_scenes(np.random.default_rng(seed))
    return scenes + corpus(seed, count - len(scenes), low=0, high=high)


def summary(results: Sequence[Agreement]) -> str:
    """The corpus in a few lines: counts, objective differences by reference solver, fallbacks, times."""
    feasible = [r for r in results if not r.infeasible]
    optimum = [r for r in feasible if r.paper_optimum]
    vs_clarabel = [r for r in optimum if r.reference_solver == "CLARABEL"]
    clarabel = np.array([abs(r.relative_error) for r in vs_clarabel])
    other = sorted(r.relative_error for r in optimum if r.reference_solver != "CLARABEL")
    t_st = np.array([r.seconds_structured for r in feasible]) * 1e3
    t_ref = np.array([r.seconds_reference for r in feasible]) * 1e3
    both = sum(r.infeasible == "both" for r in results)
    unbounded = sum(r.first_status == "unbounded" for r in results)
    lines = [
        f"scenes {len(results)} (points 0-{max(r.points for r in results)}), infeasible for both {both}, "
        f"unbounded {unbounded}",
        f"answered by the structured back-end itself {sum(r.structured_answered for r in feasible)}/{len(feasible)}, "
        f"all certified {all(r.safe for r in feasible)}",
        f"vs Clarabel answers ({len(clarabel)}): |relative objective difference| max {clarabel.max():.2g}, "
        f"median {np.median(clarabel):.2g}; mask mismatches {sum(r.mask_mismatch for r in vs_clarabel)}",
        f"vs other reference answers ({len(other)}, SCS): structured - reference, relative: "
        + ", ".join(f"{x:.2g}" for x in other),
        f"time per filter call (this run, workers sharing the cores): structured median {np.median(t_st):.1f} ms, "
        f"reference median {np.median(t_ref):.0f} ms",
    ]
    return "\n".join(lines)


def degenerate_summary(results: Sequence[Agreement], families: Sequence[str]) -> str:
    """A corpus whose scenes take ``families`` in turn (``rawsafe.testing.degenerate``), per family: scenes, solver
    failures and fallbacks of either back-end, structured answers that are not certified-optimal for the paper's
    program (inaccurate, or an unbounded-scene rule), and the structured back-end's time."""
    lines = ["| family | scenes | SolverFailed (structured / reference) | structured fell back | inaccurate "
             "| unbounded rules | structured ms median / max |", "|---|---:|---:|---:|---:|---:|---:|"]
    for k, family in enumerate(families):
        rows = list(results[k::len(families)])
        t = np.array([r.seconds_structured for r in rows]) * 1e3
        st = sum("structured" in r.solver_failed for r in rows)
        ref = sum("reference" in r.solver_failed for r in rows)
        lines.append(f"| {family} | {len(rows)} | {st} / {ref} | {sum(not r.structured_answered for r in rows)} | "
                     f"{sum(r.first_status == 'inaccurate' for r in rows)} | "
                     f"{sum(r.program.startswith('unbounded') for r in rows)} | {np.median(t):.1f} / {t.max():.0f} |")
    return "\n".join(lines)


def compare(scene: LocalScene) -> Agreement:
    failed = []
    t0 = time.perf_counter()
    try:
        ref = safety_filter(scene, backend="reference")
    except InfeasibleScene:
        ref = None
    except SolverFailed:
        ref = None
        failed.append("reference")
    t1 = time.perf_counter()
    try:
        st = safety_filter(scene, backend="structured")
    except InfeasibleScene:
        st = None
    except SolverFailed:
        st = None
        failed.append("structured")
    t2 = time.perf_counter()
    n = len(scene.obstacles)
    if ref is None or st is None:
        which = "both" if ref is None and st is None else ("reference only" if ref is None else "structured only")
        return Agreement(n, which, False, 0.0, "", 0, st is None, "infeasible" if st is None else "", True,
                         t1 - t0, t2 - t1, " and ".join(failed))
    rel = (st.objective - ref.objective) / max(1.0, abs(ref.objective))
    near_one = (np.abs(ref.lam - 1) <= 1e-6) | (np.abs(st.lam - 1) <= 1e-6)
    mismatch = int(((ref.feasible != st.feasible) & ~near_one).sum())
    return Agreement(n, "", ref.report.paper_optimum, rel, ref.report.attempts[-1].solver, mismatch,
                     st.report.attempts[-1].solver == "STRUCTURED", st.report.attempts[0].status,
                     ref.verdict.safe and st.verdict.safe, t1 - t0, t2 - t1, "", st.report.program)


def compare_many(scenes: Sequence[LocalScene], workers: int = 1) -> list[Agreement]:
    """``compare`` on every scene, in ``workers`` spawned processes (one BLAS thread each)."""
    if workers <= 1:
        return [compare(s) for s in scenes]
    from ..parallel import process_pool

    with process_pool(workers) as pool:
        return list(pool.map(compare, scenes, chunksize=8))
