"""The sweep engines: how a chunk of samples runs, one Simulation per sample or as bb.Batch copies."""

from __future__ import annotations

from collections.abc import Sequence

from .. import case_study
from . import batch_engine, chunk, metrics
from .spec import SweepSpec

ENGINES = ("single", "batch")  # each sample its own Simulation.run | a chunk as bb.Batch copies


def run_chunk(
    spec: SweepSpec,
    indices: Sequence[int],
    nominal: case_study.Designed | None = None,
    *,
    engine: str = "single",
    threads: int = 1,
) -> list[metrics.Row]:
    """The rows of samples `indices` (in that order).

    nominal: the base case's controller design (``nominal_design``), run by every sample that
    varies no [controller] key; None: designed here. engine: "single" or "batch" (with
    `threads` threads per batch)."""
    user = metrics.user_metrics(spec.metrics, chunk.base_folder(spec))
    if engine == "batch":
        return batch_engine.run_batch(spec, indices, nominal, user, threads=threads)
    if engine != "single":
        raise ValueError(f"sweep engine {engine!r}: expected one of {ENGINES}")
    return [chunk.run_sample(spec, i, user, nominal=nominal)[1] for i in indices]
