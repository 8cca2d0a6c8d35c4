"""The emitter of bb.blocks.Constant."""

from __future__ import annotations

from ... import _core
from ..fragment import Fragment
from .common import array, ports


def constant(block: _core.Constant, dt: float | None) -> Fragment:
    """bb.blocks.Constant (cpp/blocks/src/sources.cpp): y = value."""
    inputs, outputs = ports(block)
    value = block.parameters["value"]
    code = f"int i;\nfor (i = 0; i < {len(value)}; ++i) $OUT[y][i] = $P.value[i];\n"
    return Fragment("Constant", block.name, inputs, outputs, 0.0, code, "", (array("value", value),))
