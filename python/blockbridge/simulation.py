"""Simulation: a diagram of blocks around a plant, and the runs of it."""

from __future__ import annotations

import os
import weakref
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import _core, _pacing_range
from ._core import DiagramError, ParameterError, SimulationBusyError
from .block import Block
from .block_ports import input_names, output_names, probe_names
from .diagram import DiagramGraph, diagram_of
from .live import LiveViewer, run_live, viewer_for
from .result import Result

AnyBlock = Block | _core.NativeBlock
LogSpec = _core.PortRef | str

# block -> the Simulation it belongs to (a block's state belongs to one diagram)
_owners: weakref.WeakKeyDictionary[Any, weakref.ref[Simulation]] = weakref.WeakKeyDictionary()


class Simulation:
    """Blocks wired to a plant, run in lockstep by the C++ engine.

    Args:
        plant: the plant: a C++ plant (``bb.CartPole``, ...) or any block,
            a Python ``bb.Block`` too. Logged by default: each of its outputs
            under its own name, and for each input ``<in>`` the probe
            ``<in>_applied`` (what the plant applied, after its limits) as
            ``<in>`` (the cart-pole's ``force``).
        dt: base step in seconds; defaults to the plant's ``dt``.
        flush_denormals: flush subnormal floats to zero during runs (keeps
            the step cost flat as a balanced state decays).
    """

    def __init__(
        self, plant: AnyBlock | None = None, *, dt: float | None = None, flush_denormals: bool = True
    ) -> None:
        if dt is None:
            if plant is None or not hasattr(plant, "dt"):
                raise ParameterError("Simulation: give dt= (seconds) or a plant that has one")
            dt = float(plant.dt)
        if not dt > 0.0:
            raise ParameterError(f"Simulation: dt = {dt!r} is invalid: expected seconds > 0")
        self.dt = float(dt)
        self.plant = plant
        self._flush = flush_denormals
        self._diagram = _core.Diagram()
        self._engine_blocks: dict[int, _core.NativeBlock] = {}  # id(user block) -> engine block
        self._members: dict[int, AnyBlock] = {}
        self._extra_logs: list[tuple[LogSpec, str | None]] = []
        # The last run's engine and how it logged, for run(resume=True); None
        # once the diagram or its log changes (the engine is then stale).
        self._last_run: _LastRun | None = None
        if plant is not None:
            self.add(plant)

    # -- building --------------------------------------------------------
    def add(self, block: AnyBlock | Any) -> Any:
        """Adds a Python or native block, or a design result's block (anything with a
        ``.block()``: ``sim.add(design.lqr())``); returns the block added (for chaining port
        lookups)."""
        block = as_block("Simulation.add", block)
        if isinstance(block, Block) and not hasattr(block, "_inputs"):
            raise TypeError(f"{type(block).__name__} did not call super().__init__(inputs=..., outputs=...)")
        if isinstance(block, Block) and getattr(block, "_vectorized", False):
            raise DiagramError(
                f"block {block.name!r} is vectorized (called once for N copies): add it to a bb.Batch "
                "with batch.close_loop(block), not to a Simulation"
            )
        if id(block) in self._members:
            raise DiagramError(f"block {block.name!r} is already in this simulation")
        owner = _owners.get(block)
        if owner is not None and owner() is not None and owner() is not self:
            raise DiagramError(
                f"block {block.name!r} already belongs to another Simulation; make a new block"
            )
        if isinstance(block, Block) and not block._explicit_name:
            block._name = self._unique_name(block.name)
        engine_block = block._engine_block() if isinstance(block, Block) else block
        self._diagram.add(engine_block)
        self._last_run = None
        self._members[id(block)] = block
        self._engine_blocks[id(block)] = engine_block
        _owners[block] = weakref.ref(self)
        return block

    def connect(self, src: _core.PortRef, dst: _core.PortRef) -> None:
        """Wires an output port to an input port (``plant.output("phi")`` ...)."""
        if not (isinstance(src, _core.PortRef) and src.is_output):
            raise DiagramError(f"connect: the source must be an output port (block.output(...)), got {src!r}")
        if not (isinstance(dst, _core.PortRef) and not dst.is_output):
            raise DiagramError(f"connect: the destination must be an input (block.input(...)), not {dst!r}")
        self._diagram.connect(self._engine_block(src), src.port, self._engine_block(dst), dst.port)
        self._last_run = None

    def close_loop(
        self,
        controller: AnyBlock | Any,
        *,
        force: str | None = None,
        inputs: Mapping[str, str] | None = None,
    ) -> Any:
        """The common closed loop in one call, for any plant; adds the controller if needed.

        The controller is a block or a design result (anything with a ``.block()``:
        ``close_loop(design.dlqr(dt=0.01))`` closes the loop with its block); returns the block.

        - every controller input is fed from the plant output of the same name;
        - every plant input is fed from the controller output named for it in
          ``inputs`` (plant input -> controller output), else from the
          controller output of the same name, else, when the plant has one
          input and the controller one output, from that output whatever its
          name (a PID's ``u`` drives a cart-pole's ``force``);
        - ``force``: the controller output that feeds the plant's single
          input (kept from when every plant was a cart-pole).

        Raises DiagramError, before wiring anything, naming the controller
        inputs that are not plant outputs or the plant inputs no controller
        output feeds, with the ports there are.
        """
        if self.plant is None:
            raise DiagramError("close_loop needs a Simulation made with a plant")
        controller = as_block("close_loop", controller)
        plant = self.plant
        wanted = plant_feeds(plant, controller, force=force, inputs=inputs)
        plant_outputs = output_names(plant)
        missing = [name for name in input_names(controller) if name not in plant_outputs]
        if missing:
            raise DiagramError(
                f"close_loop: controller {controller.name!r} inputs {missing} are not outputs of plant "
                f"{plant.name!r} ({plant_outputs}); connect them yourself"
            )
        if id(controller) not in self._members:
            self.add(controller)
        for name in input_names(controller):
            self.connect(plant.output(name), controller.input(name))
        for plant_input, controller_output in wanted.items():
            self.connect(controller.output(controller_output), plant.input(plant_input))
        return controller

    def log(self, signal: LogSpec, name: str | None = None) -> None:
        """Logs one more output port (a PortRef, or "block.port" / a plant output name)."""
        self._extra_logs.append((signal, name))
        self._last_run = None

    @property
    def blocks(self) -> list[AnyBlock]:
        return list(self._members.values())

    def execution_order(self) -> list[str]:
        """Block names in the order their outputs run (direct-feedthrough order)."""
        return self._diagram.execution_order()

    def diagram(self) -> DiagramGraph:
        """The diagram as a picture (after Drake's ``GetGraphvizString``): Graphviz DOT.

        Every block with its ports (widths; ``▸`` marks an input with direct
        feedthrough), its sample time and what it is written in (C++, Python,
        numba-compiled, FMU: one colour each), the plant with a thick border,
        and every wire between ports. ``.dot`` is the source (the same diagram
        gives the same bytes); ``.svg()``, ``.png()`` and ``.save("d.svg")``
        render it with Graphviz's ``dot`` program, and Jupyter shows it.
        """
        return diagram_of(self._members.values(), self._engine_blocks, self._diagram, self.plant, self.dt)

    # -- running ---------------------------------------------------------
    def run(
        self,
        duration: float,
        *,
        log: Sequence[LogSpec] | None = None,
        realtime: float | None = None,
        progress: bool = False,
        log_every: int = 1,
        stream_to: str | os.PathLike[str] | None = None,
        view: bool | LiveViewer = False,
        replay: Result | Mapping[str, Any] | None = None,
        resume: bool = False,
    ) -> Result:
        """Runs ``round(duration/dt) + 1`` major steps (t = 0 and t = duration).

        The plant advances ``round(duration/dt)`` times: after the run its
        state (``plant.state()``) is the log's last row, at t = duration (or
        at the step a stop condition ended the run in).

        Args:
            duration: simulated seconds.
            log: the signals to log, replacing the default set (plant outputs,
                the applied force, and whatever ``log()`` added).
            realtime: pace the loop to the wall clock at this factor (1.0 =
                real time); ``result.metadata`` counts the ``overruns``
                (steps that ended after their deadline) and holds
                ``"pacing"``, the loop's own clock: ``achieved_factor``
                (simulated over wall seconds from the first paced step to the
                last, the run's set-up and teardown aside) and how late steps
                woke for their slot (``wake_lateness_p50``, ``_p99`` to 10 us,
                ``worst_wake_lateness``; seconds). None (default): as fast as
                possible. A factor lies within ``bb.REALTIME_MIN`` (1e-3) and
                ``bb.REALTIME_MAX`` (1e3); Ctrl-C ends a run within 20 ms of
                its pacing wait however slow the factor.
            progress: draw a progress bar on stderr once a run takes > 1 s.
            log_every: log every n-th step only (decimation): the rows are
                steps 0, n, 2n, ... exactly as in the full log.
            stream_to: write the log to this file (``.csv`` or ``.npy``) in
                chunks during the run instead of keeping it in memory, for
                runs longer than memory; the 4 GiB limit is then on memory
                only. The result reads it back: a ``.npy`` is memory-mapped
                (nothing is loaded until used), a ``.csv`` is read into memory.
            view: show the run live in the browser (``bb.Viewer``; True: a
                viewer for this run, closed when it ends). Its slider and
                button changes land at step boundaries and are recorded in
                ``result.metadata["changes"]`` (with ``"tunables"``, the
                parameters at the start); reset restarts the run and the
                result is the last one. Without changes the log is
                bit-identical to a run without the viewer.
            replay: a result of a run with a viewer (or its metadata): sets
                its starting tunables and applies its changes at their steps,
                reproducing its log exactly.
            resume: continue the last run of this simulation from its last
                row instead of starting again at t = 0: the rows are
                t_end + dt ... t_end + duration, so that ``run(1.0)`` then
                ``run(1.0, resume=True)`` log exactly the rows of one
                ``run(2.0)``, bit for bit. No block is reset or initialized
                again: each gets ``resume`` instead (its ``terminate`` ran when
                the last run ended and runs again at the end of this one; an
                FMU block or an external controller refuses). The last run must
                have completed, the diagram and its log be unchanged since,
                and ``log_every`` be the last run's; not with ``log``,
                ``stream_to``, ``realtime``, ``view`` or ``replay``.

        A Python callback that raises ends the run: every initialized block's
        ``terminate`` runs, and the original exception reaches you with a note
        naming the block, callback and time, and ``partial_result`` holding
        the log up to the last completed step. Ctrl-C does the same with
        KeyboardInterrupt.

        A simulation does one run at a time: called again from inside one of
        its callbacks, or from another thread while it runs, ``run`` raises
        ``bb.SimulationBusyError`` (without ``partial_result``: nothing ran)
        and the running run goes on undisturbed.
        """
        seconds = _number("duration", duration, "simulated seconds >= 0")
        factor = _realtime(realtime)
        every = _log_every(log_every)
        stream = None if stream_to is None else Path(stream_to)
        if resume:
            given = {"log": log, "stream_to": stream_to, "realtime": realtime, "view": view or None}
            refused = [key for key, value in {**given, "replay": replay}.items() if value is not None]
            engine = self._resumable_engine(every, refused)
        else:
            self._last_run = None  # this run moves the plant on: the last one can no longer be continued
            engine = self._make_engine(log, every)
        if stream is not None:
            engine.stream_to(str(stream))
        engine.check_log(engine.steps_for(seconds))  # a log that cannot fit is refused before anything runs
        live_metadata: dict[str, Any] = {}
        viewer, owns_viewer = viewer_for(view)
        try:
            if viewer is not None or replay is not None:
                info, live_metadata = run_live(self, engine, seconds, factor, progress, viewer, replay)
            else:
                info = engine.run(seconds, factor, progress, resume=bool(resume))
        except BaseException as err:
            info = engine.last_result()
            if isinstance(err, SimulationBusyError) and info["kind"] != "error":
                raise  # this run was refused before it started: nothing ran, there is no partial result
            if isinstance(err, KeyboardInterrupt):
                info["kind"] = "interrupted"  # raised in a callback or between steps alike
            err.partial_result = self._result(engine, info, every, stream)  # type: ignore[attr-defined]
            raise
        finally:
            if owns_viewer and viewer is not None:
                viewer.close()
        result = self._result(engine, info, every, stream)
        result.metadata.update(live_metadata)
        # A streamed log's file holds one run: a resumed run would truncate it.
        self._last_run = None if stream is not None else _LastRun(engine, every)
        return result

    # -- internals -------------------------------------------------------
    def _resumable_engine(self, every: int, refused: list[str]) -> _core.Engine:
        """The last run's engine, for run(resume=True); a ParameterError saying why there is none."""
        if refused:
            raise ParameterError(
                f"run(resume=True): {', '.join(refused)} cannot be given with resume (a resumed run goes on "
                "as the last one ran, unpaced and without a viewer, logging what it logged)"
            )
        last = self._last_run
        if last is None:
            raise ParameterError(
                "run(resume=True) continues the last run of this simulation, and there is none to continue "
                "(none ran, it streamed its log to a file, or a block, wire or log channel was added since)"
            )
        if not last.engine.can_resume:
            info = last.engine.last_result()
            raise ParameterError(
                f"run(resume=True): the last run did not complete (stop: {info['kind']!r} at "
                f"t = {info['t_end']:.6g} s): there is no step to continue from; run without resume"
            )
        if every != last.every:
            raise ParameterError(
                f"run(resume=True): log_every = {every} differs from the last run's {last.every}: a resumed "
                f"run keeps its decimation (give log_every={last.every})"
            )
        return last.engine

    def _make_engine(self, log: Sequence[LogSpec] | None, every: int) -> _core.Engine:
        """An engine over this diagram with the run's log channels and decimation (bb.Batch: one per copy)."""
        engine = _core.Engine(self._diagram, self.dt, self._flush)
        self._add_log_channels(engine, log)
        engine.set_log_every(every)
        return engine

    def _engine_block(self, ref: _core.PortRef) -> _core.NativeBlock:
        engine_block = self._engine_blocks.get(id(ref.block))
        if engine_block is None:
            raise DiagramError(
                f"port {ref!r} belongs to block {ref.block.name!r}, which is not in this simulation "
                "(add it with sim.add first)"
            )
        return engine_block

    def _unique_name(self, base: str) -> str:
        taken = {b.name for b in self._members.values()}
        if base not in taken:
            return base
        i = 2
        while f"{base}_{i}" in taken:
            i += 1
        return f"{base}_{i}"

    def _default_logs(self) -> list[tuple[LogSpec, str | None]]:
        if self.plant is None:
            return []
        outputs = output_names(self.plant)
        specs: list[tuple[LogSpec, str | None]] = [(self.plant.output(name), name) for name in outputs]
        probes = probe_names(self.plant)
        for name in input_names(self.plant):
            # what the plant applied (after its limits), under the input's own name
            if f"{name}_applied" in probes and name not in outputs:
                specs.append((f"{self.plant.name}.{name}_applied", name))
        return specs

    def _add_log_channels(self, engine: _core.Engine, log: Sequence[LogSpec] | None) -> None:
        specs = self._default_logs() + self._extra_logs if log is None else [(s, None) for s in log]
        for signal, name in specs:
            self._add_channel(engine, signal, name)

    def _add_channel(self, engine: _core.Engine, signal: LogSpec, name: str | None) -> None:
        if isinstance(signal, _core.PortRef):
            if not signal.is_output:
                raise DiagramError(f"log {signal!r}: log output ports (the input's source is logged by name)")
            block = self._engine_block(signal)
            engine.log_output(block, signal.port, name or f"{signal.block.name}.{signal.port}")
            return
        if not isinstance(signal, str):
            raise DiagramError(f"log: expected a PortRef or a 'block.port' string, got {signal!r}")
        # Block names hold no dot, port names may ("plant.shoulder.q"): split
        # on the first. A bare plant port ("phi", "shoulder.q") is the plant's.
        block_name, _, port = signal.partition(".")
        member = next((b for b in self._members.values() if b.name == block_name), None)
        if (not port or member is None) and self.plant is not None and self._is_plant_port(signal):
            block_name, port = self.plant.name, signal
            member = next((b for b in self._members.values() if b.name == block_name), None)
        elif not port:
            raise DiagramError(f"log {signal!r}: write 'block.port'")
        if member is None:
            raise DiagramError(f"log {signal!r}: no block named {block_name!r} in this simulation")
        engine_block = self._engine_blocks[id(member)]
        if port in probe_names(engine_block):
            engine.log_probe(engine_block, port, name or signal)
        else:
            engine.log_output(engine_block, port, name or signal)

    def _is_plant_port(self, port: str) -> bool:
        """Whether the plant has an output or probe named ``port``."""
        return port in output_names(self.plant) or port in probe_names(self.plant)

    def _result(self, engine: _core.Engine, info: dict[str, Any], every: int, stream: Path | None) -> Result:
        run = {
            "stop": info["kind"],
            # A Python exception's text, without the traceback pybind11 appends
            # (the exception itself still carries it).
            "reason": info["reason"].split("\n\nAt:\n")[0],
            "block": info["block"],
            "steps": int(info["steps"]),
            "metadata": {
                "dt": self.dt,
                "log_every": every,
                "t_end": float(info["t_end"]),  # the last completed step (a decimated log may end before it)
                "overruns": int(info.get("overruns", 0)),
                "worst_lateness": float(info.get("worst_lateness", 0.0)),
            },
        }
        if "pacing" in info:  # a paced run: the loop's own clock (see Simulation.run)
            run["metadata"]["pacing"] = dict(info["pacing"])
        if stream is not None:
            run["metadata"]["stream"] = str(stream)
            try:
                return Result.load(stream, **run)
            except (OSError, ValueError):  # the stream never opened, or broke off: nothing to read
                empty = np.zeros((0, 1 + sum(width for _, _, width in engine.log_channels())))
                return Result.from_table(empty, engine.log_channels(), **run)
        # The signals are views of the engine's log, moved out of it: no copy.
        return Result.from_table(engine.log_array(), engine.log_channels(), **run)


class _LastRun:
    """A finished run's engine and its decimation: what run(resume=True) continues."""

    __slots__ = ("engine", "every")

    def __init__(self, engine: _core.Engine, every: int) -> None:
        self.engine = engine
        self.every = every


def _log_every(value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 1:
        raise ParameterError(f"run: log_every = {value!r} is invalid: expected a whole number of steps >= 1")
    return int(value)


def _realtime(realtime: object) -> float:
    """The pacing factor: 0 (None) or within [REALTIME_MIN, REALTIME_MAX]; else a ParameterError."""
    expected = f"{_pacing_range.EXPECTED}, or None: unpaced"
    factor = _number("realtime", 0.0 if realtime is None else realtime, expected)
    if factor != 0.0 and not _pacing_range.in_range(factor):
        raise ParameterError(f"run: parameter 'realtime' = {factor!r} is invalid: expected {expected}")
    return factor


def _number(key: str, value: object, expected: str) -> float:
    """``float(value)`` for a real number; else a ParameterError naming `key`."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.number):
        raise ParameterError(f"run: parameter {key!r} = {value!r} is invalid: expected {expected}")
    return float(value)


def as_block(owner: str, item: Any) -> AnyBlock:
    """`item` if it is a block, else a design result's block (``item.block()``); TypeError naming
    what `item` is otherwise."""
    if isinstance(item, Block | _core.NativeBlock):
        return item
    make = getattr(item, "block", None)
    if callable(make):
        block = make()
        if isinstance(block, Block | _core.NativeBlock):
            return block
        raise TypeError(
            f"{owner}: {type(item).__name__}.block() returned a {type(block).__name__}, not a block"
        )
    raise TypeError(
        f"{owner} takes a bb.Block, a native block or a design result (anything with a .block()), "
        f"got {type(item).__name__}"
    )


def plant_feeds(
    plant: AnyBlock,
    controller: AnyBlock,
    *,
    force: str | None = None,
    inputs: Mapping[str, str] | None = None,
) -> dict[str, str]:
    """close_loop's wiring of the plant's inputs: plant input -> the controller output feeding it.

    Each plant input is fed from the output `inputs` names for it, else the
    controller output of its own name, else, when the plant has one input
    and the controller one output, from that output; `force` names the
    output for a plant's single input. DiagramError names what stays unmatched.
    """
    plant_inputs = input_names(plant)
    outputs = output_names(controller)
    given = dict(inputs or {})
    if force is not None:
        if len(plant_inputs) != 1:
            raise DiagramError(
                f"close_loop: force={force!r} names the controller output for a plant with one input, "
                f"but plant {plant.name!r} has {plant_inputs}; give inputs={{plant input: "
                "controller output}"
            )
        if plant_inputs[0] in given and given[plant_inputs[0]] != force:
            raise DiagramError(f"close_loop: force={force!r} and inputs={given!r} disagree")
        given[plant_inputs[0]] = force
    unknown_inputs = [name for name in given if name not in plant_inputs]
    if unknown_inputs:
        raise DiagramError(
            f"close_loop: inputs= names {unknown_inputs}, which are not inputs of plant "
            f"{plant.name!r} ({plant_inputs})"
        )
    unknown_outputs = sorted({out for out in given.values() if out not in outputs})
    if unknown_outputs:
        raise DiagramError(
            f"close_loop: controller {controller.name!r} has no output {unknown_outputs} (it has: {outputs})"
        )
    feeds: dict[str, str] = {}
    for name in plant_inputs:
        if name in given:
            feeds[name] = given[name]
        elif name in outputs:
            feeds[name] = name
        elif len(plant_inputs) == 1 and len(outputs) == 1:
            feeds[name] = outputs[0]
    unfed = [name for name in plant_inputs if name not in feeds]
    if unfed:
        raise DiagramError(
            f"close_loop: plant {plant.name!r} inputs {unfed} are fed by no output of controller "
            f"{controller.name!r} (it has: {outputs}); name outputs after them or give "
            "inputs={plant input: controller output}"
        )
    return feeds
