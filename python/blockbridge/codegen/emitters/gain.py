"""The emitter of bb.blocks.Gain."""

from __future__ import annotations

from ... import _core
from ..fragment import Fragment
from .common import inherited, ports, scalar


def gain(block: _core.Gain, dt: float | None) -> Fragment:
    """bb.blocks.Gain (cpp/blocks/src/gain.cpp): y = k u."""
    inputs, outputs = ports(block)
    code = f"int i;\nfor (i = 0; i < {inputs[0].width}; ++i) $OUT[y][i] = $P.k * $IN[u][i];\n"
    params = (scalar("k", block.parameters["k"]),)
    return Fragment("Gain", block.name, inputs, outputs, inherited(block), code, "", params)
