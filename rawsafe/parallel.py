"""Running independent tasks on local worker processes or on a Dask cluster (campaigns, corpora, experiments)."""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any

from ._extras import require


def process_pool(workers: int, **kwargs: Any) -> ProcessPoolExecutor:
    """A spawn-context pool of ``workers`` processes.  One BLAS thread per process: the 6 x 6 systems
    gain nothing from threads, and idle OpenBLAS threads spinning on a busy core cost the other
    workers their time (set before the children start, which is when they read it)."""
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    return ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"), **kwargs)


def run_tasks(func: Callable[..., Any], tasks: Iterable[tuple], *, workers: int = 1, scheduler: str | None = None,
              **pool_kwargs: Any) -> Iterator[Any]:
    """Yield ``func(*task)`` for every task as each finishes: in this process (workers <= 1), on ``workers``
    spawned processes, or on the Dask cluster at ``scheduler`` ("tcp://host:port", extra ``distributed``)."""
    tasks = list(tasks)
    if scheduler is not None:
        require("distributed")
        from distributed import Client, as_completed

        with Client(scheduler) as client:
            for fut in as_completed([client.submit(func, *t, pure=False) for t in tasks]):
                yield fut.result()
        return
    if workers <= 1 and not pool_kwargs:
        for t in tasks:
            yield func(*t)
        return
    with process_pool(max(1, workers), **pool_kwargs) as pool:
        pending = {pool.submit(func, *t) for t in tasks}
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in finished:
                yield f.result()
