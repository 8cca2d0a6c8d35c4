"""Robustness sweeps and Monte-Carlo studies: a base case config, a [sweep] table saying what
varies and how, and one row of metrics per sample, run serially or on Dask.

    import blockbridge.sweep as sweep
    result = sweep.run("study.toml", "out/study", workers=2)   # a LocalCluster of 2 workers
    result = sweep.run("study.toml", workers=0, engine="batch")  # bb.Batch copies, no Dask
    result.table            # pandas: sample, the varied keys, the metrics, error
    result.summary["success_rate_wilson_95"]

The [sweep] syntax is blockbridge.sweep.spec's; sample i's values and noise seed depend only
on (seed, i) (blockbridge.sweep.sampling), so the same sweep on 1 or N workers, or serially,
on either engine (each sample its own run, or a chunk as the copies of a bb.Batch:
blockbridge.sweep.batch_engine), gives the same table, and ``blockbridge run CONFIG --sample
DIR:i`` replays sample i bit for bit (``replay``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from ..figure_options import FigureOptions, every_format
from . import execution, metrics, results
from . import figures as sweep_figures
from .batch_engine import FALLBACK
from .chunk import base_folder, nominal_design, one_line, run_sample
from .engines import ENGINES
from .journal import Journal
from .metrics import log_digest
from .replay import replay
from .sampling import Sample, sample
from .spec import SweepSpec, load

__all__ = [
    "Sample",
    "SweepResult",
    "SweepSpec",
    "load",
    "log_digest",
    "replay",
    "run",
    "run_sample",
    "sample",
]


@dataclass
class SweepResult:
    """A finished sweep: its table (sorted by sample), summary and the files written."""

    spec: SweepSpec
    table: pd.DataFrame
    summary: dict[str, Any]
    written: list[Path] = field(default_factory=list)


def run(
    config: str | Path | SweepSpec,
    out: str | Path | None = None,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    chunk: int | None = None,
    engine: str = "single",
    threads: int = 1,
    progress: bool = False,
    plots: bool = True,
    figures: FigureOptions | None = None,
) -> SweepResult:
    """Runs a sweep and (with `out`) writes samples.parquet, summary.json and the figures.

    Args:
        config: a config file with a [sweep] table, or a SweepSpec.
        out: the folder for the results (None: nothing written); checked, and the previous
            run's results removed from it, before the first sample; the rows are appended to
            out/samples.partial.jsonl as they finish (blockbridge.sweep.journal) until the
            sweep's own files replace it.
        workers: 0 runs every sample in this process, without Dask; otherwise the size of the
            LocalCluster (None: one worker per core). Ignored with `scheduler`.
        scheduler: the address of an existing Dask scheduler (default: $DASK_SCHEDULER_ADDRESS
            if set, else a LocalCluster).
        chunk: samples per Dask task (default: about 4 tasks per worker); in this process with
            the batch engine, samples per batch (default 64).
        engine: "single" (each sample its own Simulation.run) or "batch" (a chunk's samples as
            the copies of bb.Batch runs; a sample that cannot be a copy runs on its own, the
            reason in summary.json's run.batch_fallback). The table is the same.
        threads: the threads each batch steps its copies on (engine "batch").
        progress: a progress bar with samples/s on stderr.
        plots: write the figures too.
        figures: their format, resolution and angles' unit (default: PNG at
            ``blockbridge.plots.DPI``, angles in rad).
    """
    if engine not in ENGINES:
        raise ValueError(f"sweep.run: engine = {engine!r}: expected one of {ENGINES}")
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise ValueError(f"sweep.run: threads = {threads!r}: expected a whole number >= 1")
    spec = config if isinstance(config, SweepSpec) else load(config)
    metrics.user_metrics(spec.metrics, base_folder(spec))  # a bad reference: before any sample
    folder = None if out is None else Path(out)
    if folder is not None:  # before any sample: a bad folder, and no stale result left in it
        results.prepare(folder, every_format(sweep_figures.NAMES))  # whatever format they were in
    started = time.perf_counter()
    nominal = nominal_design(spec)  # once per sweep, shipped to the workers with their tasks
    design_seconds = time.perf_counter() - started
    bar = execution.Progress(spec.samples, progress)
    use_dask = workers != 0 or scheduler is not None
    rows = Journal(folder)  # each chunk's rows, also in out's partial file as they finish
    where: dict[str, Any] = {
        "scheduler": scheduler,
        "workers": 0 if not use_dask else workers,
        "chunk": chunk,
    }
    how = {"engine": engine, "threads": threads, "design_seconds": round(design_seconds, 6)}
    try:
        if use_dask:
            where = execution.on_dask(
                spec,
                bar,
                rows,
                nominal,
                workers=workers,
                scheduler=scheduler,
                chunk=chunk,
                engine=engine,
                threads=threads,
            )
        else:
            where = execution.serial(spec, bar, rows, nominal, chunk=chunk, engine=engine, threads=threads)
        where = {**where, **how}
    except BaseException as err:  # Ctrl-C, or the cluster failing: what finished is kept, marked so
        bar.close()
        if folder is not None and rows.rows:
            why = None if isinstance(err, KeyboardInterrupt) else one_line(err)
            wall = time.perf_counter() - started
            _finish(spec, rows.rows, folder, where, wall, plots, figures, interrupted=True, error=why)
        rows.close()  # (not reached if writing failed: then the partial file keeps the rows)
        raise
    bar.close()
    result = _finish(spec, rows.rows, folder, where, time.perf_counter() - started, plots, figures)
    rows.close()
    return result


def _finish(
    spec: SweepSpec,
    rows: list[metrics.Row],
    out: Path | None,
    where: dict[str, Any],
    wall: float,
    plots: bool,
    options: FigureOptions | None = None,
    *,
    interrupted: bool = False,
    error: str | None = None,
) -> SweepResult:
    fallback: dict[str, int] = {}  # why samples of a batch sweep ran on their own: how many
    for row in rows:
        why = row.pop(FALLBACK, None)
        if why is not None:
            fallback[why] = fallback.get(why, 0) + 1
    table = results.table(rows, spec)
    own = float(table["run_seconds"].sum())
    info = {
        **where,
        **({"batch_fallback": fallback} if fallback else {}),
        "interrupted": interrupted,
        **({"error": error} if error else {}),  # what stopped it, if not Ctrl-C
        "wall_seconds": round(wall, 6),
        "samples_per_second": round(len(rows) / wall, 3) if wall > 0 else None,
        "runs_seconds": round(own, 6),
    }
    summary: dict[str, Any] = {}
    written: list[Path] = []
    if out is not None:
        written = results.write(table, spec, out, info)
        summary = results.read(out)[1]
        if plots:
            written += sweep_figures.write_all(table, spec.keys, out, options or FigureOptions())
        summary["files"] = [p.name for p in written]  # the folder's files, figures included
        results.write_summary(out, summary)
    else:
        from . import statistics

        summary = {**statistics.summarize(table, spec.keys), "sweep": results.sweep_record(spec), "run": info}
    return SweepResult(spec, table, summary, written)
