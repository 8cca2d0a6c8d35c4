"""Where the samples run: serially in this process, or as Dask tasks.

Dask (``dask.distributed``) is the engine: by default a ``LocalCluster(processes=True,
threads_per_worker=1)`` with one worker per core (``workers`` to choose), or, with
``scheduler`` (or ``DASK_SCHEDULER_ADDRESS``), an existing cluster, used as it is. Each task
carries the SweepSpec, a chunk of sample indices and the nominal controller design (plain data,
made once per sweep), never a live object; a worker lost
mid-task is replaced (LocalCluster's nanny) and its tasks rescheduled by the scheduler
(``distributed.scheduler.allowed-failures`` times), so the sweep still completes.
"""

from __future__ import annotations

import logging
import math
import os
import sys
import time
import uuid
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

from ..case_study import Designed
from .batch_engine import MAX_COPIES
from .chunk import run_chunk
from .metrics import Row
from .spec import SweepSpec

SCHEDULER_ENV = "DASK_SCHEDULER_ADDRESS"
CHUNKS_PER_WORKER = 4  # enough to balance uneven samples, few enough to keep the overhead small


def chunks(n: int, size: int) -> list[list[int]]:
    return [list(range(i, min(i + size, n))) for i in range(0, n, size)]


def serial(
    spec: SweepSpec,
    progress: Callable[[int], None],
    rows: list[Row],
    nominal: Designed | None = None,
    *,
    engine: str = "single",
    threads: int = 1,
    chunk: int | None = None,
) -> dict[str, Any]:
    """Appends the rows to `rows` in this process (no Dask): one sample after the other, or
    (engine "batch") `chunk` samples (default MAX_COPIES) per batch."""
    size = chunk or (MAX_COPIES if engine == "batch" else 1)
    for indices in chunks(spec.samples, size):
        rows += run_chunk(spec, indices, nominal, engine=engine, threads=threads)
        progress(len(indices))
    return {"scheduler": None, "workers": 0, "chunk": size}


def on_dask(
    spec: SweepSpec,
    progress: Callable[[int], None],
    rows: list[Row],
    nominal: Designed | None = None,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    chunk: int | None = None,
    engine: str = "single",
    threads: int = 1,
) -> dict[str, Any]:
    """Appends the rows to `rows` as their Dask tasks finish; returns where they ran (scheduler
    address, workers, samples per task). (`rows` keeps what finished if this is interrupted.)"""
    from distributed import as_completed

    with _client(workers, scheduler) as client:
        n_workers = max(1, len(client.scheduler_info()["workers"]))
        size = chunk or max(1, math.ceil(spec.samples / (n_workers * CHUNKS_PER_WORKER)))
        # The spec and the design (a few kB) go with each task: nothing held on a worker that a
        # kill could lose.
        run = uuid.uuid4().hex[:8]
        futures = [
            client.submit(
                run_chunk,
                spec,
                indices,
                nominal,
                engine=engine,
                threads=threads,
                pure=False,
                key=f"blockbridge-sweep-{run}-{i}",
            )
            for i, indices in enumerate(chunks(spec.samples, size))
        ]
        for future in as_completed(futures):
            part = future.result()
            rows += part
            progress(len(part))
        return {"scheduler": client.scheduler.address, "workers": n_workers, "chunk": size}


@contextmanager
def _client(workers: int | None, scheduler: str | None) -> Iterator[Any]:
    from distributed import Client, LocalCluster

    address = scheduler or os.environ.get(SCHEDULER_ENV)
    if address:
        with Client(address) as client:
            yield client
        return
    n = workers or os.cpu_count() or 1
    with (
        LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.CRITICAL,
        ) as cluster,
        Client(cluster) as client,
    ):
        yield client


class Progress:
    """A progress bar on stderr (tqdm) counting samples, with the rate in samples/s."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.start = time.perf_counter()
        self.bar: Any = None
        if enabled:
            from tqdm import tqdm

            self.bar = tqdm(total=total, unit="sample", file=sys.stderr, dynamic_ncols=True, smoothing=0.1)

    def __call__(self, done: int) -> None:
        if self.bar is not None:
            self.bar.update(done)

    def close(self) -> float:
        if self.bar is not None:
            self.bar.close()
        return time.perf_counter() - self.start
