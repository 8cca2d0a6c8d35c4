"""The Python block base class: a controller (or any block) in a few lines."""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _core
from ._core import DiagramError, ParameterError

if TYPE_CHECKING:
    from ._ports import PortMap

SampleTimeSpec = float | tuple[float, float] | None


def _noop(fn: Any) -> Any:
    """Marks a base-class callback as a no-op the engine may skip calling."""
    fn._bb_noop = True
    return fn


def _is_number(value: object) -> bool:
    return isinstance(value, int | float | np.number) and not isinstance(value, bool)


def _numbers(spec: object, where: str, expected: str) -> list[float]:
    """Floats from a sequence of numbers; else a ParameterError naming `where`."""
    if isinstance(spec, str | bytes | Mapping) or not isinstance(spec, Iterable):
        raise ParameterError(f"{where} = {spec!r} is not valid: expected {expected}")
    values = list(spec)
    for i, value in enumerate(values):
        if not _is_number(value):
            raise ParameterError(f"{where}[{i}] = {value!r} is not valid: expected a number")
    return [float(v) for v in values]


def _snake_case(name: str) -> str:
    """MyController -> my_controller, PythonPID -> python_pid."""
    return re.sub(r"(?<=[a-z0-9])(?=[A-Z])|(?<=[A-Z])(?=[A-Z][a-z])", "_", name).lower()


class Block:
    """Base class of blocks written in Python, after Simulink's S-Functions.

    Declare ports, sample time and state in ``__init__``; override the
    callbacks you need. The plant calls them synchronously, in its step loop::

        class Proportional(bb.Block):
            def __init__(self, kp: float):
                super().__init__(inputs={"phi": 1}, outputs={"force": 1})
                self.kp = kp

            def outputs(self, ctx, u, y):
                y.force = -self.kp * u.phi

    ``u`` and ``y`` (``bb.Ports``) read and write ports by attribute: a
    width-1 port as a float (``u.phi``, ``y.force = value``), a wider one as
    a read-only view (assign a sequence to write it). They are also dicts of
    port name -> float64 numpy view of the engine's buffers, made once per
    run (``u["phi"][0]``; inputs are read-only). Between hits outputs hold
    their last values.

    Args:
        inputs: port name -> width.
        outputs: port name -> width.
        sample_time: None (every base step), a period in seconds, or
            (period, offset). Periods must be whole multiples of the base step.
        direct_feedthrough: whether ``outputs`` reads the inputs (True, the
            default), False, or the names of the inputs it reads. Inputs not
            read in ``outputs`` break algebraic loops.
        state: the initial discrete state: a flat sequence of numbers, e.g.
            ``[0.0, 1.0]``, or an int n for n zeros. ``ctx.state`` is a
            float64 array of that length, writable in the callbacks and reset
            to these values at the start of every run.
        params: name -> a number or a sequence of numbers, read in the
            callbacks as ``ctx.params[name]`` (a float64 array).
        name: unique in its simulation; default: the class name in snake_case.
        vectorized: a block for ``bb.Batch``: called once per step for all N
            copies, ``u[name]``/``y[name]`` (N, width) arrays (a width-1
            port by attribute an (N,) view); see ``blockbridge.batch``.
    """

    def __init__(
        self,
        inputs: Mapping[str, int] | None = None,
        outputs: Mapping[str, int] | None = None,
        *,
        sample_time: SampleTimeSpec = None,
        direct_feedthrough: bool | Iterable[str] = True,
        state: Sequence[float] | int | None = None,
        params: Mapping[str, float | Sequence[float]] | None = None,
        name: str | None = None,
        vectorized: bool = False,
    ) -> None:
        if not isinstance(vectorized, bool):
            raise ParameterError(f"block: vectorized = {vectorized!r} is invalid: expected True or False")
        self._vectorized = vectorized
        self._name = name if name is not None else _snake_case(type(self).__name__)
        self._explicit_name = name is not None
        if not isinstance(self._name, str) or not self._name:
            raise ParameterError(f"block name must be a non-empty string, got {name!r}")
        self._inputs = self._ports(inputs, "input")
        self._outputs = self._ports(outputs, "output")
        self._feedthrough = self._feedthrough_set(direct_feedthrough)
        self._period, self._offset = self._sample_time(sample_time)
        self._state = self._initial_state(state)
        self._params = self._parameters(params)

    # -- callbacks -------------------------------------------------------
    @_noop
    def initialize(self, ctx: _core.Context) -> None:
        """Called once per run, before step 0, in diagram order."""

    @_noop
    def resume(self, ctx: _core.Context) -> None:
        """Called instead of ``initialize`` when a run resumes the last one (``run(resume=True)``).

        The block's state (``ctx.state``, ``ctx.params``, its attributes) is as
        that run left it; renew only what ``terminate`` ended, or raise if the
        block cannot go on.
        """

    @_noop
    def outputs(self, ctx: _core.Context, u: PortMap, y: PortMap) -> None:
        """Called at each sample hit, in dependency order: write ``y``."""

    @_noop
    def update(self, ctx: _core.Context, u: PortMap) -> None:
        """Called at each sample hit after every block's outputs: advance state.

        Not at a run's last step (t = T, or the step a stop was asked in): no
        step follows it (a resumed run calls it there first).
        """

    @_noop
    def terminate(self, ctx: _core.Context) -> None:
        """Called once per initialized block at the end of a run, also after errors."""

    # -- ports -----------------------------------------------------------
    @property
    def name(self) -> str:
        return self._name

    def input(self, port: str) -> _core.PortRef:
        """This block's input `port`, for Simulation.connect."""
        if port not in self._inputs:
            raise DiagramError(self._no_port("input", port, self._inputs))
        return _core.PortRef(self, port, False)

    def output(self, port: str) -> _core.PortRef:
        """This block's output `port`, for Simulation.connect and log."""
        if port not in self._outputs:
            raise DiagramError(self._no_port("output", port, self._outputs))
        return _core.PortRef(self, port, True)

    @property
    def input_widths(self) -> dict[str, int]:
        return dict(self._inputs)

    @property
    def output_widths(self) -> dict[str, int]:
        return dict(self._outputs)

    def _engine_block(self) -> _core.NativeBlock:
        """The engine-side adapter (one per Simulation.add)."""
        from ._ports import PortMap

        inputs = [_core.PortSpec(n, w, n in self._feedthrough) for n, w in self._inputs.items()]
        outputs = [_core.PortSpec(n, w) for n, w in self._outputs.items()]
        adapter = _core.PythonBlock(
            self, self._name, inputs, outputs, self._period, self._offset, self._state, PortMap
        )
        for key, value in self._params.items():
            adapter.set_parameter(key, value)
        return adapter

    def _batch_slot(self) -> _core.BatchSlot:
        """The stand-in of this vectorized block in one copy of a batch."""
        inputs = [_core.PortSpec(n, w, n in self._feedthrough) for n, w in self._inputs.items()]
        outputs = [_core.PortSpec(n, w) for n, w in self._outputs.items()]
        return _core.BatchSlot(self._name, inputs, outputs, self._period, self._offset)

    # -- validation ------------------------------------------------------
    def _no_port(self, kind: str, port: str, ports: Mapping[str, int]) -> str:
        have = ", ".join(repr(p) for p in ports) or "none"
        return f"block {self._name!r} has no {kind} port named {port!r} (it has: {have})"

    def _ports(self, spec: Mapping[str, int] | None, kind: str) -> dict[str, int]:
        if spec is None:
            return {}
        if not isinstance(spec, Mapping):
            raise DiagramError(
                f"block {self._name!r}: {kind}s must be a mapping of port name -> width, "
                f"got {type(spec).__name__}"
            )
        ports: dict[str, int] = {}
        for port, width in spec.items():
            if not isinstance(port, str) or not port:
                raise DiagramError(f"block {self._name!r}: {kind} port name {port!r} is not a string")
            if isinstance(width, bool) or not isinstance(width, int) or width < 1:
                raise DiagramError(
                    f"block {self._name!r}: {kind} port {port!r} has width {width!r}; "
                    "expected a positive integer"
                )
            ports[port] = width
        return ports

    def _feedthrough_set(self, spec: bool | Iterable[str]) -> set[str]:
        if spec is True:
            return set(self._inputs)
        if spec is False:
            return set()
        names = set(spec)
        unknown = names - set(self._inputs)
        if unknown:
            raise DiagramError(
                f"block {self._name!r}: direct_feedthrough names {sorted(unknown)} "
                f"that are not inputs ({sorted(self._inputs)})"
            )
        return names

    def _sample_time(self, spec: SampleTimeSpec) -> tuple[float, float]:
        if spec is None:
            return 0.0, 0.0
        period, offset = spec if isinstance(spec, tuple) else (spec, 0.0)
        period, offset = float(period), float(offset)
        if not period > 0.0 or not 0.0 <= offset < period:
            raise ParameterError(
                f"block {self._name!r}: sample_time {spec!r} must be None, a period > 0, "
                "or (period, offset) with 0 <= offset < period"
            )
        return period, offset

    def _initial_state(self, spec: Sequence[float] | int | None) -> list[float]:
        if spec is None:
            return []
        if isinstance(spec, int) and not isinstance(spec, bool):
            if spec < 0:
                raise ParameterError(f"block {self._name!r}: state size {spec} is negative")
            return [0.0] * spec
        return _numbers(
            spec,
            f"block {self._name!r}: state",
            "a sequence of numbers (the initial ctx.state) or a size (that many zeros)",
        )

    def _parameters(self, spec: Mapping[str, float | Sequence[float]] | None) -> dict[str, list[float]]:
        if spec is None:
            return {}
        if not isinstance(spec, Mapping):
            raise ParameterError(
                f"block {self._name!r}: params = {spec!r} is not valid: expected a mapping of "
                "name -> number or sequence of numbers"
            )
        out: dict[str, list[float]] = {}
        for key, value in spec.items():
            where = f"block {self._name!r}: params[{key!r}]"
            if not isinstance(key, str):
                raise ParameterError(f"{where}: parameter names must be strings")
            expected = "a number or a sequence of numbers"
            out[key] = _numbers([value] if _is_number(value) else value, where, expected)
        return out

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self._name!r} inputs={self._inputs} outputs={self._outputs}>"
