"""Replaying one sample of a finished sweep: ``blockbridge run CONFIG --sample DIR:17``.

The sample is rebuilt from the config's [sweep] table and its index alone (its values and
seed depend only on (seed, index)), run with the same controller design, and checked
against the row the sweep wrote: the config must be the one the sweep ran (its sha256, in
DIR/summary.json) and the replayed log's digest must equal the row's ``log_sha256``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..errors import ConfigError
from . import results
from .chunk import run_sample
from .spec import load


def parse_reference(text: str) -> tuple[Path, int]:
    """'DIR:17' -> (DIR, 17)."""
    folder, sep, index = text.rpartition(":")
    if not sep or not folder or not index.isdigit():
        raise ConfigError(
            f"--sample {text!r}: expected DIR:INDEX, a sweep's --out folder and a sample number"
        )
    return Path(folder), int(index)


def replay(config: str | Path, reference: str, *, progress: bool = False) -> tuple[Any, dict[str, Any], str]:
    """(the sample's case run, its row now, the log digest the sweep recorded for it).

    ConfigError if DIR is not a sweep's results, was written from another config, or has no
    such sample."""
    folder, index = parse_reference(reference)
    if not (folder / results.SAMPLES).is_file() or not (folder / results.SUMMARY).is_file():
        raise ConfigError(
            f"--sample {reference!r}: {str(folder)!r} holds no sweep results "
            f"({results.SAMPLES}, {results.SUMMARY})"
        )
    spec = load(config)
    table, summary = results.read(folder)
    recorded = summary.get("sweep", {}).get("config_sha256")
    if recorded != spec.config_sha256:
        raise ConfigError(
            f"--sample {reference!r}: the sweep in {str(folder)!r} ran another config "
            f"({summary.get('sweep', {}).get('config')!r}, sha256 {str(recorded)[:12]}...; "
            f"{str(config)!r} is {spec.config_sha256[:12]}...)"
        )
    rows = table[table["sample"] == index]
    if rows.empty:
        raise ConfigError(
            f"--sample {reference!r}: no sample {index} (the sweep ran 0 to {spec.samples - 1})"
        )
    case, row = run_sample(spec, index, progress=progress)
    return case, row, str(rows.iloc[0]["log_sha256"]) if "log_sha256" in rows else ""
