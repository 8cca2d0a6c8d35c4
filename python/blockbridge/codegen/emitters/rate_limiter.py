"""The emitter of bb.blocks.RateLimiter."""

from __future__ import annotations

from ... import _core
from ..fragment import Fragment
from .common import array, clamp, period, ports, scalar


def rate_limiter(block: _core.RateLimiter, dt: float | None) -> Fragment:
    """bb.blocks.RateLimiter (cpp/blocks/src/rate_limiter.cpp):
    y = x + clamp(u - x, -falling Ts, rising Ts); x[k+1] = y[k]."""
    p = block.parameters
    inputs, outputs = ports(block)
    width = int(p["width"])
    ts = period(block, dt)
    # RateLimiter::set_steps: the largest step down and up in one hit, in double as the C++ block
    lower = -(float(p["falling"]) * ts)
    upper = float(p["rising"]) * ts
    # update_code recomputes the output (the state is y[k-1]), as RateLimiter::update does
    step = f"$S.x[i] + {clamp('d', '$P.lower', '$P.upper')};\n"
    loop = f"int i;\nfor (i = 0; i < {width}; ++i) {{\nconst $R d = $IN[{inputs[0].name}][i] - $S.x[i];\n"
    output = loop + f"$OUT[{outputs[0].name}][i] = " + step + "}\n"
    update = loop + "$S.x[i] = " + step + "}\n"
    params = (scalar("lower", lower), scalar("upper", upper))
    state = (array("x", [p["initial"]] * width),)
    return Fragment("RateLimiter", block.name, inputs, outputs, ts, output, update, params, state)
