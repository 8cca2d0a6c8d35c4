#!/usr/bin/env python3
"""Writes the docs' diagram pictures: docs/diagrams/case_study.dot and its SVG.

The DOT is ``sim.diagram().dot`` of the case study's default config, byte for
byte (tests/python/test_diagram.py checks that the committed file is current);
the SVG is Graphviz's drawing of it. Run after changing the case study's
diagram or the picture's style:

    .venv/bin/python tools/render_diagrams.py
"""

from __future__ import annotations

from pathlib import Path

from blockbridge import case_study, config

OUT = Path(__file__).resolve().parents[1] / "docs" / "diagrams"


def main() -> None:
    sim, _ = case_study.build(config.load())
    picture = sim.diagram()
    OUT.mkdir(parents=True, exist_ok=True)
    for suffix in (".dot", ".svg"):
        print(picture.save(OUT / f"case_study{suffix}"))


if __name__ == "__main__":
    main()
