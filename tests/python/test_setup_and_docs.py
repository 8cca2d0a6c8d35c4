"""The README's set-up, the README and the docs' references, as a new user meets them."""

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


def _named_paths(text: str) -> list[tuple[str, bool]]:
    """Paths a page names in code spans (False) or links (True): relative, with a slash
    and a file extension or a trailing slash."""
    spans = re.findall(r"`([^`\s]+)`|\]\(([^)\s#]+)(?:#[^)\s]*)?\)", text)
    return [
        (a or b, bool(b))
        for a, b in spans
        if "/" in (a or b)
        and not (a or b).startswith(("http", "/", ".venv/", "build/", "site/", "out/", "./out"))
        and re.search(r"(\.[a-z]+|/)$", a or b)
        and "*" not in (a or b)
    ]


def _readme_paths() -> list[str]:
    return [p for p, _ in _named_paths((ROOT / "README.md").read_text(encoding="utf-8"))]


def test_readme_points_only_at_files_in_the_project() -> None:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert "shared/" not in text, "the README cites a file a user of the project does not have"
    paths = _readme_paths()
    assert "docs/model.md" in paths
    missing = [p for p in paths if not (ROOT / p.split(":")[0]).exists()]
    assert not missing, f"README names paths that do not exist: {missing}"


DOCS = sorted((ROOT / "docs").rglob("*.md"))


@pytest.mark.parametrize("page", DOCS, ids=[str(p.relative_to(ROOT)) for p in DOCS])
def test_docs_point_only_at_files_in_the_project(page: Path) -> None:
    # A code span names a file of the checkout (relative to its root); a link, a page or a
    # file relative to the page (mkdocs build --strict checks those too, and their anchors).
    text = page.read_text(encoding="utf-8")
    assert "shared/" not in text, f"{page.name} cites a file a user of the project does not have"
    missing = [
        p
        for p, link in _named_paths(text)
        if not ((page.parent / p) if link else (ROOT / p.split(":")[0])).exists()
    ]
    assert not missing, f"{page.relative_to(ROOT)} names paths that do not exist: {missing}"


def test_the_readme_is_short_and_links_every_guide() -> None:
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 200
    for command in ("make run", "make test", "make lock", "make test-lowest"):
        assert command in text, command
    guides = {f"docs/guides/{p.name}" for p in (ROOT / "docs" / "guides").glob("*.md")}
    assert guides <= set(_readme_paths()), f"guides the README does not link: {guides - set(_readme_paths())}"


def test_every_docs_page_is_in_the_site_navigation() -> None:
    nav = (ROOT / "mkdocs.yml").read_text(encoding="utf-8")
    pages = {str(p.relative_to(ROOT / "docs")) for p in DOCS}
    listed = set(re.findall(r":\s*([\w/.-]+\.md)\s*$", nav, re.M))
    assert pages == listed, (
        f"not in mkdocs.yml's nav: {pages - listed}; in the nav, no file: {listed - pages}"
    )


def test_the_config_and_cli_references_cover_the_package() -> None:
    # The generated references (tools/docs_reference.py) list every command, option and key.
    import importlib.util

    from blockbridge import cli, config, plants_registry

    spec = importlib.util.spec_from_file_location("docs_reference", ROOT / "tools" / "docs_reference.py")
    assert spec and spec.loader
    ref = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ref)
    cli_text = ref.cli_reference()
    for command in ("run", "sweep", "view", "config", "model", "tune", "compare", "fmu export"):
        assert f"### `blockbridge {command}`" in cli_text or f"#### `blockbridge {command}`" in cli_text, (
            command
        )
    for flag in ("--realtime", "--sample", "--engine", "--scheduler", "--param", "--fmi", "--once"):
        assert f"`{flag}`" in cli_text, flag
    config_text = ref.config_reference()
    keys = [*config.PLANT_SCHEMA, *plants_registry.REGISTRY, *config.CONTROLLER_TYPES, *config.BLOCK_TYPES]
    keys += [*config.MPC_KEYS, "duration", "dt", "log_every", "lpf_hz", "noise_std", "quantum"]
    missing = [k for k in keys if f"`{k}`" not in config_text]
    assert not missing, missing
    assert config.default_text().strip() in config_text
    assert ref.on_page_markdown("a\n<!-- generated: cli -->\nb") == f"a\n{cli_text}\nb"
    assert len(cli._parser()._actions) > 1
