"""blockbridge_bench, the C++ floors the benchmarks divide by, loaded from the build tree.

A development module (bench/pybind/, built by ``make build`` with BB_BUILD_BENCH),
never in the wheel: ``$BB_BENCH_MODULE`` names its file (``make bench`` sets it),
else the one in build/release/bench/ of this checkout is used.
"""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path
from types import ModuleType

import blockbridge  # noqa: F401  (registers _core's types, which the floors take)

_BUILD = Path(__file__).resolve().parents[1] / "build" / "release" / "bench"


def _module_file() -> Path:
    explicit = os.environ.get("BB_BENCH_MODULE")
    if explicit:
        return Path(explicit)
    found = sorted(_BUILD.glob("blockbridge_bench*.so"))
    if not found:
        raise SystemExit(f"blockbridge_bench is not built: run make build (looked in {_BUILD})")
    return found[0]


def _load() -> ModuleType:
    if "blockbridge_bench" in sys.modules:
        return sys.modules["blockbridge_bench"]
    spec = importlib.util.spec_from_file_location("blockbridge_bench", _module_file())
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["blockbridge_bench"] = module
    spec.loader.exec_module(module)
    return module


floors = _load()
