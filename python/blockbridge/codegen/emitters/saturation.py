"""The emitter of bb.blocks.Saturation."""

from __future__ import annotations

from ... import _core
from ..fragment import Fragment
from .common import clamp, inherited, ports, scalar


def saturation(block: _core.Saturation, dt: float | None) -> Fragment:
    """bb.blocks.Saturation (cpp/blocks/src/saturation.cpp): y = clamp(u, lower, upper)."""
    p = block.parameters
    inputs, outputs = ports(block)
    code = f"int i;\nfor (i = 0; i < {inputs[0].width}; ++i) "
    code += f"$OUT[y][i] = {clamp('$IN[u][i]', '$P.lower', '$P.upper')};\n"
    params = (scalar("lower", p["lower"]), scalar("upper", p["upper"]))
    return Fragment("Saturation", block.name, inputs, outputs, inherited(block), code, "", params)
