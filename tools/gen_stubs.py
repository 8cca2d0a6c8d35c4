#!/usr/bin/env python3
"""python/blockbridge/_core.pyi, generated from the installed extension's bindings.

pybind11-stubgen reads every binding's signature (argument names, defaults and
types) and docstring from blockbridge._core, so the stub says what the bindings
say. Three things the bindings cannot say are added here:

* the exceptions: pybind11-stubgen imports them from ``blockbridge`` (their
  ``__module__``); the stub declares them, with the bases the runtime classes
  have, and tools/core_stub_overlay.pyi gives the attributes a raise sets;
* ``Ports``, a C-API dict subclass, and any other class written in
  tools/core_stub_overlay.pyi, which replaces the generated class of its name
  (its bases must be the runtime class's);
* the TypedDicts of the plants' keyword sets (``PlantOptions``,
  ``RotaryPendulumOptions``), built from the keyword-only arguments of the
  constructors' own signatures, so they follow the bindings too.

The result goes through ruff (format, then the import order).

    gen_stubs.py           writes python/blockbridge/_core.pyi (make stubs)
    gen_stubs.py --check   fails, with the difference, when the file is not what
                           the installed bindings generate (make lint)
"""

from __future__ import annotations

import ast
import difflib
import importlib
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
STUB = ROOT / "python" / "blockbridge" / "_core.pyi"
# Where ruff takes the stub to be: its settings are pyproject.toml's for that path.
RUFF_PATH = ROOT / "python" / "blockbridge" / "_core.pyi"
OVERLAY = ROOT / "tools" / "core_stub_overlay.pyi"
MODULE = "blockbridge._core"
# TypedDict name -> the class whose constructor's keyword-only arguments it lists.
KEYWORD_SETS = {
    "PlantOptions": ("CartPole", "The keywords every cart-pole plant takes; defaults: help(bb.CartPole)."),
    "RotaryPendulumOptions": (
        "RotaryPendulum",
        "bb.RotaryPendulum's keywords; defaults and units: help(bb.RotaryPendulum).",
    ),
}


def _stubgen() -> str:
    """pybind11-stubgen's stub of MODULE; any signature it cannot parse is an error."""
    with tempfile.TemporaryDirectory() as out:
        subprocess.run(
            [sys.executable, "-m", "pybind11_stubgen", MODULE, "--exit-code", "-o", out],
            check=True,
            cwd=out,
        )
        return (Path(out) / (MODULE.replace(".", "/") + ".pyi")).read_text()


def _base_names(node: ast.ClassDef) -> list[str]:
    names = []
    for base in node.bases:
        while isinstance(base, ast.Subscript):  # dict[str, ...] -> dict
            base = base.value
        names.append(ast.unparse(base).rsplit(".", 1)[-1])
    return names


def _runtime_bases(cls: type) -> list[str]:
    return [base.__name__ for base in cls.__bases__]


def _exception(name: str, cls: type) -> str:
    return f"class {name}({', '.join(_runtime_bases(cls))}): ..."


def _keyword_set(name: str, ctor: ast.FunctionDef, doc: str) -> str:
    lines = [f"class {name}(typing.TypedDict, total=False):", f'    """{doc}"""']
    for arg in ctor.args.kwonlyargs:
        if arg.annotation is None:
            raise SystemExit(f"gen_stubs: {ctor.name}'s keyword {arg.arg} has no type in its binding")
        lines.append(f"    {arg.arg}: {ast.unparse(arg.annotation)}")
    return "\n".join(lines)


def _find_init(cls: ast.ClassDef) -> ast.FunctionDef:
    for node in cls.body:
        if isinstance(node, ast.FunctionDef) and node.name == "__init__":
            return node
    raise SystemExit(f"gen_stubs: the stub of {cls.name} has no __init__")


def _ruff(text: str) -> str:
    """The stub as ruff formats it and sorts its imports (pyproject.toml's settings)."""

    def ruff(*args: str, stdin: str) -> str:
        command = [sys.executable, "-m", "ruff", *args, "--stdin-filename", str(RUFF_PATH), "-"]
        done = subprocess.run(command, input=stdin, capture_output=True, text=True, check=True, cwd=ROOT)
        return done.stdout

    text = ruff("check", "--fix-only", "--select", "I,F401", "--quiet", stdin=ruff("format", stdin=text))
    return ruff("format", stdin=text)


def generate() -> str:
    """The stub MODULE's bindings give, with the additions the module docstring lists."""
    core = importlib.import_module(MODULE)
    source = _stubgen()
    tree = ast.parse(source)
    overlay_source = OVERLAY.read_text()
    overlay = {node.name: node for node in ast.parse(overlay_source).body if isinstance(node, ast.ClassDef)}
    for name, written in overlay.items():
        runtime = getattr(core, name, None)
        if not isinstance(runtime, type):
            raise SystemExit(f"gen_stubs: {OVERLAY.name} declares {name}, which {MODULE} does not have")
        if _base_names(written) != _runtime_bases(runtime):
            raise SystemExit(
                f"gen_stubs: {OVERLAY.name}'s {name} has bases {_base_names(written)}, "
                f"the runtime class {_runtime_bases(runtime)}"
            )

    imports: list[str] = ["import typing"] + [
        ast.get_source_segment(overlay_source, node) or ""
        for node in ast.parse(overlay_source).body
        if isinstance(node, (ast.Import, ast.ImportFrom)) and getattr(node, "module", None) != "__future__"
    ]
    body: list[str] = []
    docstring = ""
    classes: dict[str, ast.ClassDef] = {}
    for node in tree.body:
        segment = ast.get_source_segment(source, node) or ""
        if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant) and not docstring and not body:
            docstring = segment
        elif isinstance(node, ast.ImportFrom) and node.module == "blockbridge":
            # The exceptions (their __module__ is blockbridge): declared here instead.
            for alias in node.names:
                declared = overlay.get(alias.name)
                body.append(
                    ast.get_source_segment(overlay_source, declared) or ""
                    if declared
                    else _exception(alias.name, getattr(core, alias.name))
                )
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            imports.append(segment)
        elif isinstance(node, ast.ClassDef):
            classes[node.name] = node
            replaced = overlay.get(node.name)
            body.append(ast.get_source_segment(overlay_source, replaced) or "" if replaced else segment)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name) and node.value is not None:
            value = getattr(core, node.target.id, None)
            if isinstance(value, tuple) and all(isinstance(v, str) for v in value):
                # pybind11-stubgen prints a 1-tuple without its comma; the type says enough.
                body.append(f"{node.target.id}: tuple[str, ...]")
            else:
                body.append(segment)
        else:
            body.append(segment)
    for name, (plant, doc) in KEYWORD_SETS.items():
        if plant not in classes:
            raise SystemExit(f"gen_stubs: {MODULE} has no {plant} for {name}")
        body.append(_keyword_set(name, _find_init(classes[plant]), doc))

    head = "\n".join(["from __future__ import annotations", *imports])
    generated = "\n".join(
        [
            docstring,
            "# Generated by tools/gen_stubs.py (make stubs) from the bindings: do not edit.",
            head,
            *body,
        ]
    )
    return _ruff(generated + "\n")


def main(argv: list[str]) -> int:
    text = generate()
    if argv[1:] == ["--check"]:
        current = STUB.read_text()
        if current == text:
            return 0
        sys.stdout.writelines(
            difflib.unified_diff(
                current.splitlines(keepends=True),
                text.splitlines(keepends=True),
                f"{STUB.relative_to(ROOT)} (committed)",
                "generated from the installed bindings",
            )
        )
        print(f"{STUB.relative_to(ROOT)} is not what the bindings generate: run make stubs", file=sys.stderr)
        return 1
    if argv[1:]:
        raise SystemExit(__doc__)
    if STUB.read_text() != text:  # an unchanged stub keeps its time stamp (make install's input)
        STUB.write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
