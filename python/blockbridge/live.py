"""Runs with a live link: a viewer watching and changing them, or a replay of its changes.

The engine's ``LiveLink`` (C++) publishes the watched signals every few steps
and applies changes at step boundaries; this module makes one for a run, and
turns what it applied into the result's metadata:

- ``metadata["tunables"]``: every tunable parameter's value at the start of
  the run, ``"block.key" -> value``;
- ``metadata["changes"]``: each change, ``{"step", "t", "kind", "block",
  "key", "value", "direction"}``, where ``step``/``t`` is the first step it
  held in.

Reset on the page starts the run over from the tunables it started with:
the page's changes are undone (``Viewer.restore_designed``).

``sim.run(T, replay=result)`` sets the tunables and applies the changes at
their steps again: the same log, bit for bit.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, Protocol, runtime_checkable

from . import _core, _presentation
from .errors import ParameterError
from .result import Result


class Simulation(Protocol):
    """What a live run reads of its simulation (``bb.Simulation`` is one; this module sits
    below it): its blocks and its step."""

    @property
    def blocks(self) -> list[Any]: ...

    @property
    def dt(self) -> float: ...


RESET_REASON = "reset from the viewer"


@runtime_checkable
class LiveViewer(Protocol):
    """What a run asks of its viewer (``bb.Viewer`` is one): the signals to publish, how often,
    and the run to attach to and detach from. The core knows a viewer by this shape only
    (``sim`` is the ``bb.Simulation`` of the run)."""

    def sources(self, sim: Any) -> list[tuple[Any, str]]: ...

    def publish_every(self, dt: float) -> int: ...

    def attach(
        self, sim: Any, link: _core.LiveLink, names: list[str], designed: Mapping[str, float]
    ) -> None: ...

    def detach(self) -> None: ...

    def restore_designed(self) -> None: ...

    def close(self) -> None: ...


def viewer_for(view: object) -> tuple[LiveViewer | None, bool]:
    """(the viewer of a run, whether the run made it and so closes it).

    view: False/None (no viewer), True (a new ``bb.Viewer``, from the presentation layer) or
    a viewer."""
    if view is False or view is None:
        return None, False
    if view is True:
        viewer: LiveViewer = _presentation.load("blockbridge.view").Viewer()
        return viewer, True
    if not isinstance(view, LiveViewer):
        raise ParameterError(f"run: view = {view!r} is invalid: expected True, False or a bb.Viewer")
    return view, False


def tunable_values(sim: Simulation) -> dict[str, float]:
    """``"block.key" -> value`` of every tunable parameter of the simulation's native blocks."""
    values: dict[str, float] = {}
    for block in sim.blocks:
        if isinstance(block, _core.NativeBlock):
            for key in block.tunable_parameters:
                values[f"{block.name}.{key}"] = block.tunable_value(key)
    return values


def run_live(
    sim: Simulation,
    engine: _core.Engine,
    seconds: float,
    realtime: float,
    progress: bool,
    viewer: LiveViewer | None,
    replay: Result | Mapping[str, Any] | None,
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Runs `engine` with a live link; (the engine's run info, the metadata to add)."""
    sources = viewer.sources(sim) if viewer is not None else []
    every = viewer.publish_every(sim.dt) if viewer is not None else 1 << 30
    link = _core.LiveLink(engine, sources, every)
    link.realtime = realtime
    if replay is not None:
        _prepare_replay(sim, link, replay)
    designed = tunable_values(sim)  # what Reset goes back to: the page's changes are undone
    while True:
        start = tunable_values(sim)
        if viewer is not None:
            viewer.attach(sim, link, [name for _, name in sources], designed)
        try:
            info = engine.run(seconds, 0.0, progress, live=link)
        finally:
            if viewer is not None:
                viewer.detach()
        if info["reason"] != RESET_REASON:
            break
        if viewer is not None:
            viewer.restore_designed()
    extra = {"tunables": start, "changes": [_change_dict(c, sim.dt) for c in link.applied()]}
    errors = link.take_errors()
    if errors:
        extra["refused_changes"] = errors
    return info, extra


def _change_dict(change: tuple[Any, ...], dt: float) -> dict[str, Any]:
    step, kind, block, key, value, direction = change
    return {
        "step": int(step),
        "t": step * dt,
        "kind": kind,
        "block": block.name,
        "key": key,
        "value": float(value),
        "direction": [float(d) for d in direction],
    }


def _prepare_replay(sim: Simulation, link: _core.LiveLink, replay: Result | Mapping[str, Any]) -> None:
    metadata: Mapping[str, Any] = replay.metadata if isinstance(replay, Result) else replay
    if "changes" not in metadata or "tunables" not in metadata:
        raise ParameterError(
            "run: replay= takes a result of a run with a viewer (or its metadata), with 'tunables' and "
            f"'changes'; got keys {sorted(metadata)}"
        )
    blocks = {b.name: b for b in sim.blocks if isinstance(b, _core.NativeBlock)}

    def block_named(name: str, where: str) -> _core.NativeBlock:
        if name not in blocks:
            raise ParameterError(f"run: replay {where} names block {name!r}, which is not in this simulation")
        return blocks[name]

    for qualified, value in metadata["tunables"].items():
        name, _, key = str(qualified).partition(".")
        block_named(name, f"tunable {qualified!r}").tune(key, float(value))
    link.schedule(
        [
            (
                int(c["step"]),
                str(c["kind"]),
                block_named(str(c["block"]), f"change at step {c['step']}"),
                str(c["key"]),
                float(c["value"]),
                _direction(c.get("direction", (1.0, 0.0, 0.0))),
            )
            for c in metadata["changes"]
        ]
    )


def _direction(value: Any) -> tuple[float, float, float]:
    x, y, z = (float(d) for d in value)
    return (x, y, z)
