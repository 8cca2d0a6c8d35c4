"""Where the samples run: serially in this process, or as Dask tasks.

Dask (``dask.distributed``) is the engine: by default a ``LocalCluster(processes=True,
threads_per_worker=1)`` with one worker per core (``workers`` to choose), or, with
``scheduler`` (or ``DASK_SCHEDULER_ADDRESS``), an existing cluster, used as it is. Each task
carries the SweepSpec, a chunk of sample indices (a ``range``: the chunks are made as they are
submitted, a few per worker in flight, so a sweep of 10**9 samples holds no list of them) and
the nominal controller design (plain data, made once per sweep), never a live object.

A worker lost mid-task is replaced (LocalCluster's nanny) and its tasks rescheduled by the
scheduler (``distributed.scheduler.allowed-failures`` times), so the sweep still completes. A
task whose workers all died (``KilledWorker``) is not the end of the sweep: once every other
task is done, each of its samples runs again on its own, one task at a time (so no other
sample shares its worker's fate); a sample that still kills its workers is a row with stop
``lost``. (The deaths are counted per task by the scheduler: a sample that kills every worker
costs allowed-failures + 1 of them twice.) In a serial sweep such a sample ends the process
itself; the rows that finished before it are in the partial file (blockbridge.sweep.journal).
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
from . import sampling
from .batch_engine import MAX_COPIES
from .chunk import first_columns
from .engines import run_chunk
from .journal import Journal
from .metrics import Row
from .spec import SweepSpec

SCHEDULER_ENV = "DASK_SCHEDULER_ADDRESS"
CHUNKS_PER_WORKER = 4  # enough to balance uneven samples, few enough to keep the overhead small
# The default task size at most: a task's rows reach the partial file when it ends, so a huge
# sweep still writes (and shows progress) every few hundred samples.
CHUNK_MAX = 256
LOST = "lost"  # the stop of a sample whose workers all died, also when it ran alone
LOST_ERROR = "lost: every Dask worker that ran it died (KilledWorker), also when it ran on its own"


def chunks(n: int, size: int) -> Iterator[range]:
    """Samples 0 .. n-1 in ranges of `size`, made one at a time."""
    return (range(i, min(i + size, n)) for i in range(0, n, size))


def lost_row(spec: SweepSpec, index: int) -> Row:
    """The row of a sample that never finished: every worker that ran it died."""
    row = first_columns(sampling.sample(spec, index))
    row.update({"stop": LOST, "reason": "", "success": False, "error": LOST_ERROR, "run_seconds": math.nan})
    return row


def serial(
    spec: SweepSpec,
    progress: Callable[[int], None],
    rows: Journal,
    nominal: Designed | None = None,
    *,
    engine: str = "single",
    threads: int = 1,
    chunk: int | None = None,
) -> dict[str, Any]:
    """Adds the rows to `rows` in this process (no Dask): one sample after the other, or
    (engine "batch") `chunk` samples (default MAX_COPIES) per batch."""
    size = chunk or (MAX_COPIES if engine == "batch" else 1)
    for indices in chunks(spec.samples, size):
        rows.add(run_chunk(spec, indices, nominal, engine=engine, threads=threads))
        progress(len(indices))
    return {"scheduler": None, "workers": 0, "chunk": size}


def on_dask(
    spec: SweepSpec,
    progress: Callable[[int], None],
    rows: Journal,
    nominal: Designed | None = None,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    chunk: int | None = None,
    engine: str = "single",
    threads: int = 1,
) -> dict[str, Any]:
    """Adds the rows to `rows` as their Dask tasks finish; returns where they ran (scheduler
    address, workers, samples per task). (`rows` keeps what finished if this is interrupted.)"""
    from distributed import as_completed
    from distributed.scheduler import KilledWorker

    with _client(workers, scheduler) as client:
        n_workers = max(1, len(client.scheduler_info()["workers"]))
        size = chunk or min(CHUNK_MAX, max(1, math.ceil(spec.samples / (n_workers * CHUNKS_PER_WORKER))))
        run = uuid.uuid4().hex[:8]
        todo = chunks(spec.samples, size)
        running = as_completed()
        indices_of: dict[str, range] = {}

        def submit(indices: range, alone: bool = False) -> None:
            # The spec and the design (a few kB) go with each task: nothing held on a worker
            # that a kill could lose.
            future = client.submit(
                run_chunk,
                spec,
                indices,
                nominal,
                engine=engine,
                threads=threads,
                pure=False,
                # (a key of its own for a suspect's rerun: the erred task keeps its key)
                key=f"blockbridge-sweep-{run}-{'alone-' if alone else ''}{indices.start}-{indices.stop}",
            )
            indices_of[future.key] = indices
            running.add(future)

        def refill(in_flight: int) -> None:
            while len(indices_of) < in_flight and (indices := next(todo, None)) is not None:
                submit(indices)

        suspects: list[int] = []  # the samples of tasks whose workers all died
        refill(n_workers * CHUNKS_PER_WORKER)
        for future in running:
            indices = indices_of.pop(future.key)
            try:
                part = future.result()
            except KilledWorker:
                suspects += indices
                part = []
            rows.add(part)
            progress(len(part))
            refill(n_workers * CHUNKS_PER_WORKER)
        # Each suspect alone on the cluster: a death now is its own, not a neighbour's.
        for index in suspects:
            submit(range(index, index + 1), alone=True)
            future = next(running)
            indices_of.pop(future.key)
            try:
                part = future.result()
            except KilledWorker:
                part = [lost_row(spec, index)]
            rows.add(part)
            progress(1)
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
