"""Install hints name blockbridge's own distribution, never the unrelated `blockbridge` on the index."""

from __future__ import annotations

import re
from importlib import metadata
from pathlib import Path

import tomllib

from blockbridge._install import DISTRIBUTION, extra_hint
from conftest import ROOT

# `pip install blockbridge`, `pip install 'blockbridge[mpc]'`, "blockbridge[fmi]": the
# unrelated project's name, not followed by the "-ode" of this one's.
OLD_FORM = re.compile(r"""pip install\s+['"]?blockbridge(?![-\w])|['"`]blockbridge\[""")


def _user_facing_files() -> list[Path]:
    roots = ["python/blockbridge", "docs", "examples", "bench", "tools"]
    files = [ROOT / "README.md"]
    for root in roots:
        files += [p for p in (ROOT / root).rglob("*") if p.suffix in {".py", ".md", ".pyi", ".toml", ".sh"}]
    return files


def test_no_file_tells_a_user_to_install_the_other_project() -> None:
    found = [
        f"{path.relative_to(ROOT)}:{n}: {line.strip()}"
        for path in _user_facing_files()
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
        if OLD_FORM.search(line)
    ]
    assert not found, "\n".join(found)


def test_the_pattern_finds_the_old_form() -> None:
    assert OLD_FORM.search("bb.Viewer needs viser: pip install 'blockbridge[view]'")
    assert OLD_FORM.search("pip install blockbridge")
    assert not OLD_FORM.search(extra_hint("view"))


def test_the_distribution_is_the_one_installed_and_published() -> None:
    with (ROOT / "pyproject.toml").open("rb") as f:
        assert tomllib.load(f)["project"]["name"] == DISTRIBUTION
    assert metadata.version(DISTRIBUTION)
    assert extra_hint("mpc").startswith(f"pip install '{DISTRIBUTION}[mpc]'")
