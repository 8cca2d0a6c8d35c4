"""The emitter of bb.blocks.LowPass."""

from __future__ import annotations

import math

from ... import _core
from ..fragment import Fragment
from .common import array, period, ports, scalar


def low_pass(block: _core.LowPass, dt: float | None) -> Fragment:
    """bb.blocks.LowPass (cpp/blocks/src/low_pass.cpp): y = x; x[k+1] = a x + (1 - a) u."""
    p = block.parameters
    inputs, outputs = ports(block)
    width = int(p["width"])
    ts = period(block, dt)
    # LowPass::pole: tau = 1 / (2 pi cutoff), a = exp(-Ts / tau), in double as the C++ block
    tau = 1.0 / (2.0 * math.pi * float(p["cutoff_hz"]))
    a = math.exp(-ts / tau)
    loop = f"int i;\nfor (i = 0; i < {width}; ++i) "
    output = loop + f"$OUT[{outputs[0].name}][i] = $S.x[i];\n"
    update = loop + f"$S.x[i] = $P.a * $S.x[i] + (($R)1.0 - $P.a) * $IN[{inputs[0].name}][i];\n"
    state = (array("x", [p["initial"]] * width),)
    return Fragment("LowPass", block.name, inputs, outputs, ts, output, update, (scalar("a", a),), state)
