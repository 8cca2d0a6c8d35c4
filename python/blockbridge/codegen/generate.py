"""``generate``: a controller (a block, a composition, an LTI system, a design result) as a C
module in a folder (docs/guides/codegen.md)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from .. import _core
from ..errors import ParameterError
from ..mpc import MpcController
from . import files
from .composition import Composition, execution_order
from .emitters import fragment
from .fragment import Fragment, Port
from .lti import is_lti, lti_block
from .module import PRECISIONS, Wiring, c_identifier, check_name, header, source
from .mpc import generate_mpc


def generate(
    controller: Any,
    out_dir: str | Path,
    name: str,
    precision: str = "double",
    *,
    dt: float | None = None,
    method: str = "zoh",
    inputs: Sequence[str] | None = None,
    outputs: Sequence[str] | None = None,
    source: str | None = None,
) -> Path:
    """Writes the C module of ``controller`` into ``out_dir``: ``<name>.h``, ``<name>.c``,
    ``blockbridge.json`` (the manifest), ``CMakeLists.txt`` and ``README.md``; returns the folder.

    controller: a built-in block (``bb.blocks.PID``, ``StateFeedback``, ``StateSpace``,
    ``LowPass``, ``Saturation``, ``Gain``, ``Sum``, ``Constant``), a ``Composition`` or a list of
    blocks and ``(src.output(p), dst.input(q))`` pairs, a python-control LTI system (ports
    ``inputs``/``outputs``, default its signal names; continuous: sampled at ``dt`` by
    ``method``), a ``design.*`` result, or the MPC block (``design.mpc``'s result: OSQP's generated
    solver behind the same header, ``codegen.mpc``). precision: "double" or "float", the module's real
    type. dt: the period, s, of blocks that run at every base step (no sample_time of their
    own). source: what the module was generated from, in words, for its manifest and README
    (default: the blocks'). ParameterError naming the block and why for what cannot be
    generated.
    """
    if precision not in PRECISIONS:
        raise ParameterError(f"codegen: precision {precision!r} is not one of {sorted(PRECISIONS)}")
    check_name(name)
    if dt is not None and not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise ParameterError(f"codegen: dt={dt!r} is not a period: a finite number of seconds > 0")
    if isinstance(controller, MpcController):  # design.mpc's result: OSQP's generated solver, wrapped
        return generate_mpc(controller, out_dir, name, precision, source)
    if not isinstance(controller, (_core.NativeBlock, Composition, list, tuple)) and callable(
        getattr(controller, "codegen", None)
    ):  # a design.* result: through the blocks it makes
        return Path(controller.codegen(out_dir, name, precision=precision, dt=dt))
    if is_lti(controller):
        block = lti_block(controller, dt, method, inputs=inputs, outputs=outputs, name=name)
        what = f"python-control {type(controller).__name__} (discretized by {method!r} where continuous)"
        return _write(Composition([block]), out_dir, name, precision, None, source or what)
    if isinstance(controller, Composition):
        comp = controller
    elif isinstance(controller, (list, tuple)):
        comp = Composition.of(controller)
    else:
        comp = Composition([controller])
    return _write(comp, out_dir, name, precision, dt, source)


def _describe(comp: Composition) -> str:
    return " -> ".join(f"bb.blocks.{type(b).__name__} {b.name!r}" for b in comp.blocks)


def _period(fragments: list[Fragment], dt: float | None) -> float:
    periods = {f.period for f in fragments if f.period > 0.0}
    if len(periods) > 1:
        listed = ", ".join(f"{f.name!r} at {f.period:g} s" for f in fragments if f.period > 0.0)
        raise ParameterError(
            f"codegen: the blocks run at different periods ({listed}): a module has one sample time; "
            "give them one sample_time"
        )
    if periods:
        return periods.pop()
    if dt is None:
        raise ParameterError(
            f"codegen: no block has a sample time ({[f.name for f in fragments]}): give dt=, the period "
            "the module is called at (s)"
        )
    return float(dt)


def _index(comp: Composition, ref: Any, what: str) -> int:
    for i, block in enumerate(comp.blocks):
        if ref.block is block or ref.block.name == block.name:
            return i
    raise ParameterError(
        f"codegen: a connection's {what} is on block {ref.block.name!r}, which is not among the blocks "
        f"{[b.name for b in comp.blocks]}"
    )


def wire(comp: Composition, fragments: list[Fragment]) -> tuple[Wiring, list[int]]:
    """Each port's C expression and the execution order of a composition."""
    names = [b.name for b in comp.blocks]
    if len(set(names)) != len(names):
        raise ParameterError(f"codegen: two blocks share a name in {names}: give each its own")
    driver: dict[tuple[int, str], tuple[int, str]] = {}
    read: set[tuple[int, str]] = set()
    for src, dst in comp.connections:
        if not src.is_output or dst.is_output:
            raise ParameterError(
                f"codegen: a connection goes from an output to an input, got {src.block.name}.{src.port} "
                f"-> {dst.block.name}.{dst.port}"
            )
        s, d = _index(comp, src, "source"), _index(comp, dst, "destination")
        if (d, dst.port) in driver:
            raise ParameterError(f"codegen: input {dst.block.name}.{dst.port} is connected twice")
        driver[(d, dst.port)] = (s, src.port)
        read.add((s, src.port))
    taken: set[str] = set()
    sources: dict[tuple[int, str], str] = {}
    sinks: dict[tuple[int, str], str] = {}
    internal: list[tuple[int, Port, str]] = []
    ins: list[Port] = []
    outs: list[Port] = []
    offsets: dict[str, int] = {}
    n_in = n_out = 0
    for i, frag in enumerate(fragments):
        for port in frag.outputs:
            if (i, port.name) in read:
                c = c_identifier(f"sig_{frag.name}_{port.name}", taken)
                sinks[(i, port.name)] = c
                internal.append((i, port, c))
            else:
                if any(p.name == port.name for p in outs):
                    raise ParameterError(
                        f"codegen: two unconnected outputs are named {port.name!r} (one on {frag.name!r}): "
                        "a module's output names are its own: connect one, or generate them as two modules"
                    )
                sinks[(i, port.name)] = f"(outputs + {n_out})"
                outs.append(port)
                n_out += port.width
    feeds: dict[int, set[int]] = {i: set() for i in range(len(fragments))}
    for i, frag in enumerate(fragments):
        for port in frag.inputs:
            if (i, port.name) in driver:
                s, sp = driver[(i, port.name)]
                sources[(i, port.name)] = sinks[(s, sp)]
                if port.direct_feedthrough:
                    feeds[i].add(s)
                continue
            if port.name in offsets:  # one module input feeds every unconnected input of its name
                first = next(p for p in ins if p.name == port.name)
                if first.width != port.width:
                    raise ParameterError(
                        f"codegen: input {port.name!r} is {first.width} wide on one block, {port.width} on "
                        f"{frag.name!r}"
                    )
                sources[(i, port.name)] = f"(inputs + {offsets[port.name]})"
                continue
            offsets[port.name] = n_in
            sources[(i, port.name)] = f"(inputs + {n_in})"
            ins.append(port)
            n_in += port.width
    order = execution_order(comp.blocks, feeds)
    if not outs:
        raise ParameterError(
            f"codegen: every output of {names} is connected: the module would output nothing"
        )
    ins = [Port(p.name, p.width, _feeds_through(p.name, fragments, driver, feeds, read)) for p in ins]
    return Wiring(sources, sinks, internal, ins, outs), order


def _feeds_through(
    name: str,
    fragments: list[Fragment],
    driver: dict[tuple[int, str], tuple[int, str]],
    feeds: dict[int, set[int]],
    read: set[tuple[int, str]],
) -> bool:
    """Does the module input ``name`` reach an unconnected output within one _output call?"""
    reached = {
        i
        for i, f in enumerate(fragments)
        for p in f.inputs
        if p.name == name and (i, p.name) not in driver and p.direct_feedthrough
    }
    grew = True
    while grew:
        more = {i for i in feeds if feeds[i] & reached} - reached
        reached |= more
        grew = bool(more)
    return any((i, p.name) not in read for i in reached for p in fragments[i].outputs)


def _write(
    comp: Composition, out_dir: str | Path, name: str, precision: str, dt: float | None, what: str | None
) -> Path:
    if not comp.blocks:
        raise ParameterError("codegen: no blocks to generate")
    fragments = [fragment(block, dt) for block in comp.blocks]
    period = _period(fragments, dt)
    fragments = [fragment(block, period) for block in comp.blocks]  # blocks without one run at it
    wiring, order = wire(comp, fragments)
    taken: set[str] = {"params", "unused"}
    members = [c_identifier(f.name, taken) for f in fragments]
    h = header(name, precision, period, fragments, members, wiring)
    c = source(name, precision, fragments, members, order, wiring)
    return files.write(out_dir, name, precision, period, wiring, h, c, what or _describe(comp))
