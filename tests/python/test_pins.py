"""The pinned tools and the lock: one place for each version, and make test installs exactly it."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from importlib import metadata
from pathlib import Path

import pytest

from conftest import ROOT

PINS = ROOT / "tools" / "pins.py"
LOCK = ROOT / "tools" / "requirements.lock"


def _pins(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, str(PINS), *args], capture_output=True, text=True, timeout=60, check=False
    )


def _make_extras() -> str:
    found = re.search(r"^EXTRAS\s*:=\s*(\S+)", (ROOT / "Makefile").read_text(), re.MULTILINE)
    assert found, "the Makefile names the extras make test installs"
    return found.group(1)


def test_every_tool_is_pinned_exactly_and_the_lock_agrees() -> None:
    tools = _pins("tools").stdout.split()
    names = {re.split(r"==", t)[0].lower() for t in tools}
    build = {"scikit-build-core", "pybind11", "cmake", "ninja"}
    assert build | {"ruff", "mypy", "pytest", "hypothesis", "pip"} <= names, tools
    # name, extras (mkdocstrings[python]) if any, ==, a version
    exact = r"[A-Za-z0-9_.-]+(\[[A-Za-z0-9_.,-]+\])?==[0-9][0-9A-Za-z.]*"
    assert all(re.fullmatch(exact, t) for t in tools), tools
    checked = _pins("check-lock", str(LOCK), _make_extras())
    assert checked.returncode == 0, checked.stderr


def test_the_tests_run_with_the_pinned_test_tools() -> None:
    pinned = dict(t.split("==") for t in _pins("group", "test").stdout.split())
    assert {name: metadata.version(name) for name in pinned} == pinned


def test_a_lock_that_disagrees_with_a_pin_is_named(tmp_path: Path) -> None:
    text = LOCK.read_text()
    ruff = re.search(r"^ruff==(\S+)$", text, re.MULTILINE)
    assert ruff, "the lock holds ruff"
    stale = tmp_path / "requirements.lock"
    stale.write_text(text.replace(ruff.group(0), "ruff==0.0.1").replace("\nnumpy==", "\n# numpy=="))
    checked = _pins("check-lock", str(stale), _make_extras())
    assert checked.returncode == 1
    assert f"ruff: pyproject.toml pins =={ruff.group(1)}, requirements.lock has 0.0.1" in checked.stderr
    assert "numpy: required by pyproject.toml, missing from requirements.lock" in checked.stderr


def test_ranges_are_the_requirements_with_their_extras_once_each() -> None:
    ranges = _pins("ranges", _make_extras()).stdout.splitlines()
    assert any(line.startswith("numpy>=") for line in ranges), ranges
    assert any(line.startswith("dask[distributed]>=") for line in ranges), ranges
    names = [re.split(r"[\[<>=;]", line)[0].lower() for line in ranges]
    assert len(names) == len(set(names)), ranges  # pandas and scipy are in two extras


def test_an_unknown_extra_is_refused_by_name() -> None:
    out = _pins("ranges", "test,nosuchextra")
    assert out.returncode != 0
    assert "no extra 'nosuchextra'" in out.stderr


def test_a_tool_at_another_version_is_reinstalled(monkeypatch: pytest.MonkeyPatch) -> None:
    # ensure_python_packages.sh installs what `pins.py missing` names: a tool left at another
    # version by an older checkout (or moved by hand) is named, never kept silently.
    spec = importlib.util.spec_from_file_location("pins", PINS)
    assert spec is not None and spec.loader is not None
    pins = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(pins)
    real = pins.metadata.version

    def older_ruff(name: str) -> str:
        return "0.0.1" if name == "ruff" else real(name)

    monkeypatch.setattr(pins.metadata, "version", older_ruff)
    ruff = next(t for t in pins.tools() if t.startswith("ruff=="))
    assert ruff in pins.missing()
