"""The emitter of bb.blocks.PID."""

from __future__ import annotations

from ... import _core
from ..fragment import Fragment
from .common import clamp, period, ports, scalar


def pid(block: _core.PID, dt: float | None) -> Fragment:
    """bb.blocks.PID (cpp/blocks/src/pid.cpp): the 2-DOF PID, backward-Euler derivative
    filter, forward-Euler integral with clamping anti-windup, limits and output offset."""
    p = block.parameters
    inputs, outputs = ports(block)
    meas, out = inputs[0].name, outputs[0].name
    r = "$IN[setpoint][0]" if p["setpoint_input"] else "$P.setpoint"
    # The derivative and v as outputs() computes them; update() uses them again.
    common = (
        f"const $R r = {r};\n"
        f"const $R y = $IN[{meas}][0];\n"
        "const $R e_d = $P.c * r - y;\n"
        "const $R e_d_prev = $S.started != 0 ? $S.prev_e_d : e_d;\n"
        "const $R d = ($S.derivative + $P.kd * $P.n * (e_d - e_d_prev)) / (($R)1.0 + $P.n * $P.ts);\n"
        "$R v = $P.kp * ($P.b * r - y) + $S.integral + d;\n"
    )
    if p["u_offset"] != 0.0:  # without one: exactly the plain PID, as the C++ block
        common += "v += $P.u_offset;\n"
    output = common + f"$OUT[{out}][0] = {clamp('v', '$P.u_min', '$P.u_max')};\n"
    update = common + (
        "const $R e = r - y;\n"
        "const $R step = $P.ki * $P.ts * e;\n"
        "const int winding_up = (v > $P.u_max && step > 0) || (v < $P.u_min && step < 0);\n"
        "if (!winding_up) $S.integral += step;\n"
        "$S.derivative = d;\n"
        "$S.prev_e_d = e_d;\n"
        "$S.started = 1;\n"
    )
    names = ("kp", "ki", "kd", "n", "b", "c", "u_min", "u_max", "setpoint", "u_offset")
    params = (*tuple(scalar(k, p[k]) for k in names), scalar("ts", period(block, dt)))
    state = tuple(scalar(k, 0.0) for k in ("integral", "derivative", "prev_e_d", "started"))
    return Fragment("PID", block.name, inputs, outputs, period(block, dt), output, update, params, state)
