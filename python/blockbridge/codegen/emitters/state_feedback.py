"""The emitter of bb.blocks.StateFeedback."""

from __future__ import annotations

from ... import _core
from ..fragment import Fragment
from .common import array, period, ports, scalar


def state_feedback(block: _core.StateFeedback, dt: float | None) -> Fragment:
    """bb.blocks.StateFeedback (cpp/blocks/src/state_feedback.cpp): u = u_op + nbar r - K (x - x_op)."""
    p = block.parameters
    inputs, outputs = ports(block)
    k = list(p["k"])
    states = [port.name for port in inputs[: len(k)]]
    r = "$IN[reference][0]" if p["reference_input"] else "$P.reference"
    code = f"$R out = $P.nbar * {r};\n"
    if not p["x_op"]:  # no operating point: exactly nbar*r - K x
        code += "".join(f"out -= $P.k[{i}] * $IN[{s}][0];\n" for i, s in enumerate(states))
    else:
        code += "".join(f"out -= $P.k[{i}] * ($IN[{s}][0] - $P.x_op[{i}]);\n" for i, s in enumerate(states))
        code += "out += $P.u_op;\n"
    code += f"$OUT[{outputs[0].name}][0] = out;\n"
    params = [array("k", k), scalar("nbar", p["nbar"]), scalar("reference", p["reference"])]
    if p["x_op"]:
        params += [array("x_op", p["x_op"]), scalar("u_op", p["u_op"])]
    return Fragment("StateFeedback", block.name, inputs, outputs, period(block, dt), code, "", tuple(params))
