"""The structured back-end against the reference on the same scene (the agreement tests).

Agreement: objectives within 1e-7 relative, feasible masks identical except at grid points whose
lambda_j lies within 1e-6 of 1, both answers certified.  Where the reference chain had to fall back
to SCS (first order, accurate to about 1e-6) the structured objective must not be higher.
"""

from __future__ import annotations

import multiprocessing
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .errors import InfeasibleScene
from .sdp import LocalScene, safety_filter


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


def compare(scene: LocalScene) -> Agreement:
    t0 = time.perf_counter()
    try:
        ref = safety_filter(scene)
    except InfeasibleScene:
        ref = None
    t1 = time.perf_counter()
    try:
        st = safety_filter(scene, backend="structured")
    except InfeasibleScene:
        st = None
    t2 = time.perf_counter()
    n = len(scene.obstacles)
    if ref is None or st is None:
        which = "both" if ref is None and st is None else ("reference only" if ref is None else "structured only")
        return Agreement(n, which, False, 0.0, "", 0, st is None, "infeasible" if st is None else "", True,
                         t1 - t0, t2 - t1)
    rel = (st.objective - ref.objective) / max(1.0, abs(ref.objective))
    near_one = (np.abs(ref.lam - 1) <= 1e-6) | (np.abs(st.lam - 1) <= 1e-6)
    mismatch = int(((ref.feasible != st.feasible) & ~near_one).sum())
    return Agreement(n, "", ref.report.paper_optimum, rel, ref.report.attempts[-1].solver, mismatch,
                     st.report.attempts[-1].solver == "STRUCTURED", st.report.attempts[0].status,
                     ref.verdict.safe and st.verdict.safe, t1 - t0, t2 - t1)


def compare_many(scenes: Sequence[LocalScene], workers: int = 1) -> list[Agreement]:
    """``compare`` on every scene, in ``workers`` spawned processes (one BLAS thread each)."""
    if workers <= 1:
        return [compare(s) for s in scenes]
    from concurrent.futures import ProcessPoolExecutor

    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        return list(pool.map(compare, scenes, chunksize=8))
