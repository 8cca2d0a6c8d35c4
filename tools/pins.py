#!/usr/bin/env python3
"""The project's pinned tools and requirement ranges, read from pyproject.toml.

pyproject.toml is the one place the versions are written: ``[build-system].requires``
pins the build tools (scikit-build-core, pybind11, cmake, ninja, fmpy for the FMI
headers) and ``[dependency-groups]`` pins the installer and the lint and test tools.
The Makefile, tools/ensure_python_packages.sh, tools/make_lock.sh and
tools/make_lowest_venv.sh all ask this script rather than repeat a version.

    pins.py tools              every pinned tool, one requirement a line
    pins.py group NAME         one dependency group's pins (build: the build requirements)
    pins.py missing            the pinned tools not installed at their pinned version
    pins.py ranges EXTRAS      the package's runtime requirements (with those extras)
    pins.py check-lock LOCK    fails when LOCK disagrees with a pin or lacks a requirement

EXTRAS is a comma-separated list of extras (``test,jit,gym``). Only the standard
library is used (pip's vendored tomli stands in for tomllib on Python 3.10).
"""

from __future__ import annotations

import re
import sys
from importlib import metadata
from pathlib import Path

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    from pip._vendor import tomli as tomllib  # type: ignore[no-redef]

PYPROJECT = Path(__file__).resolve().parent.parent / "pyproject.toml"
_NAME = re.compile(r"^\s*([A-Za-z0-9][A-Za-z0-9._-]*)")


def _project() -> dict:
    with PYPROJECT.open("rb") as f:
        return tomllib.load(f)


def canonical(name: str) -> str:
    """A distribution name as pip compares it (PEP 503)."""
    return re.sub(r"[-_.]+", "-", name).lower()


def _split(requirement: str) -> tuple[str, str, str]:
    """(name, version specifier, environment marker) of a simple requirement."""
    body, _, marker = requirement.partition(";")
    match = _NAME.match(body)
    if match is None:
        raise SystemExit(f"pins.py: cannot read the requirement {requirement!r} in {PYPROJECT}")
    name = match.group(1)
    spec = body[match.end() :].strip()
    if spec.startswith("["):  # extras of a dependency, e.g. dask[distributed]
        spec = spec[spec.index("]") + 1 :].strip()
    return name, spec, marker.strip()


def _group(groups: dict, name: str) -> list[str]:
    out: list[str] = []
    for item in groups[name]:
        out += _group(groups, item["include-group"]) if isinstance(item, dict) else [item]
    return out


def group(name: str) -> list[str]:
    """The pins of one dependency group (``build``: the build requirements)."""
    project = _project()
    if name == "build":
        return list(project["build-system"]["requires"])
    groups = project.get("dependency-groups", {})
    if name not in groups:
        raise SystemExit(f"pins.py: no dependency group {name!r} in {PYPROJECT} (has: {', '.join(groups)})")
    return _group(groups, name)


def tools() -> list[str]:
    """Every pinned tool: the build requirements, then each dependency group."""
    pinned = group("build")
    for name in _project().get("dependency-groups", {}):
        pinned += [r for r in group(name) if r not in pinned]
    for requirement in pinned:
        name, spec, _ = _split(requirement)
        if not spec.startswith("=="):
            raise SystemExit(f"pins.py: tool {name!r} is not pinned exactly ({requirement!r}) in {PYPROJECT}")
    return pinned


def missing() -> list[str]:
    """The pinned tools whose installed version is absent or another."""
    out = []
    for requirement in tools():
        name, spec, _ = _split(requirement)
        try:
            installed = metadata.version(name)
        except metadata.PackageNotFoundError:
            installed = None
        if installed != spec[2:].strip():
            out.append(requirement)
    return out


def ranges(extras: str) -> list[str]:
    """The runtime requirements, with those of the named extras (each once)."""
    project = _project()["project"]
    out = list(project["dependencies"])
    optional = project["optional-dependencies"]
    for extra in filter(None, extras.split(",")):
        if extra not in optional:
            raise SystemExit(f"pins.py: no extra {extra!r} in {PYPROJECT} (has: {', '.join(optional)})")
        named = {canonical(_split(r)[0]) for r in out}
        out += [r for r in optional[extra] if canonical(_split(r)[0]) not in named]
    return out


def read_lock(lock: Path) -> dict[str, str]:
    """{canonical name: version} of a ``name==version`` lock file."""
    pinned = {}
    for line in lock.read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            name, _, version = line.partition("==")
            pinned[canonical(name)] = version.split(";")[0].strip()
    return pinned


def check_lock(lock: Path, extras: str = "") -> list[str]:
    """What is wrong with LOCK: a tool at another version, a requirement it lacks."""
    locked = read_lock(lock)
    problems = []
    for requirement in tools():
        name, spec, _ = _split(requirement)
        version = locked.get(canonical(name))
        if version != spec[2:].strip():
            problems.append(f"{name}: pyproject.toml pins {spec}, {lock.name} has {version or 'nothing'}")
    for requirement in ranges(extras):
        name, _, marker = _split(requirement)
        if canonical(name) not in locked and not marker:
            problems.append(f"{name}: required by pyproject.toml, missing from {lock.name} (run make lock)")
    return problems


def _print_lines(lines: list[str]) -> None:
    for line in lines:  # nothing at all for an empty list: `mapfile` then reads no element
        print(line)


def main(argv: list[str]) -> int:
    verb, *args = argv or ["help"]
    if verb == "tools":
        _print_lines(tools())
    elif verb == "group":
        _print_lines(group(*args))
    elif verb == "missing":
        _print_lines(missing())
    elif verb == "ranges":
        _print_lines(ranges(*args))
    elif verb == "check-lock":
        problems = check_lock(Path(args[0]), *args[1:])
        for problem in problems:
            print(f"pins.py: {problem}", file=sys.stderr)
        return 1 if problems else 0
    else:
        print(__doc__)
        return 0 if verb == "help" else 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
