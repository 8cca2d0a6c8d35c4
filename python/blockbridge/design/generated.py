"""What every design result shares to become C: ``codegen(dir, name)``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..codegen import generate


class GeneratesC:
    """A design result whose controller becomes a C module (``blockbridge.codegen``).

    ``controller(**options)`` is what is generated: the design's ``block(**options)``; a
    design of several blocks (the cascade) returns their wired composition instead."""

    def controller(self, **options: Any) -> Any:
        """The controller block the module is generated from (``block(**options)``)."""
        return self.block(**options)  # type: ignore[attr-defined]

    def codegen(
        self,
        out_dir: str | Path,
        name: str,
        precision: str = "double",
        *,
        dt: float | None = None,
        **options: Any,
    ) -> Path:
        """The C module of this design's controller, written into ``out_dir`` by
        ``blockbridge.codegen.generate``; options pass to the design's block(s), dt is the
        period of blocks without a sample time of their own."""
        return generate(self.controller(**options), out_dir, name, precision, dt=dt)
