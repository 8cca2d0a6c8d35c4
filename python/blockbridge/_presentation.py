"""The presentation modules a core convenience hands off to, loaded by name on first use.

``Result.plot()``, ``Comparison.plot()`` and ``sim.run(T, view=True)`` are
conveniences of the core whose work is the presentation layer's (matplotlib,
viser). The core does not import that layer: it looks the module up here by
name when the convenience is called, as pandas' ``DataFrame.plot`` loads its
plotting backend, so ``import blockbridge`` loads neither and the import graph
points one way (tests/python/test_layers.py checks both, and that these are
the only names).
"""

from __future__ import annotations

import importlib
from types import ModuleType

# The presentation modules the core may hand off to (tests/python/test_layers.py reads this).
MODULES = ("blockbridge.plots", "blockbridge.view")


def load(name: str) -> ModuleType:
    """The presentation module `name` (one of MODULES), imported on first use."""
    if name not in MODULES:
        raise ValueError(f"blockbridge._presentation: {name!r} is not one of {MODULES}")
    return importlib.import_module(name)
