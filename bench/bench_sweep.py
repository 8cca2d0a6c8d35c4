"""Samples/s of a robustness sweep of the case study (examples/sweep_robustness.toml: the
cascade, low-pass, noisy angle sensor and one tip tap; 5 s runs at 1 ms), serially in one
process, on the batch engine in one process (1 and 2 threads), on a Dask LocalCluster of 1
and 2 workers, and on 2 workers x the batch engine; the Dask overhead per sample and per task.

Each sweep designs its nominal controller once (the cascade's tuner, a few seconds, timed
apart: ``design``) and ships it to its workers. A cluster is started and warmed first (the
workers import blockbridge), timed apart (``set-up``); the sweeps then run on it
(``scheduler=``). Rates are samples / (wall - design). Overhead per sample = ((wall - design) x
workers - the samples' own run time) / samples: the time of a worker (or of this process) not
spent running a sample: sampling, validating and building each sample's diagram, metrics,
and with Dask shipping tasks and rows and idle workers at the end. The per-task overhead is
measured apart: empty chunks (the spec and the design shipped, nothing run, an empty table
back) round-tripped through the warm 2-worker cluster. CPU per sample (this process's and the
workers' CPU seconds over the sweep, per sample) is the cost that the load of other jobs on
the machine changes least: on a shared machine compare those (the nominal design's CPU
time, measured once, is taken off).

    python bench/bench_sweep.py [samples] [repeats]     # default 1000 samples, 1 repeat
"""

from __future__ import annotations

import dataclasses
import logging
import os
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from distributed import Client, LocalCluster, wait

from blockbridge import sweep
from blockbridge.sweep import chunk

CONFIG = Path(__file__).resolve().parents[1] / "examples" / "sweep_robustness.toml"
WARMUP_SAMPLES = 2  # per worker: each imports blockbridge and runs a sample before timing
EMPTY_TASKS = 400  # empty chunks timed for the per-task overhead
DESIGN_CPU = [0.0]  # the CPU seconds of one nominal design (measured once in main)


def load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load {one:.2f} {five:.2f} {fifteen:.2f}"


@contextmanager
def cluster(workers: int, spec: sweep.SweepSpec) -> Iterator[tuple[str, Client, float]]:
    """A warm LocalCluster (its address, a client, the seconds it took to start and warm)."""
    start = time.perf_counter()
    with (
        LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.CRITICAL,
        ) as local,
        Client(local) as client,
    ):
        warm = dataclasses.replace(spec, samples=WARMUP_SAMPLES * workers)
        sweep.run(warm, scheduler=local.scheduler_address, chunk=1, plots=False)
        yield local.scheduler_address, client, time.perf_counter() - start


def cpu_seconds(client: Client | None) -> float:
    """CPU seconds used so far by this process and (with a client) by each worker process."""
    workers = sum(client.run(time.process_time).values()) if client is not None else 0.0
    return time.process_time() + workers


def measure(
    spec: sweep.SweepSpec, share: int, setup: float, client: Client | None = None, **how: Any
) -> dict[str, Any]:
    before = load()
    cpu = cpu_seconds(client)
    result = sweep.run(spec, plots=False, **how)
    cpu = cpu_seconds(client) - cpu - DESIGN_CPU[0]  # less the nominal design's, made here
    run = result.summary["run"]
    n = result.summary["samples"]
    own = float(result.table["run_seconds"].sum())
    busy = run["wall_seconds"] - run["design_seconds"]
    return {
        "setup_s": setup,
        "design_s": run["design_seconds"],
        "wall_s": busy,
        "samples_per_s": n / busy,
        "run_s_per_sample": own / n,
        "overhead_s_per_sample": (busy * share - own) / n,
        "chunk": run["chunk"],
        "cpu_s_per_sample": cpu / n,
        "load": f"{before} -> {load()}",
    }


def per_task_overhead(client: Client, spec: sweep.SweepSpec, workers: int) -> float:
    """Worker-seconds per task of an empty chunk through the scheduler (shipping the spec and
    the design, an empty table back), the cluster busy with nothing else."""
    nominal = chunk.nominal_design(spec)
    start = time.perf_counter()
    futures = [
        client.submit(chunk.run_chunk, spec, [], nominal, pure=False, key=f"bench-empty-{i}")
        for i in range(EMPTY_TASKS)
    ]
    wait(futures)
    return (time.perf_counter() - start) * workers / EMPTY_TASKS


def show(label: str, m: dict[str, Any]) -> None:
    print(
        f"  {label:<24} {m['samples_per_s']:6.2f} samples/s  wall {m['wall_s']:6.2f} s  "
        f"(design {m['design_s']:4.1f} s, set-up {m['setup_s']:5.1f} s, chunk {m['chunk']})  "
        f"run {1e3 * m['run_s_per_sample']:5.1f} ms/sample, overhead "
        f"{1e3 * m['overhead_s_per_sample']:5.2f} ms/sample "
        f"({100 * m['overhead_s_per_sample'] / m['run_s_per_sample']:.1f} % of a run), "
        f"CPU {1e3 * m['cpu_s_per_sample']:5.1f} ms/sample  [{m['load']}]",
        flush=True,
    )


def once(spec: sweep.SweepSpec) -> dict[str, dict[str, Any]]:
    rows: dict[str, dict[str, Any]] = {}

    def record(label: str, m: dict[str, Any]) -> None:
        rows[label] = m
        show(label, m)

    record("serial", measure(spec, 1, 0.0, workers=0))
    record("batch, 1 thread", measure(spec, 1, 0.0, workers=0, engine="batch"))
    record("batch, 2 threads", measure(spec, 1, 0.0, workers=0, engine="batch", threads=2))
    with cluster(1, spec) as (address, client, setup):
        record("1 worker", measure(spec, 1, setup, client, scheduler=address))
    with cluster(2, spec) as (address, client, setup):
        record("2 workers", measure(spec, 2, setup, client, scheduler=address))
        record("2 workers x batch", measure(spec, 2, setup, client, scheduler=address, engine="batch"))
        task = per_task_overhead(client, spec, 2)
    one, two, both = rows["1 worker"], rows["2 workers"], rows["2 workers x batch"]
    dask = two["overhead_s_per_sample"] - rows["serial"]["overhead_s_per_sample"]
    print(
        f"  2 workers / 1 worker: {two['samples_per_s'] / one['samples_per_s']:.2f}x; "
        f"2 workers x batch / 1 worker: {both['samples_per_s'] / one['samples_per_s']:.2f}x; "
        f"batch 2 threads / 1 thread: "
        f"{rows['batch, 2 threads']['samples_per_s'] / rows['batch, 1 thread']['samples_per_s']:.2f}x"
    )
    print(
        f"  Dask's own overhead per sample (2 workers' minus the serial loop's): {1e3 * dask:.2f} ms "
        f"({100 * dask / rows['serial']['run_s_per_sample']:.1f} % of a run); per task (empty chunks): "
        f"{1e3 * task:.2f} worker-ms",
        flush=True,
    )
    return rows


def main() -> None:
    samples = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 1
    spec = dataclasses.replace(sweep.load(CONFIG), samples=samples)
    cpu = time.process_time()
    chunk.nominal_design(spec)
    DESIGN_CPU[0] = time.process_time() - cpu
    print(f"{samples} samples of {CONFIG.name} (5 s runs at 1 ms), {os.cpu_count()} cores, {load()}")
    for i in range(repeats):
        print(f"run {i + 1} of {repeats}")
        once(spec)


if __name__ == "__main__":
    main()
