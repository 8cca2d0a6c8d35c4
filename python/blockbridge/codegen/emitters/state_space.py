"""The emitter of bb.blocks.StateSpace."""

from __future__ import annotations

from ... import _core
from ..fragment import Fragment
from .common import array, period, ports


def state_space(block: _core.StateSpace, dt: float | None) -> Fragment:
    """bb.blocks.StateSpace (cpp/blocks/src/state_space.cpp): x[k+1] = A x + B u (+ offset),
    y = C x + D u, the D terms that are zero skipped."""
    p = block.parameters
    inputs, outputs = ports(block)
    n, m = len(p["x0"]), len(inputs)
    u = f"const $R u[{m}] = {{{', '.join(f'$IN[{port.name}][0]' for port in inputs)}}};\n" if m else ""
    output = u + ("int j;\n" if n or m else "")
    for i, port in enumerate(outputs):
        output += "{\n$R v = 0;\n"
        if n:
            output += f"for (j = 0; j < {n}; ++j) v += $P.C[{i * n} + j] * $S.x[j];\n"
        if m:  # the C++ block skips the zero entries of D
            output += f"for (j = 0; j < {m}; ++j) {{\n"
            output += f"if ($P.D[{i * m} + j] != 0) v += $P.D[{i * m} + j] * u[j];\n}}\n"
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
    params = [array(key, p[key]) for key in ("A", "B", "C", "D") if p[key]]
    if p["offset"]:
        params.append(array("offset", p["offset"]))
    state = (array("x", p["x0"]),) if n else ()
    return Fragment(
        "StateSpace", block.name, inputs, outputs, period(block, dt), output, update, tuple(params), state
    )
