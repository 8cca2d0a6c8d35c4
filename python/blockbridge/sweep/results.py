"""A sweep's results on disk: DIR/samples.parquet (one row per sample) and DIR/summary.json.

samples.parquet has the columns ``sample``, the varied keys by name (``plant.m``, ...),
``plant_seed``, the metrics (blockbridge.sweep.metrics), ``error`` ("" for a sample that
ran) and ``run_seconds`` (the sample's own time, not compared between runs), sorted by
sample. summary.json has the success rate with its 95 % Wilson interval, each metric's
quantiles, the stop reasons, the parameters' influence, and the sweep that made it (the
config, its sha256, the seed and the distributions), which a replay checks. While the sweep
runs, the folder holds only the rows finished so far (blockbridge.sweep.journal): ``prepare``
removes the previous run's files before the first sample.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path
from typing import Any

import pandas as pd

from ..errors import ParameterError
from . import statistics
from .journal import PARTIAL
from .metrics import Row
from .spec import SweepSpec

SAMPLES = "samples.parquet"
SUMMARY = "summary.json"


def table(rows: list[Row], spec: SweepSpec) -> pd.DataFrame:
    """The rows as one table sorted by sample, its columns in a fixed order."""
    frame = pd.DataFrame(rows)
    first = ["sample", *spec.keys, "plant_seed"]
    last = ["error", "run_seconds"]
    middle = [c for c in frame.columns if c not in first and c not in last]
    frame = frame[first + middle + last].sort_values("sample", kind="stable").reset_index(drop=True)
    for column in frame.columns:
        if frame[column].dtype == object:
            present = frame[column].dropna()
            if len(present) and all(isinstance(v, bool) for v in present):
                frame[column] = frame[column].astype("boolean")  # bools with gaps (error rows)
    if frame["plant_seed"].isna().all():
        frame["plant_seed"] = frame["plant_seed"].astype("Int64")
    return frame


def sweep_record(spec: SweepSpec) -> dict[str, Any]:
    return {
        "config": spec.source,
        "config_sha256": spec.config_sha256,
        "samples": spec.samples,
        "seed": spec.seed,
        "vary": {key: {d.kind: list(d.args)} for key, d in spec.vary},
        "redesign": spec.redesign,
        "metrics": list(spec.metrics),
    }


def prepare(out: Path, names: tuple[str, ...]) -> None:
    """Makes `out` ready for a sweep's results, before any sample runs: ParameterError unless it
    is (or can be made) a folder this process can write into. The previous run's results
    (samples.parquet, summary.json, `names`, a partial file) are removed, so that none is read
    as this run's while it runs or after it died."""
    where = f"sweep: out = {str(out)!r}"
    if out.exists() and not out.is_dir():
        raise ParameterError(f"{where}: exists and is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
        for name in (SAMPLES, SUMMARY, PARTIAL, *names):
            path = out / name
            if path.is_dir():
                raise ParameterError(f"{where}: {str(path)!r} is a folder; the sweep writes a file there")
            path.unlink(missing_ok=True)
        with tempfile.TemporaryFile(dir=out):  # writing is the only reliable test (modes, mounts, root)
            pass
    except OSError as err:
        raise ParameterError(f"{where}: cannot write there ({err.strerror or err})") from None


def write(frame: pd.DataFrame, spec: SweepSpec, out: Path, run_info: dict[str, Any]) -> list[Path]:
    """Writes samples.parquet and summary.json into `out`; returns their paths."""
    out.mkdir(parents=True, exist_ok=True)
    frame.to_parquet(out / SAMPLES, engine="pyarrow", index=False)
    summary = {
        **statistics.summarize(frame, spec.keys),
        "sweep": sweep_record(spec),
        "run": run_info,
    }
    return [out / SAMPLES, write_summary(out, summary)]


def write_summary(out: Path, summary: dict[str, Any]) -> Path:
    """Writes `summary` as out/summary.json; returns its path."""
    (out / SUMMARY).write_text(json.dumps(summary, indent=2, default=_plain) + "\n")
    return out / SUMMARY


def read(out: Path) -> tuple[pd.DataFrame, dict[str, Any]]:
    """A sweep's table and summary, as `write` left them."""
    return pd.read_parquet(out / SAMPLES, engine="pyarrow"), json.loads((out / SUMMARY).read_text())


def _plain(value: Any) -> Any:
    if hasattr(value, "item"):
        return value.item()
    raise TypeError(f"{type(value).__name__} is not JSON")
