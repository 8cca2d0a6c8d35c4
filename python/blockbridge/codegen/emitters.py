"""One emitter per built-in controller block: the block as a ``Fragment``, its arithmetic that of
its C++ class (cpp/blocks/src/<kind>.cpp) operation for operation, so that in double precision
the C module's trajectory is the simulated block's.

Every constant is read back from the block (``parameters``, ``sample_time``, its ports), never
re-derived from how it was made; constants the C++ block derives once (the low-pass pole) are
derived here the same way, in double precision.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from .. import _core
from ..errors import ParameterError
from .fragment import Field, Fragment, Port


def _scalar(name: str, value: float) -> Field:
    return Field(name, (float(value),))


def _array(name: str, values: Any) -> Field:
    return Field(name, tuple(float(v) for v in values), array=True)


def _clamp(value: str, low: str, high: str) -> str:
    # std::clamp(v, lo, hi): (v < lo) ? lo : (hi < v) ? hi : v
    return f"({value} < {low} ? {low} : ({high} < {value} ? {high} : {value}))"


def _ports(block: Any) -> tuple[tuple[Port, ...], tuple[Port, ...]]:
    inputs = tuple(Port(n, int(w), bool(f)) for n, w, f in block.inputs)
    outputs = tuple(Port(n, int(w)) for n, w in block.outputs)
    return inputs, outputs


def _period(block: Any, dt: float | None) -> float:
    """The period the block computes with: its sample time, or (0: every base step) the
    ``dt`` it is generated at."""
    period, offset = (float(v) for v in block.sample_time)
    if offset != 0.0:
        raise ParameterError(
            f"codegen: block {block.name!r} has a sample-time offset of {offset:g} s; the generated "
            "module is called at its period from t = 0: use offset 0"
        )
    if period > 0.0:
        return period
    if dt is None:
        raise ParameterError(
            f"codegen: block {block.name!r} runs at every base step (no sample_time): give dt=, the "
            "period the module is called at (s)"
        )
    return dt


def pid(block: _core.PID, dt: float | None) -> Fragment:
    """bb.blocks.PID (cpp/blocks/src/pid.cpp): the 2-DOF PID, backward-Euler derivative
    filter, forward-Euler integral with clamping anti-windup, limits and output offset."""
    p = block.parameters
    inputs, outputs = _ports(block)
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
    output = common + f"$OUT[{out}][0] = {_clamp('v', '$P.u_min', '$P.u_max')};\n"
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
    params = (*tuple(_scalar(k, p[k]) for k in names), _scalar("ts", _period(block, dt)))
    state = tuple(_scalar(k, 0.0) for k in ("integral", "derivative", "prev_e_d", "started"))
    return Fragment("PID", block.name, inputs, outputs, _period(block, dt), output, update, params, state)


def state_feedback(block: _core.StateFeedback, dt: float | None) -> Fragment:
    """bb.blocks.StateFeedback (cpp/blocks/src/state_feedback.cpp): u = u_op + nbar r - K (x - x_op)."""
    p = block.parameters
    inputs, outputs = _ports(block)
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
    params = [_array("k", k), _scalar("nbar", p["nbar"]), _scalar("reference", p["reference"])]
    if p["x_op"]:
        params += [_array("x_op", p["x_op"]), _scalar("u_op", p["u_op"])]
    return Fragment("StateFeedback", block.name, inputs, outputs, _period(block, dt), code, "", tuple(params))


def state_space(block: _core.StateSpace, dt: float | None) -> Fragment:
    """bb.blocks.StateSpace (cpp/blocks/src/state_space.cpp): x[k+1] = A x + B u (+ offset),
    y = C x + D u, the D terms that are zero skipped."""
    p = block.parameters
    inputs, outputs = _ports(block)
    n, m, _q = len(p["x0"]), len(inputs), len(outputs)
    u = f"const $R u[{m}] = {{{', '.join(f'$IN[{port.name}][0]' for port in inputs)}}};\n" if m else ""
    output = u
    for i, port in enumerate(outputs):
        output += "{\n$R v = 0;\n"
        if n:
            output += f"int j;\nfor (j = 0; j < {n}; ++j) v += $P.C[{i * n} + j] * $S.x[j];\n"
        if m:
            output += f"{{\nint j;\nfor (j = 0; j < {m}; ++j) {{\n"
            output += f"if ($P.D[{i * m} + j] != 0) v += $P.D[{i * m} + j] * u[j];\n}}\n}}\n"
        output += f"$OUT[{port.name}][0] = v;\n}}\n"
    update = ""
    if n:
        update = u + f"$R next[{n}];\nint i, j;\nfor (i = 0; i < {n}; ++i) {{\n$R v = 0;\n"
        update += f"for (j = 0; j < {n}; ++j) v += $P.A[i * {n} + j] * $S.x[j];\n"
        if m:
            update += f"for (j = 0; j < {m}; ++j) v += $P.B[i * {m} + j] * u[j];\n"
        if p["offset"]:
            update += "v += $P.offset[i];\n"
        update += f"next[i] = v;\n}}\nfor (i = 0; i < {n}; ++i) $S.x[i] = next[i];\n"
    params = [_array(key, p[key]) for key in ("A", "B", "C", "D") if p[key]]
    if p["offset"]:
        params.append(_array("offset", p["offset"]))
    state = (_array("x", p["x0"]),) if n else ()
    return Fragment(
        "StateSpace", block.name, inputs, outputs, _period(block, dt), output, update, tuple(params), state
    )


def low_pass(block: _core.LowPass, dt: float | None) -> Fragment:
    """bb.blocks.LowPass (cpp/blocks/src/low_pass.cpp): y = x; x[k+1] = a x + (1 - a) u."""
    p = block.parameters
    inputs, outputs = _ports(block)
    width = int(p["width"])
    ts = _period(block, dt)
    # LowPass::pole: tau = 1 / (2 pi cutoff), a = exp(-Ts / tau), in double as the C++ block
    tau = 1.0 / (2.0 * math.pi * float(p["cutoff_hz"]))
    a = math.exp(-ts / tau)
    loop = f"int i;\nfor (i = 0; i < {width}; ++i) "
    output = loop + f"$OUT[{outputs[0].name}][i] = $S.x[i];\n"
    update = loop + f"$S.x[i] = $P.a * $S.x[i] + (($R)1.0 - $P.a) * $IN[{inputs[0].name}][i];\n"
    state = (_array("x", [p["initial"]] * width),)
    return Fragment("LowPass", block.name, inputs, outputs, ts, output, update, (_scalar("a", a),), state)


def _inherited(block: Any) -> float:
    """The period of a block that runs at every base step of the diagram it is in (a gain, a
    sum, ...): 0, the composition's period."""
    period = float(block.sample_time[0])
    return period


def saturation(block: _core.Saturation, dt: float | None) -> Fragment:
    """bb.blocks.Saturation (cpp/blocks/src/saturation.cpp): y = clamp(u, lower, upper)."""
    p = block.parameters
    inputs, outputs = _ports(block)
    code = f"int i;\nfor (i = 0; i < {inputs[0].width}; ++i) "
    code += f"$OUT[y][i] = {_clamp('$IN[u][i]', '$P.lower', '$P.upper')};\n"
    params = (_scalar("lower", p["lower"]), _scalar("upper", p["upper"]))
    return Fragment("Saturation", block.name, inputs, outputs, _inherited(block), code, "", params)


def gain(block: _core.Gain, dt: float | None) -> Fragment:
    """bb.blocks.Gain (cpp/blocks/src/gain.cpp): y = k u."""
    inputs, outputs = _ports(block)
    code = f"int i;\nfor (i = 0; i < {inputs[0].width}; ++i) $OUT[y][i] = $P.k * $IN[u][i];\n"
    params = (_scalar("k", block.parameters["k"]),)
    return Fragment("Gain", block.name, inputs, outputs, _inherited(block), code, "", params)


def sum_block(block: _core.Sum, dt: float | None) -> Fragment:
    """bb.blocks.Sum (cpp/blocks/src/sum.cpp): y = sum of sign_p in_p, accumulated from 0."""
    inputs, outputs = _ports(block)
    code = f"int i;\nfor (i = 0; i < {outputs[0].width}; ++i) {{\n$R acc = 0;\n"
    code += "".join(f"acc += $P.signs[{j}] * $IN[{port.name}][i];\n" for j, port in enumerate(inputs))
    code += "$OUT[y][i] = acc;\n}\n"
    params = (_array("signs", block.parameters["signs"]),)
    return Fragment("Sum", block.name, inputs, outputs, _inherited(block), code, "", params)


def constant(block: _core.Constant, dt: float | None) -> Fragment:
    """bb.blocks.Constant (cpp/blocks/src/sources.cpp): y = value."""
    inputs, outputs = _ports(block)
    value = block.parameters["value"]
    code = f"int i;\nfor (i = 0; i < {len(value)}; ++i) $OUT[y][i] = $P.value[i];\n"
    return Fragment("Constant", block.name, inputs, outputs, 0.0, code, "", (_array("value", value),))


# The block classes with an emitter (exact classes: a subclass may compute otherwise).
EMITTERS: dict[type, Callable[[Any, float | None], Fragment]] = {
    _core.PID: pid,
    _core.StateFeedback: state_feedback,
    _core.StateSpace: state_space,
    _core.LowPass: low_pass,
    _core.Saturation: saturation,
    _core.Gain: gain,
    _core.Sum: sum_block,
    _core.Constant: constant,
}


def fragment(block: Any, dt: float | None) -> Fragment:
    """The block as a Fragment; ParameterError naming the block when it cannot be generated."""
    emitter = EMITTERS.get(type(block))
    if emitter is not None:
        return emitter(block, dt)
    name = getattr(block, "name", repr(block))
    kind = type(block).__name__
    known = ", ".join(sorted(f"bb.blocks.{cls.__name__}" for cls in EMITTERS))
    from ..compiled import CompiledBlock  # the JIT block: its callbacks are Python, numba-compiled

    if isinstance(block, CompiledBlock):
        why = (
            "a CompiledBlock's callbacks are Python (compiled by numba), not a block C can be generated from"
        )
    elif isinstance(block, _core.NativeBlock) and not isinstance(block, _core.PythonBlock):
        why = f"no C emitter for a {kind}"
    else:
        why = f"a Python block ({kind}) may compute anything: C is generated only from known linear blocks"
    raise ParameterError(f"codegen: block {name!r} cannot be generated: {why}; generated are {known}")
