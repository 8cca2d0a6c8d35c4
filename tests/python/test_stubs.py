"""python/blockbridge/_core.pyi is what the installed bindings generate (tools/gen_stubs.py)."""

from __future__ import annotations

import ast
import importlib.util
import re
from pathlib import Path
from types import ModuleType

import pytest

import blockbridge as bb
from blockbridge import _core

ROOT = Path(__file__).resolve().parents[2]


def _gen_stubs() -> ModuleType:
    spec = importlib.util.spec_from_file_location("gen_stubs", ROOT / "tools" / "gen_stubs.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def generated() -> str:
    # The lint tools (make test's environment has them; make test-lowest's has the test group only).
    pytest.importorskip("pybind11_stubgen", reason="the lint group's pybind11-stubgen is not installed")
    pytest.importorskip("ruff", reason="the lint group's ruff is not installed")
    return str(_gen_stubs().generate())


def _classes(text: str) -> dict[str, ast.ClassDef]:
    return {node.name: node for node in ast.parse(text).body if isinstance(node, ast.ClassDef)}


def test_the_committed_stub_is_the_generated_one(generated: str) -> None:
    assert (ROOT / "python" / "blockbridge" / "_core.pyi").read_text() == generated, "run make stubs"


def test_the_check_reports_a_stub_its_binding_has_moved_away_from(
    generated: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    # The committed stub as it would read had Engine.log_probe's binding renamed `probe`.
    stale = tmp_path / "_core.pyi"
    assert "def log_probe(self, block: NativeBlock, probe: str, name: str)" in generated
    stale.write_text(generated.replace("probe: str, name: str", "port: str, name: str"))
    gen_stubs = _gen_stubs()
    monkeypatch.setattr(gen_stubs, "STUB", stale)
    monkeypatch.setattr(gen_stubs, "ROOT", tmp_path)
    assert gen_stubs.main(["gen_stubs.py", "--check"]) == 1
    assert "+    def log_probe(self, block: NativeBlock, probe: str, name: str)" in capsys.readouterr().out
    stale.write_text(generated)
    assert gen_stubs.main(["gen_stubs.py", "--check"]) == 0


def test_every_binding_is_in_the_stub_and_nothing_else(generated: str) -> None:
    declared = {
        node.name if isinstance(node, (ast.ClassDef, ast.FunctionDef)) else node.target.id  # type: ignore[union-attr]
        for node in ast.parse(generated).body
        if isinstance(node, (ast.ClassDef, ast.FunctionDef))
        or (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name))
    } - {"__all__", "PlantOptions", "RotaryPendulumOptions"}
    public = {name for name in vars(_core) if not name.startswith("__")}
    assert declared == public


def test_the_exceptions_have_the_runtime_bases(generated: str) -> None:
    classes = _classes(generated)
    for name in ("Error", "BlockError", "NonFiniteSignalError", "SimulationBusyError", "UrdfError"):
        bases = [ast.unparse(b) for b in classes[name].bases]
        assert bases == [b.__name__ for b in getattr(bb, name).__bases__], name


def test_the_keyword_sets_are_the_constructors_keywords(generated: str) -> None:
    classes = _classes(generated)
    for typed_dict, plant in (("PlantOptions", bb.CartPole), ("RotaryPendulumOptions", bb.RotaryPendulum)):
        keys = [n.target.id for n in classes[typed_dict].body if isinstance(n, ast.AnnAssign)]  # type: ignore[union-attr]
        # The binding's own signature line: "__init__(self, *, M: float = 0.5, ..., **kwargs)".
        signature = plant.__init__.__doc__.splitlines()[0]
        assert keys == re.findall(r"(\w+): ", signature.split("*, ", 1)[1])


def test_the_wheel_module_has_no_benchmark_helpers() -> None:
    assert [name for name in dir(_core) if "bench" in name.lower()] == []
    assert not {"_NativePeer", "_StepClock", "NativePeer", "StepClock"} & set(dir(_core))
