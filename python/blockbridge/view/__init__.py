"""blockbridge.view: see it move, a live 3D view, scopes and sliders in the browser (viser).

    viewer = bb.Viewer()                      # prints http://127.0.0.1:<port>
    result = sim.run(20.0, realtime=1.0, view=viewer)
    replayed = sim.run(20.0, replay=result)   # the same log, bit for bit

``blockbridge view [CONFIG.toml]`` does the same for the case study; ``--log``
opens a recorded run with a time slider instead.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..live import tunable_values

if TYPE_CHECKING:
    from .viewer import Viewer

__all__ = ["Viewer", "tunable_values"]


def __getattr__(name: str) -> Any:
    """Viewer on first use: the viewer loads viser and the LQR designs (python-control), which
    ``blockbridge --help`` (it reads ``view.command``'s arguments) does without."""
    if name == "Viewer":
        from .viewer import Viewer

        return Viewer
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
