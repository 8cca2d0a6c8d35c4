"""sim.diagram(): the diagram as Graphviz DOT, and its pictures.

References: the DOT is read back by Graphviz's own parser (``dot -Tjson0``) and
each node's HTML-like label by an XML parser, never by the code that wrote
them; the expected blocks, wires, sample times and feedthrough are written out
here from the case study's documented wiring (plant -> position loop -> angle
PID -> low-pass -> plant) and from the blocks' own declarations.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import pytest

import blockbridge as bb
from blockbridge import case_study, config

ROOT = Path(__file__).resolve().parents[2]
DOCS_DOT = ROOT / "docs" / "diagrams" / "case_study.dot"
DOCS_SVG = ROOT / "docs" / "diagrams" / "case_study.svg"
SVG_NS = "{http://www.w3.org/2000/svg}"
XLINK_NS = "{http://www.w3.org/1999/xlink}"

needs_dot = pytest.mark.skipif(
    shutil.which("dot") is None, reason="Graphviz's dot is not installed (tools/apt-packages.txt lists it)"
)


# -- reading DOT back, independently ---------------------------------------------------------
def parse(dot: str) -> dict[str, Any]:
    """Graphviz's reading of the DOT: nodes (name -> attributes) and edges (with node names)."""
    out = subprocess.run(["dot", "-Tjson0"], input=dot.encode(), capture_output=True, check=True).stdout
    graph = json.loads(out)
    nodes = {obj["name"]: obj for obj in graph.get("objects", [])}
    names = {obj["_gvid"]: obj["name"] for obj in graph.get("objects", [])}
    edges = [dict(e, tail_name=names[e["tail"]], head_name=names[e["head"]]) for e in graph.get("edges", [])]
    return {"nodes": nodes, "edges": edges}


def wires(graph: dict[str, Any]) -> set[tuple[str, str, str, str]]:
    """(source block, output, destination block, input) of each edge, from its tail/head ports."""

    def port(value: str, prefix: str) -> str:
        name = value.split(":")[0]
        assert name.startswith(prefix), value
        return name[len(prefix) :]

    return {
        (e["tail_name"], port(e["tailport"], "out_"), e["head_name"], port(e["headport"], "in_"))
        for e in graph["edges"]
    }


def label_cells(node: dict[str, Any]) -> tuple[str, dict[str, str]]:
    """(the header's text, port id -> the port cell's text) of a node's HTML-like label."""
    table = ET.fromstring(node["label"].strip()[1:-1] if node["label"].startswith("<<") else node["label"])
    cells = list(table.iter("TD"))
    header = " ".join("".join(cells[0].itertext()).split())
    ports = {td.attrib["PORT"]: "".join(td.itertext()) for td in cells if "PORT" in td.attrib}
    return header, ports


# -- the diagrams ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def case() -> bb.Simulation:
    sim, _ = case_study.build(config.load())
    return sim


class Mix(bb.Block):
    """Two inputs, only `a` read in outputs; a width-2 output; 10 ms with a 5 ms offset."""

    def __init__(self) -> None:
        super().__init__(
            inputs={"a": 1, "b": 1},
            outputs={"y": 2},
            sample_time=(0.01, 0.005),
            direct_feedthrough=["a"],
            name="mix",
        )


class Pick(bb.Block):
    """A width-2 input, one width-1 output, no feedthrough, inherited sample time."""

    def __init__(self) -> None:
        super().__init__(inputs={"v": 2}, outputs={"force": 1}, direct_feedthrough=False, name="pick")


def custom() -> bb.Simulation:
    sim = bb.Simulation(bb.CartPole(dt=1e-3))
    mix, pick = sim.add(Mix()), sim.add(Pick())
    gain = sim.add(bb.blocks.Gain(2.0, name="double"))
    sim.connect(sim.plant.output("phi"), mix.input("a"))
    sim.connect(sim.plant.output("x"), gain.input("u"))
    sim.connect(gain.output("y"), mix.input("b"))
    sim.connect(mix.output("y"), pick.input("v"))
    sim.connect(pick.output("force"), sim.plant.input("force"))
    return sim


CASE_WIRES = {
    ("plant", "x", "position", "x"),
    ("plant", "phi", "pid", "phi"),
    ("position", "phi_ref", "pid", "setpoint"),
    ("pid", "force", "low_pass", "u"),
    ("low_pass", "y", "plant", "force"),
}


# -- the DOT --------------------------------------------------------------------------------
@needs_dot
def test_the_case_study_names_every_block_and_wire_with_its_ports(case: bb.Simulation) -> None:
    graph = parse(case.diagram().dot)
    assert set(graph["nodes"]) == {"plant", "position", "pid", "low_pass"}
    assert wires(graph) == CASE_WIRES
    assert len(graph["edges"]) == len(CASE_WIRES)
    # every C++ block, in C++'s style; the plant says it is the plant
    assert {node["class"] for node in graph["nodes"].values()} == {"bb-cpp"}
    header, ports = label_cells(graph["nodes"]["plant"])
    assert "CartPole" in header and "C++" in header and "plant" in header
    assert set(ports) == {"in_force", "out_x", "out_x_dot", "out_phi", "out_phi_dot"}


@needs_dot
def test_the_case_study_shows_sample_times_and_feedthrough(case: bb.Simulation) -> None:
    nodes = parse(case.diagram().dot)["nodes"]
    assert "Ts 0.001 s" in label_cells(nodes["plant"])[0]  # the cart-pole steps at its dt
    for name in ("position", "pid", "low_pass"):
        assert "Ts inherited" in label_cells(nodes[name])[0]
    # A PID's output reads its inputs in the same step; a first-order low-pass's output is its state.
    mark = "\u25b8"
    _, pid_ports = label_cells(nodes["pid"])
    assert pid_ports["in_phi"].startswith(mark) and pid_ports["in_setpoint"].startswith(mark)
    _, lpf_ports = label_cells(nodes["low_pass"])
    assert lpf_ports["in_u"] == "u"
    assert "direct feedthrough" not in nodes["low_pass"]["tooltip"]


@needs_dot
def test_a_custom_diagram_shows_python_blocks_widths_offsets_and_partial_feedthrough() -> None:
    graph = parse(custom().diagram().dot)
    nodes = graph["nodes"]
    assert set(nodes) == {"plant", "mix", "pick", "double"}
    assert wires(graph) == {
        ("plant", "phi", "mix", "a"),
        ("plant", "x", "double", "u"),
        ("double", "y", "mix", "b"),
        ("mix", "y", "pick", "v"),
        ("pick", "force", "plant", "force"),
    }
    assert nodes["mix"]["class"] == nodes["pick"]["class"] == "bb-python"
    assert nodes["double"]["class"] == nodes["plant"]["class"] == "bb-cpp"
    mix_header, mix_ports = label_cells(nodes["mix"])
    assert "Mix" in mix_header and "Python" in mix_header
    assert "Ts 0.01 s offset 0.005 s" in mix_header
    assert mix_ports == {"in_a": "\u25b8 a", "in_b": "b", "out_y": "y [2]"}
    _, pick_ports = label_cells(nodes["pick"])
    assert pick_ports == {"in_v": "v [2]", "out_force": "force"}
    # a width-2 wire carries its width, as Simulink shows a signal's dimension
    widths = {(e["tail_name"], e["head_name"]): e.get("label") for e in graph["edges"]}
    assert widths[("mix", "pick")] == "2" and not widths[("pick", "plant")]


def test_the_same_diagram_gives_the_same_bytes() -> None:
    assert custom().diagram().dot == custom().diagram().dot
    assert str(custom().diagram()) == custom().diagram().dot


@needs_dot
def test_compiled_blocks_have_their_own_style() -> None:
    pytest.importorskip("numba")

    class Negate(bb.CompiledBlock):
        def __init__(self) -> None:
            super().__init__(inputs={"phi": 1}, outputs={"force": 1}, name="negate")

        @staticmethod
        def outputs(ctx: Any, u: Any, y: Any) -> None:
            y.force = -u.phi

    sim = bb.Simulation(bb.CartPole(dt=1e-3))
    sim.close_loop(Negate())
    nodes = parse(sim.diagram().dot)["nodes"]
    assert nodes["negate"]["class"] == "bb-compiled"
    assert "compiled (numba)" in label_cells(nodes["negate"])[0]


@needs_dot
def test_fmu_blocks_have_their_own_style(tmp_path: Path) -> None:
    pythonfmu = pytest.importorskip("pythonfmu")
    pytest.importorskip("fmpy")
    fixture = Path(__file__).parent / "fmu_block_fixtures" / "feedthrough_gain.py"
    fmu = pythonfmu.FmuBuilder.build_FMU(fixture, dest=tmp_path)
    sim = bb.Simulation(dt=1e-3)
    sim.add(bb.blocks.FMU(fmu, inputs={"u": "u"}, outputs=["y"], step_size=1e-3, name="gain"))
    nodes = parse(sim.diagram().dot)["nodes"]
    assert nodes["gain"]["class"] == "bb-fmu"
    assert "FMU" in label_cells(nodes["gain"])[0]


# -- the pictures ---------------------------------------------------------------------------
@needs_dot
def test_the_svg_renders_with_every_block_name(case: bb.Simulation, tmp_path: Path) -> None:
    picture = case.diagram()
    svg = ET.fromstring(picture.svg())
    texts = {"".join(t.itertext()).strip() for t in svg.iter(f"{SVG_NS}text")}
    assert {"plant", "position", "pid", "low_pass"} <= texts
    assert picture._repr_svg_() == picture.svg()
    png = picture.save(tmp_path / "case.png")
    assert png.read_bytes().startswith(b"\x89PNG\r\n\x1a\n")
    assert ET.parse(picture.save(tmp_path / "case.svg")).getroot().tag == f"{SVG_NS}svg"
    assert (picture.save(tmp_path / "case.dot")).read_text() == picture.dot


def test_a_suffix_that_names_no_format_is_refused(tmp_path: Path) -> None:
    with pytest.raises(bb.DiagramRenderError, match=r"'\.jpeg'.*\.svg, \.png, \.pdf, \.dot"):
        custom().diagram().save(tmp_path / "d.jpeg")


def test_without_graphviz_the_dot_source_works_and_rendering_says_what_to_install(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setenv("PATH", str(tmp_path))  # no dot program on it
    picture = custom().diagram()
    assert picture.dot.startswith("digraph")
    with pytest.raises(bb.DiagramRenderError, match=r"'dot' program.*apt-get install graphviz"):
        picture.svg()
    with pytest.raises(bb.DiagramRenderError, match="Graphviz"):
        picture.save(tmp_path / "d.png")


# -- the docs' picture is current -----------------------------------------------------------
@needs_dot
def test_the_docs_picture_is_the_case_studys_current_diagram(case: bb.Simulation) -> None:
    """docs/diagrams/ holds the case study's DOT and its SVG (tools/render_diagrams.py writes both)."""
    dot = case.diagram().dot
    assert DOCS_DOT.read_text(encoding="utf-8") == dot, "run tools/render_diagrams.py"
    # The SVG is Graphviz's drawing of that source: a node titled by each block, an edge
    # whose tooltip names each wire's ports.
    svg = ET.parse(DOCS_SVG).getroot()
    groups = list(svg.iter(f"{SVG_NS}g"))
    nodes = {g.findtext(f"{SVG_NS}title") for g in groups if "node" in (g.get("class") or "").split()}
    edge_tips = {
        a.get(f"{XLINK_NS}title") for g in groups if g.get("class") == "edge" for a in g.iter(f"{SVG_NS}a")
    }
    assert nodes == {"plant", "position", "pid", "low_pass"}
    assert edge_tips == {f"{src}.{out} -> {dst}.{inp} [1]" for src, out, dst, inp in CASE_WIRES}
