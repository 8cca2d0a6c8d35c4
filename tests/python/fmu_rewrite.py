"""A copy of an FMU with its modelDescription.xml edited: a malformed FMU for a test."""

from __future__ import annotations

import zipfile
from collections.abc import Callable
from pathlib import Path


def with_model_description(fmu: Path, out: Path, edit: Callable[[bytes], bytes]) -> Path:
    """`out`: `fmu` with edit(modelDescription.xml bytes) in place of its description."""
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            dst.writestr(item, edit(data) if item.filename == "modelDescription.xml" else data)
    return out
