"""Samples/s of a robustness sweep of the case study (examples/sweep_robustness.toml: the
cascade designed once, 5 s runs at 1 ms, one tip tap), serially in one process and on a Dask
LocalCluster of 1 and 2 workers, and Dask's overhead per sample.

For each cluster size the cluster is started and warmed first (the workers import blockbridge
and make the nominal design, ~10 s of the cascade's tuner, once per worker), both timed apart;
then the sweep runs on it (``scheduler=``). Overhead per sample = (wall time x workers - the
samples' own run time) / samples: worker time not spent running a sample (task shipping,
scheduling, returning rows, idle workers at the end). The serial run's overhead is the same
measure with one "worker" (sampling, config validation, metrics).

    python bench/bench_sweep.py [samples]     # default 1000
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from distributed import Client, LocalCluster

from blockbridge import sweep

CONFIG = Path(__file__).resolve().parents[1] / "examples" / "sweep_robustness.toml"
WARMUP_SAMPLES = 4


def measure(spec: sweep.SweepSpec, workers: int) -> dict[str, float]:
    if workers == 0:
        start = time.perf_counter()
        sweep.run(sweep.SweepSpec(**{**spec.__dict__, "samples": 1}), workers=0)  # the nominal design
        setup = time.perf_counter() - start
        result = sweep.run(spec, workers=0)
        return _figures(result, 1, setup)
    start = time.perf_counter()
    with (
        LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        Client(cluster),
    ):
        warm = sweep.SweepSpec(**{**spec.__dict__, "samples": WARMUP_SAMPLES * workers})
        sweep.run(warm, scheduler=cluster.scheduler_address, chunk=1)
        setup = time.perf_counter() - start
        result = sweep.run(spec, scheduler=cluster.scheduler_address)
    return _figures(result, workers, setup)


def _figures(result: sweep.SweepResult, workers: int, setup: float) -> dict[str, float]:
    run = result.summary["run"]
    n = result.summary["samples"]
    own = float(result.table["run_seconds"].sum())
    return {
        "setup_s": setup,
        "wall_s": run["wall_seconds"],
        "samples_per_s": n / run["wall_seconds"],
        "run_s_per_sample": own / n,
        "overhead_s_per_sample": (run["wall_seconds"] * workers - own) / n,
        "chunk": run["chunk"],
    }


def main() -> None:
    samples = int(sys.argv[1]) if len(sys.argv) > 1 else 1000
    spec = sweep.SweepSpec(**{**sweep.load(CONFIG).__dict__, "samples": samples})
    print(f"{samples} samples of {CONFIG.name} (5 s runs at 1 ms)")
    rows = {}
    for label, workers in (("serial", 0), ("1 worker", 1), ("2 workers", 2)):
        rows[label] = m = measure(spec, workers)
        print(
            f"  {label:<10} {m['samples_per_s']:7.2f} samples/s  wall {m['wall_s']:7.2f} s  "
            f"(set-up {m['setup_s']:5.1f} s, chunk {m['chunk']:.0f})  "
            f"run {1e3 * m['run_s_per_sample']:6.1f} ms per sample, "
            f"overhead {1e3 * m['overhead_s_per_sample']:6.2f} ms per sample "
            f"({100 * m['overhead_s_per_sample'] / m['run_s_per_sample']:.1f} % of a run)"
        )
    speedup = rows["2 workers"]["samples_per_s"] / rows["1 worker"]["samples_per_s"]
    print(f"  2 workers / 1 worker: {speedup:.2f}x")


if __name__ == "__main__":
    main()
