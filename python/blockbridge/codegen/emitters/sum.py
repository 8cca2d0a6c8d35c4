"""The emitter of bb.blocks.Sum."""

from __future__ import annotations

from ... import _core
from ..fragment import Fragment
from .common import array, inherited, ports


def sum_block(block: _core.Sum, dt: float | None) -> Fragment:
    """bb.blocks.Sum (cpp/blocks/src/sum.cpp): y = sum of sign_p in_p, accumulated from 0."""
    inputs, outputs = ports(block)
    code = f"int i;\nfor (i = 0; i < {outputs[0].width}; ++i) {{\n$R acc = 0;\n"
    code += "".join(f"acc += $P.signs[{j}] * $IN[{port.name}][i];\n" for j, port in enumerate(inputs))
    code += "$OUT[y][i] = acc;\n}\n"
    params = (array("signs", block.parameters["signs"]),)
    return Fragment("Sum", block.name, inputs, outputs, inherited(block), code, "", params)
