"""Every script in examples/ runs to completion (each is meant to take < 30 s)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[2] / "examples").glob("*.py"))


@pytest.mark.parametrize("script", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_runs(script: Path, tmp_path: Path) -> None:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.run(
        [sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True, timeout=120, env=env
    )
    assert proc.returncode == 0, f"{script.name} failed:\n{proc.stdout}\n{proc.stderr}"
    assert proc.stdout.strip(), f"{script.name} printed nothing"


# A block callback's port read or write by key (u["phi"], y["force"][0] = ...): the examples
# show the attribute style the README and the blocks guide recommend (u.phi, y.force = ...).
ITEM_ACCESS = re.compile(r"\b[uy]\[\s*[\"']")


@pytest.mark.parametrize("script", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_uses_the_attribute_style(script: Path) -> None:
    lines = [
        f"{script.name}:{number}: {line.strip()}"
        for number, line in enumerate(script.read_text().splitlines(), 1)
        if ITEM_ACCESS.search(line)
    ]
    assert not lines, "port access by key instead of u.name / y.name = ...:\n" + "\n".join(lines)
