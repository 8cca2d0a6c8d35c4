"""Every Python code block in docs/ (and the README) runs: no example in the documentation can rot.

A page's ```python blocks run in order, in one namespace (a later block may use what an
earlier one made), in a scratch folder. The line before a block may say
``<!-- docs-test: skip (REASON) -->`` (the block is not run; the reason is required) or
``<!-- docs-test: write NAME -->`` (the block, of any language, is written to NAME in the
scratch folder first, for a later block to read).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import pytest

from conftest import ROOT

DOCS = ROOT / "docs"
FENCE = re.compile(
    r"^(?P<indent> *)```(?P<lang>[\w+-]*)[^\n]*\n(?P<body>.*?)^(?P=indent)```[ \t]*$", re.M | re.S
)
DIRECTIVE = re.compile(r"<!-- docs-test: (?P<verb>skip|write)\s*(?P<arg>.*?)\s*-->\s*\Z")
MAX_SKIPPED = 4  # blocks that need a long run, a browser or a file no test can make: keep these few


@dataclass(frozen=True)
class Block:
    page: Path
    line: int
    lang: str
    code: str
    skip: str | None = None  # the reason
    write: str | None = None  # the file name


def blocks(page: Path) -> list[Block]:
    text = page.read_text(encoding="utf-8")
    out = []
    for m in FENCE.finditer(text):
        before = text[: m.start()].rstrip("\n").rsplit("\n", 1)[-1].strip()
        d = DIRECTIVE.search(before)
        indent = len(m.group("indent"))
        code = "\n".join(line[indent:] for line in m.group("body").splitlines())
        skip = write = None
        if d and d.group("verb") == "skip":
            skip = d.group("arg").strip("() ")
            if not skip:
                raise AssertionError(
                    f"{page}: a docs-test skip without a reason, line {text.count(chr(10), 0, m.start()) + 1}"
                )
        elif d:
            write = d.group("arg")
        out.append(Block(page, text.count("\n", 0, m.start()) + 1, m.group("lang"), code + "\n", skip, write))
    return out


PAGES = [ROOT / "README.md", *sorted(DOCS.rglob("*.md"))]
RUNNABLE = [p for p in PAGES if any(b.lang == "python" or b.write for b in blocks(p))]


def test_the_docs_have_examples_and_few_skipped() -> None:
    every = [b for p in PAGES for b in blocks(p) if b.lang == "python"]
    assert len(every) >= 15, f"only {len(every)} python blocks found in docs/: is the extractor broken?"
    skipped = [f"{b.page.relative_to(ROOT)}:{b.line} ({b.skip})" for b in every if b.skip]
    assert len(skipped) <= MAX_SKIPPED, f"too many docs examples skipped: {skipped}"


def test_the_extractor_reads_directives(tmp_path: Path) -> None:
    page = tmp_path / "p.md"
    page.write_text(
        "text\n\n```python\nx = 1\n```\n\n<!-- docs-test: skip (needs a browser) -->\n```python\n"
        "open_browser()\n```\n\n<!-- docs-test: write a.toml -->\n```toml\n[run]\n```\n"
    )
    found = blocks(page)
    assert [(b.lang, b.skip, b.write) for b in found] == [
        ("python", None, None),
        ("python", "needs a browser", None),
        ("toml", None, "a.toml"),
    ]
    page.write_text("<!-- docs-test: skip -->\n```python\nx\n```\n")
    with pytest.raises(AssertionError, match="without a reason"):
        blocks(page)


@pytest.mark.parametrize("page", RUNNABLE, ids=[str(p.relative_to(ROOT)) for p in RUNNABLE])
def test_docs_page_examples_run(page: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import matplotlib

    matplotlib.use("Agg")
    monkeypatch.chdir(tmp_path)
    namespace: dict[str, object] = {"__name__": f"docs_{page.stem}"}
    for block in blocks(page):
        if block.write:
            (tmp_path / block.write).write_text(block.code, encoding="utf-8")
        elif block.lang == "python" and not block.skip:
            code = compile(block.code, f"{page.relative_to(ROOT)}:{block.line}", "exec")
            exec(code, namespace)
