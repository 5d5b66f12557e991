"""Local worker processes for campaigns and corpora: spawned, one BLAS thread each."""

from __future__ import annotations

import multiprocessing
import os
from concurrent.futures import ProcessPoolExecutor


def process_pool(workers: int) -> ProcessPoolExecutor:
    """A spawn-context pool of ``workers`` processes.  One BLAS thread per process: the 6 x 6 systems
    gain nothing from threads, and idle OpenBLAS threads spinning on a busy core cost the other
    workers their time (set before the children start, which is when they read it)."""
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    return ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))
