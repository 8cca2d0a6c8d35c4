"""A simulation's diagram as a picture: Graphviz DOT, rendered to SVG or PNG.

``sim.diagram()`` returns a :class:`DiagramGraph`. Its ``dot`` is the DOT
source, made from what the engine's diagram holds: every block with its
ports (widths, and a mark on each input with direct feedthrough), its sample
time and what it is written in (C++, Python, a numba-compiled Python block, a
C module run software-in-the-loop, an FMU), the plant drawn with a thick
border, and every wire from output port to input port. Rendering (``svg()``,
``png()``, ``save()``, a Jupyter cell) runs Graphviz's ``dot`` program; ``dot``
needs no Graphviz.

The source is deterministic: blocks in the order they were added, wires in the
order they were made, numbers written with ``%g``, so the same diagram gives
the same bytes (and a committed picture can be checked for being current).
"""

from __future__ import annotations

import html
import os
import shutil
import subprocess
import sys
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from . import _core
from .block import Block
from .cblock import CBlock
from .compiled import CompiledBlock
from .errors import DiagramRenderError

# What a block is written in -> (its words in the picture, fill, border). The fills are pale
# so the port names read on them; each kind is also the node's SVG class (``bb-<kind>``).
KINDS: dict[str, tuple[str, str, str]] = {
    "cpp": ("C++", "#dae8fc", "#6c8ebf"),
    "python": ("Python", "#fff2cc", "#d6b656"),
    "compiled": ("Python, compiled (numba)", "#d5e8d4", "#82b366"),
    "c": ("C module (SIL)", "#f8cecc", "#b85450"),
    "fmu": ("FMU", "#e1d5e7", "#9673a6"),
}
FEEDTHROUGH_MARK = "\u25b8"  # ▸ before an input the block's outputs read in the same step
FONT = "Helvetica"

RENDER_FORMATS = ("svg", "png", "pdf")


@dataclass(frozen=True)
class BlockNode:
    """One block as the picture shows it."""

    name: str
    type_name: str  # the class: PID, CartPole, or the Python block's own class
    kind: str  # a key of KINDS
    inputs: tuple[tuple[str, int, bool], ...]  # (name, width, direct feedthrough)
    outputs: tuple[tuple[str, int], ...]  # (name, width)
    period: float  # seconds; <= 0: inherited (every base step)
    offset: float
    is_plant: bool


@dataclass(frozen=True)
class Wire:
    """One connection: an output port to an input port, and the signal's width."""

    src: str
    output: str
    dst: str
    input: str
    width: int


class DiagramGraph:
    """A simulation's diagram as Graphviz DOT; renders itself with Graphviz's ``dot``.

    ``dot`` (also ``str(graph)``) is the DOT source. ``svg()`` and ``png()``
    render it, ``save(path)`` writes ``.svg``, ``.png``, ``.pdf`` or ``.dot``
    by the path's suffix, and a Jupyter cell shows the picture. Rendering
    raises ``bb.DiagramRenderError`` saying what to install when Graphviz's
    ``dot`` program is missing.
    """

    def __init__(self, blocks: Iterable[BlockNode], wires: Iterable[Wire], dt: float) -> None:
        self.blocks: tuple[BlockNode, ...] = tuple(blocks)
        self.wires: tuple[Wire, ...] = tuple(wires)
        self.dt = dt
        self.dot: str = _dot_source(self.blocks, self.wires, dt)

    def svg(self) -> str:
        """The picture as SVG text."""
        return render(self.dot, "svg").decode("utf-8")

    def png(self) -> bytes:
        """The picture as PNG bytes."""
        return render(self.dot, "png")

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Writes the picture (``.svg``, ``.png``, ``.pdf``) or the source (``.dot``); returns the path."""
        target = Path(path)
        fmt = target.suffix.lower().lstrip(".")
        if fmt == "dot":
            target.write_text(self.dot, encoding="utf-8")
            return target
        if fmt not in RENDER_FORMATS:
            raise DiagramRenderError(
                f"diagram.save({str(path)!r}): cannot tell the format from the suffix {target.suffix!r}; "
                f"use one of {', '.join('.' + f for f in (*RENDER_FORMATS, 'dot'))}"
            )
        target.write_bytes(render(self.dot, fmt))
        return target

    def _repr_svg_(self) -> str:
        """Jupyter's hook: the diagram shows as its picture."""
        return self.svg()

    def __str__(self) -> str:
        return self.dot

    def __repr__(self) -> str:
        return f"<DiagramGraph: {len(self.blocks)} blocks, {len(self.wires)} wires>"


def render(dot: str, fmt: str) -> bytes:
    """DOT source rendered by Graphviz's ``dot -T<fmt>``; DiagramRenderError if dot is missing or fails."""
    program = shutil.which("dot")
    if program is None:
        raise DiagramRenderError(
            "rendering a diagram needs Graphviz's 'dot' program, which is not on PATH: install Graphviz "
            "(Debian/Ubuntu: apt-get install graphviz; macOS: brew install graphviz; conda: conda install "
            "graphviz); the DOT source (diagram.dot) needs nothing"
        )
    done = subprocess.run([program, f"-T{fmt}"], input=dot.encode("utf-8"), capture_output=True, check=False)
    if done.returncode != 0:
        raise DiagramRenderError(
            f"Graphviz's dot -T{fmt} failed (exit status {done.returncode}): "
            f"{done.stderr.decode('utf-8', 'replace').strip()}"
        )
    return done.stdout


def diagram_of(
    members: Iterable[Any],
    engine_blocks: Mapping[int, _core.NativeBlock],
    diagram: _core.Diagram,
    plant: Any,
    dt: float,
) -> DiagramGraph:
    """The picture of a Simulation's diagram: its blocks (user objects, in the order added), their
    engine blocks (by ``id`` of the user object), the engine's diagram (its wires) and the plant."""
    nodes = [_node(block, engine_blocks[id(block)], block is plant) for block in members]
    widths = {(node.name, port): width for node in nodes for port, width in node.outputs}
    wires = [
        Wire(src, output, dst, port, widths[(src, output)])
        for src, output, dst, port in diagram.connections()
    ]
    return DiagramGraph(nodes, wires, dt)


def _node(block: Any, engine_block: _core.NativeBlock, is_plant: bool) -> BlockNode:
    period, offset = engine_block.sample_time
    return BlockNode(
        name=engine_block.name,
        type_name=type(block).__name__,
        kind=_kind(block),
        inputs=tuple((str(n), int(w), bool(f)) for n, w, f in engine_block.inputs),
        outputs=tuple((str(n), int(w)) for n, w in engine_block.outputs),
        period=float(period),
        offset=float(offset),
        is_plant=is_plant,
    )


def _kind(block: Any) -> str:
    if isinstance(block, CompiledBlock):
        return "compiled"
    if isinstance(block, CBlock):
        return "c"
    # An FMU block exists only once its module is imported, so a module not yet loaded
    # holds none: asking sys.modules keeps the FMI code out of every diagram's import.
    fmu_module = sys.modules.get("blockbridge.fmi.fmu_block")
    if fmu_module is not None and isinstance(block, fmu_module.FMU):
        return "fmu"
    if isinstance(block, Block):
        return "python"
    return "cpp"


# -- DOT ------------------------------------------------------------------------------------
def _dot_source(blocks: tuple[BlockNode, ...], wires: tuple[Wire, ...], dt: float) -> str:
    lines = [
        "digraph blockbridge {",
        f'  graph [rankdir=LR, nodesep=0.35, ranksep=0.6, fontname="{FONT}", fontsize=10, '
        f"labeljust=l, label={_html(_legend(blocks, dt))}];",
        f'  node [shape=plain, fontname="{FONT}", fontsize=11];',
        f'  edge [fontname="{FONT}", fontsize=9, arrowsize=0.7];',
    ]
    for node in blocks:
        fill, border = KINDS[node.kind][1:]
        lines.append(
            f"  {_quote(node.name)} [class={_quote('bb-' + node.kind)}, tooltip={_quote(_tooltip(node))}, "
            f"label={_html(_table(node, fill, border))}];"
        )
    for wire in wires:
        attrs = [
            f"tailport={_quote('out_' + wire.output + ':e')}",
            f"headport={_quote('in_' + wire.input + ':w')}",
            f"tooltip={_quote(f'{wire.src}.{wire.output} -> {wire.dst}.{wire.input} [{wire.width}]')}",
        ]
        if wire.width > 1:  # as Simulink shows a signal's dimension on a wider wire
            attrs.append(f"label={_quote(str(wire.width))}")
        lines.append(f"  {_quote(wire.src)} -> {_quote(wire.dst)} [{', '.join(attrs)}];")
    lines.append("}")
    return "\n".join(lines) + "\n"


def sample_time_text(period: float, offset: float) -> str:
    """A block's sample time in words: ``Ts 0.01 s``, ``Ts 0.01 s offset 0.005 s``, ``Ts inherited``."""
    if period <= 0.0:
        return "Ts inherited (every step)"
    return f"Ts {period:g} s" + (f" offset {offset:g} s" if offset > 0.0 else "")


def _table(node: BlockNode, fill: str, border: str) -> str:
    """The node's HTML-like label: a header, then inputs (left) beside outputs (right), each a port."""
    what = f"{node.type_name} \u00b7 {KINDS[node.kind][0]}" + (" \u00b7 plant" if node.is_plant else "")
    header = (
        f'<B>{_esc(node.name)}</B><BR/><FONT POINT-SIZE="9">{_esc(what)}</FONT>'
        f'<BR/><FONT POINT-SIZE="9">{_esc(sample_time_text(node.period, node.offset))}</FONT>'
    )
    frame = ' BORDER="3" STYLE="ROUNDED"' if node.is_plant else ' BORDER="1" STYLE="ROUNDED"'
    rows = [f'<TR><TD COLSPAN="2" BORDER="0" CELLPADDING="3">{header}</TD></TR>']
    for i in range(max(len(node.inputs), len(node.outputs), 1)):
        left = right = '<TD BORDER="0"></TD>'
        if i < len(node.inputs):
            name, width, feedthrough = node.inputs[i]
            text = (f"{FEEDTHROUGH_MARK} " if feedthrough else "") + _port_text(name, width)
            left = f'<TD PORT="{_esc("in_" + name)}" ALIGN="LEFT" BORDER="1">{_esc(text)}</TD>'
        if i < len(node.outputs):
            name, width = node.outputs[i]
            text = _port_text(name, width)
            right = f'<TD PORT="{_esc("out_" + name)}" ALIGN="RIGHT" BORDER="1">{_esc(text)}</TD>'
        rows.append(f"<TR>{left}{right}</TR>")
    return (
        f'<TABLE{frame} CELLBORDER="0" CELLSPACING="2" CELLPADDING="2" BGCOLOR="{fill}" COLOR="{border}">'
        + "".join(rows)
        + "</TABLE>"
    )


def _port_text(name: str, width: int) -> str:
    return name if width == 1 else f"{name} [{width}]"


def _tooltip(node: BlockNode) -> str:
    inputs = (
        ", ".join(f"{n}[{w}]" + (" direct feedthrough" if f else "") for n, w, f in node.inputs) or "none"
    )
    outputs = ", ".join(f"{n}[{w}]" for n, w in node.outputs) or "none"
    return (
        f"{node.name}: {node.type_name} ({KINDS[node.kind][0]}{', the plant' if node.is_plant else ''}); "
        f"{sample_time_text(node.period, node.offset)}; inputs: {inputs}; outputs: {outputs}"
    )


def _legend(blocks: tuple[BlockNode, ...], dt: float) -> str:
    """The caption: the base step, the colours of the kinds present, and the feedthrough mark."""
    kinds = [k for k in KINDS if any(node.kind == k for node in blocks)]
    swatches = "".join(
        f'<TD BGCOLOR="{KINDS[k][1]}" BORDER="1" COLOR="{KINDS[k][2]}">{_esc(KINDS[k][0])}</TD>'
        for k in kinds
    )
    notes = (
        f"base step dt = {dt:g} s",
        f"{FEEDTHROUGH_MARK} an input with direct feedthrough",
        "thick border: the plant",
    )
    text = "".join(f'{_esc(line)}<BR ALIGN="LEFT"/>' for line in notes)
    return (
        f'<TABLE BORDER="0" CELLSPACING="4" CELLPADDING="2"><TR>{swatches}'
        f'<TD BORDER="0" ALIGN="LEFT" BALIGN="LEFT">{text}</TD></TR></TABLE>'
    )


def _esc(text: str) -> str:
    return html.escape(text, quote=True)


def _html(label: str) -> str:
    """An HTML-like DOT label: the text between < and >."""
    return f"<{label}>"


def _quote(text: str) -> str:
    """A DOT double-quoted string."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'
