"""The README's set-up and its references, as a new user meets them."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

from conftest import ROOT


def _make_dry_run(*args: str) -> list[str]:
    if shutil.which("make") is None:
        pytest.skip("make is not installed")
    out = subprocess.run(
        ["make", "-n", "-B", *args], cwd=ROOT, capture_output=True, text=True, check=True, timeout=60
    )
    return out.stdout.splitlines()


def test_install_never_pip_installs_into_the_base_python(tmp_path: Path) -> None:
    # A stock Debian/Ubuntu python3 refuses `pip install` (PEP 668): the base
    # interpreter may only make the virtual environment; pip runs inside it.
    venv = tmp_path / "env"
    lines = _make_dry_run("install", "PYTHON=/usr/bin/python3", f"VENV={venv}")
    base = [line for line in lines if "/usr/bin/python3" in line and not line.startswith("echo")]
    assert base, "the base interpreter should create the environment"
    assert all(re.search(r"/usr/bin/python3 -m venv ", line) for line in base), base
    pips = [line for line in lines if re.search(r"-m pip install", line)]
    assert pips, lines
    assert all(line.lstrip("@ ").startswith(f"{venv}/bin/python -m pip") for line in pips), pips


def test_tests_and_case_study_run_in_the_environment(tmp_path: Path) -> None:
    venv = tmp_path / "env"
    lines = _make_dry_run("run", "test-py", "PYTHON=/usr/bin/python3", f"VENV={venv}")
    assert any(f"{venv}/bin/python -m blockbridge.cli run" in line for line in lines)
    assert any(f"{venv}/bin/python -m pytest" in line for line in lines)


def _readme_paths() -> list[str]:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    # Paths the README names in code spans or links: relative, with a slash
    # and a file extension or a trailing slash.
    spans = re.findall(r"`([^`\s]+)`|\]\(([^)\s]+)\)", text)
    candidates = [a or b for a, b in spans]
    return [
        c
        for c in candidates
        if "/" in c
        and not c.startswith(("http", "/", ".venv/", "build/", "out/", "./out"))
        and re.search(r"(\.[a-z]+|/)$", c)
        and "*" not in c
    ]


def test_readme_points_only_at_files_in_the_project() -> None:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "shared/" not in text, "the README cites a file a user of the project does not have"
    paths = _readme_paths()
    assert "docs/model.md" in paths
    missing = [p for p in paths if not (ROOT / p.split(":")[0]).exists()]
    assert not missing, f"README names paths that do not exist: {missing}"
