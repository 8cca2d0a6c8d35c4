"""Batch: N copies of one diagram stepped in lockstep by the C++ engine.

``bb.Batch(make, n=1024, threads=2)`` calls ``make(i)`` for i = 0 .. n-1;
each returns a ``bb.Simulation`` (copy i, with its own plant parameters,
initial state and seeds: it is a single run's diagram). A vectorized Python
block (``bb.Block(..., vectorized=True)``), added with
``batch.close_loop(block)``, is called **once per step for all copies**:
``u[name]`` and ``y[name]`` are (N, width) float64 views over the engine's
storage (a width-1 port by attribute, ``u.phi``, is an (N,) view;
``y.force = array`` writes into it), made once per run. C++ and compiled
blocks run per copy on ``threads`` threads with the GIL released; the GIL is
taken only for the vectorized blocks' calls.

Each copy makes exactly the calls its single run makes, so copy i of a batch
has the same bytes as ``make(i).run(...)`` with the same vectorized block
rows, whatever ``threads``. A copy that stops (a stop condition, an error in
one of its blocks, a non-finite value a vectorized block wrote in its row)
is masked and reported per copy; the others go on.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from . import _core
from ._core import ContextExpiredError, DiagramError, ParameterError
from .block import Block
from .result import Result
from .simulation import LogSpec, Simulation, plant_feeds

__all__ = ["Batch", "BatchContext", "BatchPorts", "BatchResult"]

#: The memory a copy takes, estimated up front: a cart-pole copy (its
#: Simulation, engine, plant and ODE world) takes ~11 KB; a larger diagram more.
COPY_BYTES = 11 * 1024
#: The most memory the copies of one batch may take, by that estimate (as a
#: single run's log may take 4 GiB): past it ``Batch`` refuses before it
#: makes any copy.
MAX_BATCH_BYTES = 4 << 30


class BatchPorts(Mapping[str, np.ndarray]):
    """A vectorized block's ``u`` or ``y``: port name -> (N, width) view.

    By attribute a width-1 port is its (N,) column (``u.phi``); assigning
    (``y.force = values``) writes a scalar or N values into it. A wider port
    by attribute is the (N, width) array.
    """

    __slots__ = ("_arrays", "_columns", "_writable")

    def __init__(self, arrays: dict[str, np.ndarray], writable: bool) -> None:
        object.__setattr__(self, "_arrays", arrays)
        object.__setattr__(
            self, "_columns", {k: (a[:, 0] if a.shape[1] == 1 else a) for k, a in arrays.items()}
        )
        object.__setattr__(self, "_writable", writable)

    def __getitem__(self, name: str) -> np.ndarray:
        return self._arrays[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._arrays)

    def __len__(self) -> int:
        return len(self._arrays)

    def __getattr__(self, name: str) -> np.ndarray:
        try:
            return self._columns[name]
        except KeyError:
            raise AttributeError(f"no port named {name!r} (there are: {list(self._arrays)})") from None

    def __setattr__(self, name: str, value: Any) -> None:
        if not self._writable:
            raise AttributeError(f"cannot write input {name!r}: inputs are read-only")
        if name not in self._columns:
            raise AttributeError(f"no output port named {name!r} (there are: {list(self._arrays)})")
        self._columns[name][...] = value


class BatchContext:
    """What a vectorized block's callbacks see as ``ctx``.

    Attributes: ``t`` (s), ``step``, ``dt``, ``n`` (the number of copies),
    ``active`` (read-only (N,) bool: the copies still running; rows of
    stopped copies hold stale inputs and their outputs are ignored);
    ``state``, the block's discrete state per copy: a writable (N, size)
    float64 array, every row reset to the block's initial ``state`` at the
    start of each run; ``params``, name -> a writable (N, width) float64
    array, every row the block's declared value at the start of each run
    (set per-copy values in ``initialize``: ``ctx.params["k"][:] = gains``).

    A ctx is valid only inside the callbacks of the run that passed it, as a
    single run's is: kept past that run, any use raises
    ``bb.ContextExpiredError`` (copy what you need inside the callback).
    """

    __slots__ = (
        "_active",
        "_block_name",
        "_dt",
        "_engine",
        "_live",
        "_n",
        "_params",
        "_stage",
        "_state",
        "_step",
        "_t",
    )

    def __init__(self, engine: _core.BatchEngine, stage: int, dt: float, n: int, block: Block) -> None:
        self._engine = engine
        self._stage = stage
        self._block_name = block.name
        self._live = True
        self._dt = dt
        self._n = n
        self._t = 0.0
        self._step = 0
        self._active: np.ndarray = engine.active()
        self._state = np.tile(np.asarray(block._state, dtype=np.float64), (n, 1))
        self._params = {
            name: np.tile(np.asarray(value, dtype=np.float64), (n, 1))
            for name, value in block._params.items()
        }

    def _expire(self) -> None:
        """Ends the ctx's run: from now on any use raises ContextExpiredError."""
        self._live = False

    def _check(self) -> None:
        if not self._live:
            raise ContextExpiredError(
                f"the ctx of vectorized block {self._block_name!r} was used after its batch run ended; "
                "ctx is valid only inside the callbacks of the run that passed it (copy what you need, e.g. "
                "t = ctx.t, inside the callback)"
            )

    @property
    def t(self) -> float:
        """The step's time, s."""
        self._check()
        return self._t

    @property
    def step(self) -> int:
        """The step's index."""
        self._check()
        return self._step

    @property
    def dt(self) -> float:
        """The batch's base step, s."""
        self._check()
        return self._dt

    @property
    def n(self) -> int:
        """The number of copies."""
        self._check()
        return self._n

    @property
    def active(self) -> np.ndarray:
        """Read-only (N,) bool: the copies still running."""
        self._check()
        return self._active

    @property
    def state(self) -> np.ndarray:
        """The block's discrete state per copy, a writable (N, size) array."""
        self._check()
        return self._state

    @property
    def params(self) -> dict[str, np.ndarray]:
        """Parameter name -> a writable (N, width) array, one row per copy."""
        self._check()
        return self._params

    def request_stop(self, reason: str, copies: Sequence[int] | np.ndarray | None = None) -> None:
        """Ends the given copies (indices or an (N,) bool mask; None: every active copy) after this step."""
        self._check()
        if copies is None:
            index = np.flatnonzero(self._active)
        else:
            mask = np.asarray(copies)
            index = np.flatnonzero(mask) if mask.dtype == bool else mask.astype(np.int64).ravel()
        if index.size and (index.min() < 0 or index.max() >= self._n):
            raise ParameterError(f"request_stop: copies {index.tolist()} outside 0 .. {self._n - 1}")
        self._engine.request_stop(self._stage, [int(i) for i in index], str(reason))


class BatchResult:
    """The logs of a batch run: each signal as an (N, rows) array.

    ``result["phi"][i]`` is copy i's log, row j at ``result.t[j]`` (the same
    rows, decimation included, as a single run's); a copy that stopped early
    is NaN after its last row. Per copy: ``stop[i]`` ("completed", "stop
    condition", "error", "interrupted"), ``reason[i]``, ``block[i]``,
    ``steps[i]`` (completed steps); ``errors`` maps a failed copy to its
    exception (the one a single run of it would raise).
    """

    def __init__(
        self,
        t: np.ndarray,
        signals: dict[str, np.ndarray],
        runs: list[dict[str, Any]],
        errors: dict[int, BaseException],
        dt: float,
        log_every: int,
    ) -> None:
        self.t = t
        self.signals = signals
        self.stop = [str(r["kind"]) for r in runs]
        # an exception's text without the traceback and notes pybind11 appends (the exception has them)
        self.reason = [str(r["reason"]).split("\n\nAt:\n")[0].split("\n__notes__")[0] for r in runs]
        self.block = [str(r["block"]) for r in runs]
        self.steps = np.array([int(r["steps"]) for r in runs], dtype=np.int64)
        self.errors = errors
        self.dt = dt
        self.log_every = log_every

    @property
    def n(self) -> int:
        return len(self.stop)

    @property
    def names(self) -> list[str]:
        return list(self.signals)

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.signals[name]
        except KeyError:
            raise KeyError(f"no logged signal {name!r} (there are: {self.names})") from None

    def copy(self, i: int) -> Result:
        """Copy i's log as the Result its single run returns: its own rows (a stopped copy's log
        ends at its last completed step, where the batch pads it with NaN) and how it stopped."""
        if not 0 <= i < self.n:
            raise IndexError(f"copy {i}: the batch has copies 0 .. {self.n - 1}")
        steps = int(self.steps[i])
        rows = math.ceil(steps / self.log_every)  # steps 0, n, 2n, ... of the completed ones
        return Result(
            t=self.t[:rows],
            signals={name: self.signals[name][i, :rows] for name in self.names},
            stop=self.stop[i],
            reason=self.reason[i],
            block=self.block[i],
            steps=steps,
            metadata={"dt": self.dt, "log_every": self.log_every, "overruns": 0, "worst_lateness": 0.0},
        )

    def __repr__(self) -> str:
        stops = {k: self.stop.count(k) for k in dict.fromkeys(self.stop)}
        return f"<BatchResult n={self.n} rows={self.t.size} signals={self.names} stops={stops}>"


class _Vectorized:
    """A vectorized block of a batch and its stand-ins, one per copy."""

    def __init__(self, block: Block, slots: list[_core.BatchSlot]) -> None:
        self.block = block
        self.slots = slots

    def hook(
        self, engine: _core.BatchEngine, stage: int, dt: float, n: int
    ) -> Callable[[str, int, float], None]:
        """The function the engine calls: ("initialize" | "resume" | "step" | "terminate", k, t)."""
        block = self.block
        has_update = not getattr(type(block).update, "_bb_noop", False)
        views: list[Any] = []  # ctx, u, y: made at initialize, once the stage exists

        def call(phase: str, k: int, t: float) -> None:
            callback = "outputs" if phase == "step" else phase
            try:
                if phase == "initialize":
                    u = BatchPorts(
                        {p: engine.input_array(stage, i) for i, p in enumerate(block._inputs)}, False
                    )
                    y = BatchPorts(
                        {p: engine.output_array(stage, i) for i, p in enumerate(block._outputs)}, True
                    )
                    for array in y.values():
                        array[...] = 0.0  # outputs start at zero each run, as a single run's do
                    if views:
                        views[0]._expire()  # the previous run's
                    ctx = BatchContext(engine, stage, dt, n, block)
                    views[:] = [ctx, u, y]
                    try:
                        block.initialize(ctx)  # type: ignore[arg-type]
                    except BaseException:
                        ctx._expire()  # a stage that failed to initialize is not terminated
                        raise
                    return
                if phase == "resume":  # a new ctx over the last run's state and params; no initialize
                    last, u, y = views
                    last._expire()
                    ctx = BatchContext(engine, stage, dt, n, block)
                    ctx._state, ctx._params = last._state, last._params
                    views[:] = [ctx, u, y]
                    return
                ctx, u, y = views
                ctx._t, ctx._step = t, k
                if phase == "step":
                    block.outputs(ctx, u, y)  # type: ignore[arg-type]
                    if has_update:
                        callback = "update"
                        block.update(ctx, u)  # type: ignore[arg-type]
                else:
                    try:
                        block.terminate(ctx)  # type: ignore[arg-type]
                    finally:
                        ctx._expire()
            except BaseException as err:
                err.add_note(
                    f"in vectorized block {block.name!r}, {callback}() at t = {t:.6g} s (step {k}), "
                    f"called for all {n} copies at once: the copy is not known"
                )
                raise

        return call


def _refuse_plain_python_blocks(copy: int, sim: Simulation) -> None:
    """A plain Python block would be called once per copy per step under the GIL: refused, by name."""
    # Compiled blocks (numba's, a C module's) mark themselves: they run per copy with no interpreter.
    plain = [b.name for b in sim.blocks if isinstance(b, Block) and not getattr(b, "_bb_compiled", False)]
    if plain:
        names = ", ".join(repr(name) for name in plain)
        raise DiagramError(
            f"Batch: copy {copy} holds plain Python block(s) {names}: a batch calls a Python block once per "
            "step for all copies, so make it vectorized=True (u and y then hold (N, width) arrays) and add "
            "it with batch.close_loop(block); C++ and compiled (bb.CompiledBlock) blocks go in each copy"
        )


class Batch:
    """N copies of one diagram stepped in lockstep by the C++ engine.

    Args:
        make: ``make(i) -> bb.Simulation``, copy i's diagram (its plant with
            its own parameters, initial state and seeds, its C++ and compiled
            blocks). Every copy must be the same diagram (block names and
            order, the base step). Plain Python blocks inside a copy are
            refused here (DiagramError naming them): make them
            ``vectorized=True`` and add them with ``close_loop``.
        n: the number of copies, >= 1; at most ``MAX_BATCH_BYTES //
            COPY_BYTES`` (~380 000: 4 GiB at ~11 KB a copy), refused
            (ParameterError) before any copy is made.
        threads: the threads the copies step on (the calling thread is one
            of them), each a contiguous share of the copies, resized as the
            batch runs toward equal time (copies that stopped, or cost
            more, do not leave a thread waiting); results do not depend on
            it.
        flush_denormals: as ``bb.Simulation``'s.
    """

    def __init__(
        self, make: Callable[[int], Simulation], n: int, *, threads: int = 1, flush_denormals: bool = True
    ) -> None:
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
            raise ParameterError(f"Batch: n = {n!r} is invalid: expected a whole number of copies >= 1")
        if isinstance(threads, bool) or not isinstance(threads, int | np.integer) or threads < 1:
            raise ParameterError(f"Batch: threads = {threads!r} is invalid: expected a whole number >= 1")
        n = int(n)  # a numpy integer's product could wrap
        if n * COPY_BYTES > MAX_BATCH_BYTES:
            raise ParameterError(
                f"Batch: n = {n} copies need about {n * COPY_BYTES / (1 << 30):.1f} GiB "
                f"(~{COPY_BYTES // 1024} KB a copy), over the limit of {MAX_BATCH_BYTES >> 30} GiB "
                f"(n <= {MAX_BATCH_BYTES // COPY_BYTES}): run the copies as several batches"
            )
        self.n = n
        self.threads = int(threads)
        self._flush = flush_denormals
        self.copies: list[Simulation] = []
        made: set[int] = set()  # id() of each copy's Simulation, all kept alive in self.copies
        for i in range(self.n):
            sim = make(i)
            if not isinstance(sim, Simulation):
                raise ParameterError(
                    f"Batch: make({i}) returned {type(sim).__name__}; expected a bb.Simulation"
                )
            if id(sim) in made:
                raise ParameterError(
                    f"Batch: make({i}) returned the simulation of an earlier copy; make a new one"
                )
            made.add(id(sim))
            if self.copies and sim.dt != self.copies[0].dt:
                raise DiagramError(f"Batch: copy {i} has dt = {sim.dt} s, copy 0 {self.copies[0].dt} s")
            _refuse_plain_python_blocks(i, sim)
            self.copies.append(sim)
        self.dt = self.copies[0].dt
        self._vectorized: list[_Vectorized] = []
        # The last run's batch engine, copy engines and decimation, for run(resume=True).
        self._last_run: tuple[_core.BatchEngine, list[_core.Engine], int] | None = None

    def close_loop(
        self, controller: Block, *, force: str | None = None, inputs: Mapping[str, str] | None = None
    ) -> Block:
        """Closes every copy's loop through one vectorized block (as ``Simulation.close_loop`` wires)."""
        if not (isinstance(controller, Block) and getattr(controller, "_vectorized", False)):
            raise DiagramError(
                f"Batch.close_loop takes a vectorized bb.Block (vectorized=True), got {controller!r}; "
                "C++ and compiled blocks go into each copy in make(i)"
            )
        if any(v.block is controller for v in self._vectorized):
            raise DiagramError(f"block {controller.name!r} is already in this batch")
        slots = []
        for sim in self.copies:
            if sim.plant is None:
                raise DiagramError("Batch.close_loop needs copies made with a plant")
            slot = controller._batch_slot()
            plant_feeds(sim.plant, slot, force=force, inputs=inputs)  # checks before wiring any copy
            slots.append(slot)
        for sim, slot in zip(self.copies, slots, strict=True):
            sim.close_loop(slot, force=force, inputs=inputs)
        self._vectorized.append(_Vectorized(controller, slots))
        return controller

    def run(
        self,
        duration: float,
        *,
        log: Sequence[LogSpec] | None = None,
        log_every: int = 1,
        stream_to: str | os.PathLike[str] | None = None,
        resume: bool = False,
    ) -> BatchResult:
        """Runs every copy ``round(duration/dt) + 1`` steps; the logs as (N, rows) arrays.

        ``log``, ``log_every`` and ``resume`` are a single run's
        (``Simulation.run``): each copy's plant ends at its log's last row,
        and ``resume=True`` continues every copy's last run (all of which
        completed, logged every step and streamed nothing). An
        exception raised in a vectorized block ends every copy still running
        and reaches you as itself, with a note naming the block, callback and
        time, and ``partial_result`` (a BatchResult up to the failed step).
        Ctrl-C ends every copy after the same step: KeyboardInterrupt, with
        ``partial_result`` (every copy "interrupted").

        ``stream_to``: a folder (made if missing) the log is written to while
        the batch runs, one ``<signal>.npy`` of shape (N, rows) a signal
        ((N, rows, width) for a vector signal) and ``t.npy``, sized for the
        whole run (a copy that stops early, or a run cut short, is NaN
        there after its last row); memory holds one small chunk per copy.
        The result's signals are those files, memory-mapped.
        """
        from .simulation import _log_every, _number

        seconds = _number("duration", duration, "simulated seconds >= 0")
        every = _log_every(log_every)
        if resume:
            batch, engines = self._resumable(log, every, stream_to)
            steps = engines[0].steps_for(seconds) - 1  # the rows after the last run's last
        else:
            self._last_run = None  # this run moves the copies on: the last one can no longer be continued
            batch, engines = self._engines(log, every)
            steps = engines[0].steps_for(seconds)
        files = None if stream_to is None else self._stream(Path(stream_to), engines, steps, every)
        try:
            batch.run_steps(steps, resume=bool(resume))
        except BaseException as err:
            err.partial_result = self._result(batch, engines, every, files)  # type: ignore[attr-defined]
            raise
        result = self._result(batch, engines, every, files)
        self._last_run = (batch, engines, every) if files is None and every == 1 else None
        return result

    def _resumable(
        self, log: Sequence[LogSpec] | None, every: int, stream_to: object
    ) -> tuple[_core.BatchEngine, list[_core.Engine]]:
        """The last run's engines, for run(resume=True); a ParameterError saying why there are none."""
        refused = [key for key, value in (("log", log), ("stream_to", stream_to)) if value is not None]
        if every != 1:
            refused.append(f"log_every = {every}")
        if refused:
            raise ParameterError(
                f"Batch.run(resume=True): {', '.join(refused)} cannot be given with resume (a resumed batch "
                "logs every step of what its last run logged)"
            )
        if self._last_run is None:
            raise ParameterError(
                "Batch.run(resume=True) continues the last run of this batch, and there is none to continue "
                "(none ran, or it streamed or decimated its log)"
            )
        batch, engines, _ = self._last_run
        unfinished = [i for i, e in enumerate(engines) if not e.can_resume]
        if unfinished:
            raise ParameterError(
                f"Batch.run(resume=True): copies {unfinished} did not complete their last run (a stop "
                "condition, an error or Ctrl-C): there is no step to continue them from; run without resume"
            )
        return batch, engines

    def _stream(
        self, folder: Path, engines: list[_core.Engine], steps: int, every: int
    ) -> tuple[_core.BatchLogFiles, Path]:
        """The run's log files in `folder`, each copy's engine writing its rows there."""
        folder.mkdir(parents=True, exist_ok=True)
        # a chunk per copy: 64 MiB over the batch, 4 kiB to 1 MiB each
        files = _core.BatchLogFiles(str(folder), self.n, min(1 << 20, max(4096, (64 << 20) // self.n)))
        files.attach(engines)
        times = np.arange(0, steps, every, dtype=np.float64) * self.dt  # the engine's k * dt
        files.open(engines[0], times.tolist())
        return files, folder

    def _engines(
        self, log: Sequence[LogSpec] | None, every: int
    ) -> tuple[_core.BatchEngine, list[_core.Engine]]:
        """The batch engine over one engine per copy and the vectorized blocks (blockbridge.gym steps it)."""
        for i, sim in enumerate(self.copies):  # a block added to a copy since the batch was made
            _refuse_plain_python_blocks(i, sim)
        engines = [sim._make_engine(log, every) for sim in self.copies]
        batch = _core.BatchEngine(engines, self.threads, self._flush)
        for stage, v in enumerate(self._vectorized):  # add_stage numbers the stages 0, 1, ...
            batch.add_stage(v.slots, v.hook(batch, stage, self.dt, self.n))
        return batch, engines

    def _result(
        self,
        batch: _core.BatchEngine,
        engines: list[_core.Engine],
        every: int,
        files: tuple[_core.BatchLogFiles, Path] | None = None,
    ) -> BatchResult:
        runs = batch.results()
        errors: dict[int, BaseException] = {}
        for i, r in enumerate(runs):
            if r["failed"]:
                try:
                    batch.raise_copy_error(i)
                except BaseException as err:  # the exception a single run of this copy raises
                    errors[i] = err
        if files is not None:
            return self._streamed_result(runs, errors, engines, every, *files)
        tables = [e.log_array() for e in engines]
        channels = engines[0].log_channels()
        rows = max(t.shape[0] for t in tables)
        longest = max(tables, key=lambda t: t.shape[0])
        signals: dict[str, np.ndarray] = {}
        for name, column, width in channels:
            shape = (self.n, rows) if width == 1 else (self.n, rows, width)
            data = np.full(shape, np.nan)
            for i, table in enumerate(tables):
                block = table[:, column : column + width]
                data[i, : table.shape[0]] = block[:, 0] if width == 1 else block
            data.flags.writeable = False
            signals[name] = data
        t = longest[:, 0].copy()
        return BatchResult(t, signals, runs, errors, self.dt, every)

    def _streamed_result(
        self,
        runs: list[dict[str, Any]],
        errors: dict[int, BaseException],
        engines: list[_core.Engine],
        every: int,
        files: _core.BatchLogFiles,
        folder: Path,
    ) -> BatchResult:
        """The result over the streamed files, memory-mapped, cut to the rows the longest copy recorded."""
        files.close()
        rows = max((int(r["steps"]) + every - 1) // every for r in runs)
        signals: dict[str, np.ndarray] = {}
        for name, _, _ in engines[0].log_channels():
            signals[name] = np.load(folder / f"{name}.npy", mmap_mode="r")[:, :rows]
        t = np.array(np.load(folder / "t.npy", mmap_mode="r")[:rows])
        return BatchResult(t, signals, runs, errors, self.dt, every)
