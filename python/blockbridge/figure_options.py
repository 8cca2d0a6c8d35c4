"""How the command line writes its figures: the format, the resolution and the angles' unit
(``--format``, ``--dpi``, ``--degrees``). Apart from ``blockbridge.outputs``, which saves the
figures, so that parsing the arguments needs no matplotlib."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

FORMATS = ("png", "pdf", "svg")  # what --format takes: matplotlib writes each without a display
DPI = 100  # the figures' resolution unless --dpi says otherwise
DPI_RANGE = (10, 1200)  # what --dpi takes: below, text is unreadable; above, a PNG runs to gigabytes
FIGURE_SUFFIX = ".png"  # the figures' names as the recipes and modules list them


@dataclass(frozen=True)
class FigureOptions:
    """How figures are written: the file format (their names' suffix), the resolution (dots
    per inch: a PNG's pixels, a PDF's or SVG's embedded images), and whether angles are drawn
    in degrees rather than rad (SI, the default)."""

    format: str = "png"
    dpi: int = DPI
    degrees: bool = False

    def __post_init__(self) -> None:
        if self.format not in FORMATS:
            raise ValueError(f"figure format {self.format!r}: expected one of {', '.join(FORMATS)}")
        low, high = DPI_RANGE
        if isinstance(self.dpi, bool) or not isinstance(self.dpi, int) or not low <= self.dpi <= high:
            raise ValueError(f"figure dpi {self.dpi!r}: expected a whole number from {low} to {high}")

    def name(self, name: str) -> str:
        """A figure's file name in this format: ``angle.png`` -> ``angle.svg``."""
        return str(Path(name).with_suffix(f".{self.format}"))

    def names(self, names: Sequence[str]) -> tuple[str, ...]:
        """`names` with each figure's (.png) in this format, the other files' (logs, GIFs) as they are."""
        return tuple(self.name(n) if Path(n).suffix == FIGURE_SUFFIX else n for n in names)


def every_format(names: Sequence[str]) -> tuple[str, ...]:
    """Each figure of `names` in every format (what a folder may hold from an earlier run)."""
    return tuple(dict.fromkeys(n for f in FORMATS for n in FigureOptions(format=f).names(names)))
