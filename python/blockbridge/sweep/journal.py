"""A sweep's rows as they finish: kept in memory for the table, and appended to
DIR/samples.partial.jsonl (one JSON object per line, flushed per chunk) while the sweep runs.

The partial file is what survives a sweep that cannot finish its own files: a sample that
ends the process itself (``os._exit`` in a serial sweep), a kill, a power cut after the page
cache was written. The finished sweep writes samples.parquet and summary.json and removes it,
so a folder holds either a finished (or interrupted, and marked so) result, or the partial
rows of a sweep that died, never the previous run's files as if current. ``read`` gives the
partial rows back (a torn last line, the process killed while writing it, is left out).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import IO, Any

from .metrics import Row

PARTIAL = "samples.partial.jsonl"


class Journal:
    """The rows finished so far; with `out`, also appended to out/samples.partial.jsonl."""

    def __init__(self, out: Path | None) -> None:
        self.rows: list[Row] = []
        self.path = None if out is None else out / PARTIAL
        self._file: IO[str] | None = None if self.path is None else self.path.open("w", encoding="utf-8")

    def add(self, part: list[Row]) -> None:
        """Keeps `part` and writes it out at once (a flush per chunk: a process that dies
        after this call has its rows in the file)."""
        self.rows += part
        if self._file is not None:
            self._file.writelines(json.dumps(row, default=_plain) + "\n" for row in part)
            self._file.flush()

    def close(self) -> None:
        """Removes the partial file: the sweep's own files now say what finished."""
        if self._file is not None:
            self._file.close()
            self._file = None
        if self.path is not None:
            self.path.unlink(missing_ok=True)


def read(out: Path) -> list[Row]:
    """The rows in out/samples.partial.jsonl, in the order they finished."""
    rows = []
    for line in (out / PARTIAL).read_text(encoding="utf-8").splitlines():
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError:  # the line being written when the process died
            continue
    return rows


def _plain(value: Any) -> Any:
    if hasattr(value, "item"):  # a numpy scalar (NaN is written as NaN, as json writes a float's)
        return value.item()
    raise TypeError(f"{type(value).__name__} is not JSON")
