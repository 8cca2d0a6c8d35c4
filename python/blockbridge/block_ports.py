"""The port names of any block, Python or C++, read one way.

A C++ block (``bb.NativeBlock``: the plants, ``bb.blocks.*``) lists its ports
as properties ``inputs`` (name, width, feedthrough), ``outputs`` (name,
width) and ``probes`` (names); a Python ``bb.Block`` has ``input_widths`` and
``output_widths`` instead, since its ``outputs`` is the callback. Layers that
work for any plant (``Simulation.close_loop``, the default log, ``bb.compare``)
read ports through these functions only.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from .block import Block


def input_names(block: Any) -> list[str]:
    """The block's input port names, in declaration order."""
    if isinstance(block, Block):
        return list(block.input_widths)
    return _names(_listing(block, "inputs"))


def output_names(block: Any) -> list[str]:
    """The block's output port names, in declaration order."""
    if isinstance(block, Block):
        return list(block.output_widths)
    return _names(_listing(block, "outputs"))


def probe_names(block: Any) -> list[str]:
    """The block's probes (internal signals the engine can log), or [] if it has none.

    A Python block has none: the engine logs its outputs only.
    """
    if isinstance(block, Block):
        return []
    return _names(_listing(block, "probes"))


def _listing(block: Any, attribute: str) -> Iterable[Any]:
    """``block.<attribute>``, called if it is a method (a property on the C++ blocks)."""
    value = getattr(block, attribute, ())
    return value() if callable(value) else value


def _names(entries: Iterable[Any]) -> list[str]:
    """Names from entries that are a name or a (name, width, ...) tuple."""
    return [entry if isinstance(entry, str) else str(entry[0]) for entry in entries]
