"""The linear model of any plant at an operating point, as a model-only plant.

``models.linearize_plant(plant, x*, u*)`` gives (A, B) in deviation coordinates
about the operating point: dx' = A dx + B du with dx = x - x*, du = u - u*.
About a point that is not an equilibrium the plant drifts there, f(x*, u*) != 0, and the
model keeps that drift: dx' = f(x*, u*) + A dx + B du, the first-order model wherever it is
made (at an equilibrium f(x*, u*) is the root finder's residual). The plant here steps that
model exactly (the zero-order hold at the plant's dt, scipy's expm of the augmented matrix;
the drift is taken from one plant step at (x*, u*), so the model's step from x* is the
plant's) and outputs x* + dx under the
plant's own state names, reading the plant's own input names as u (so du = u - u*):
its signals compare with the ODE plant's directly, and a controller wired to the
ODE plant is wired to it the same way (``bb.compare``, ``Simulation.close_loop``).

It follows the plant protocol (``state()``, ``set_state()``, ``step(u)``, ``dt``,
``state_names``, ``input_names``), so it linearizes back to its (A, B). Scheduled
disturbances (forces and impulses at links) enter through their own input columns, which
the caller gives (``disturbance_column`` measures one on the plant); they are applied in
the plant steps the plant applies them in. What the model leaves out: the plant's input
limits, sensors and stop conditions, and every output that is not a state.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any, Protocol

import control
import numpy as np
import scipy.linalg

from . import linearization
from ._core import Disturbance
from .block import Block
from .block_ports import input_names
from .errors import ParameterError
from .simulation import Simulation

Vector = Sequence[float] | np.ndarray  # values in state (or input) order


class OperatingPointLike(Protocol):
    """What an operating point offers (``blockbridge.operating_point.OperatingPoint``)."""

    def state(self) -> np.ndarray: ...

    def input(self) -> np.ndarray: ...


def operating_vectors(plant: Any, at: OperatingPointLike | None) -> tuple[np.ndarray, np.ndarray]:
    """(x*, u*) of `at`; None: the plant's state now (a plant just made: its initial state) and
    zero inputs, the point ``models.linearize_plant`` takes by default."""
    if at is None:
        return np.asarray(plant.state(), dtype=float), np.zeros(len(input_names(plant)))
    if not (callable(getattr(at, "state", None)) and callable(getattr(at, "input", None))):
        raise ParameterError(
            f"at = {at!r} is not an operating point: expected one with state() and input() "
            "(plant.equilibrium(...) makes one)"
        )
    return np.asarray(at.state(), dtype=float), np.asarray(at.input(), dtype=float)


def zoh(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(Ad, Bd), the exact discretization of x' = A x + B u with u held over dt."""
    n, m = b.shape
    augmented = np.zeros((n + m, n + m))
    augmented[:n, :n], augmented[:n, n:] = a, b
    flow = scipy.linalg.expm(augmented * dt)
    return flow[:n, :n], flow[:n, n:]


class LinearModelPlant(Block):
    """x* + dx with dx' = f* + A dx + B (u - u*), a plant block with the plant's port names.

    Args:
        system: the continuous linear model about (x*, u*) (``models.linearize_plant``'s):
            its states name the outputs, its inputs the inputs (the plant's own names,
            ``linearization.port_names``).
        dt: the plant period, s; the model is discretized exactly (zero-order hold) at it.
        x_op, u_op: the operating point (x*, u*) the model is about.
        x0: the initial state (absolute, not a deviation); default x*.
        drift: f* = f(x*, u*), the state's rate at the operating point (state units per s);
            default zeros (an equilibrium).
        disturbances: (a ``bb.Disturbance``, its input column: the state's rate per N of it)
            pairs; each is applied, in a diagram, in the steps the plant applies it (an impulse
            of J N*s as J/dt N over the step holding its time).
        name: the block's name.
    """

    def __init__(
        self,
        system: control.StateSpace,
        *,
        dt: float,
        x_op: Vector,
        u_op: Vector,
        x0: Vector | None = None,
        drift: Vector | None = None,
        disturbances: Sequence[tuple[Disturbance, Vector]] = (),
        name: str = "plant",
    ) -> None:
        if not control.isctime(system, strict=True):
            raise ParameterError(
                f"LinearModelPlant: expected a continuous-time system, got dt = {system.dt!r}"
            )
        if not (isinstance(dt, float | int) and dt > 0.0):
            raise ParameterError(f"LinearModelPlant: dt = {dt!r} is invalid: expected seconds > 0")
        states = linearization.port_names(system, "states")
        inputs = linearization.port_names(system, "inputs")
        n, m = len(states), len(inputs)
        self.x_op = _vector("x_op", x_op, n)
        self.u_op = _vector("u_op", u_op, m)
        initial = self.x_op if x0 is None else _vector("x0", x0, n)
        self.a, self.b = np.asarray(system.A, dtype=float), np.asarray(system.B, dtype=float)
        self.drift = np.zeros(n) if drift is None else _vector("drift", drift, n)
        # the drift is one more input, held at 1: its column of the hold is the step's increment
        self.ad, held = zoh(self.a, np.column_stack([self.b, self.drift]), float(dt))
        self.bd, self.gd = held[:, :m], held[:, m]
        self.disturbances = tuple(d for d, _ in disturbances)
        columns = [_vector("disturbance column", c, n) for _, c in disturbances]
        _, self._kicks = zoh(self.a, np.column_stack(columns or [np.zeros((n, 0))]), float(dt))
        self._windows = [_window(d, float(dt)) for d in self.disturbances]
        self.dt = float(dt)
        self.state_names, self.input_names = tuple(states), tuple(inputs)
        self._x = initial.copy()
        super().__init__(
            inputs=dict.fromkeys(inputs, 1),
            outputs=dict.fromkeys(states, 1),
            state=[float(v) for v in initial - self.x_op],  # the deviation dx, in the diagram
            direct_feedthrough=False,
            name=name,
        )

    # -- in a diagram: the outputs are x* + dx; the update steps dx with du = u - u* held
    def outputs(self, ctx: Any, u: Any, y: Any) -> None:
        for name, value, op in zip(self.state_names, ctx.state, self.x_op, strict=True):
            y[name][0] = op + value

    def update(self, ctx: Any, u: Any) -> None:
        held = np.array([u[name][0] for name in self.input_names]) - self.u_op
        ctx.state[:] = self.ad @ ctx.state + self.bd @ held + self.gd + self._disturbance(ctx.t)

    def _disturbance(self, t: float) -> np.ndarray | float:
        """The disturbances' share of the step from t, in the plant's windows of whole steps."""
        if not self._windows:
            return 0.0
        step = round(t / self.dt)
        loads = [value if start <= step < end else 0.0 for start, end, value in self._windows]
        return self._kicks @ np.array(loads)

    # -- the plant protocol, outside any diagram (absolute states and inputs)
    def state(self) -> tuple[float, ...]:
        return tuple(float(v) for v in self._x)

    def set_state(self, state: Sequence[float]) -> None:
        self._x = _vector("state", state, len(self.state_names))

    def step(self, u: float | Sequence[float]) -> None:
        held = np.atleast_1d(np.asarray(u, dtype=float)) - self.u_op
        self._x = self.x_op + self.ad @ (self._x - self.x_op) + self.bd @ held + self.gd


def linear_model_plant(
    plant: Any,
    at: OperatingPointLike | None = None,
    *,
    x0: Vector | None = None,
    disturbances: Sequence[tuple[Disturbance, Vector]] = (),
    name: str = "plant",
    **linearize: Any,
) -> LinearModelPlant:
    """The linear model of `plant` at the operating point `at`, as a plant (see the module).

    at: the operating point (``plant.equilibrium(...)``); None: the plant's state now and zero
    inputs. x0: the model's initial state; default: the plant's state now, so a plant made in
    its initial state and its model start together. disturbances: as ``LinearModelPlant``'s.
    linearize: ``eps``, ``du``, ``method`` of
    ``linearization.linearize``. The plant's state is put back as it was.
    """
    x_op, u_op = operating_vectors(plant, at)
    start = np.asarray(plant.state(), dtype=float) if x0 is None else x0
    system = linearization.linearize(plant, x_op.tolist(), u_op.tolist(), **linearize)
    dt = float(plant.dt)
    saved = plant.state()
    try:
        plant.set_state([float(v) for v in x_op])
        plant.step(float(u_op[0]) if len(u_op) == 1 else [float(v) for v in u_op])
        increment = np.asarray(plant.state(), dtype=float) - x_op
    finally:
        plant.set_state(saved)
    # f* whose hold over one step is the plant's increment from x*: the hold of a constant rate
    # is (integral of e^(A s) ds over the step) f*
    _, hold = zoh(np.asarray(system.A, dtype=float), np.eye(len(x_op)), dt)
    drift = np.linalg.solve(hold, increment)
    return LinearModelPlant(
        system, dt=dt, x_op=x_op, u_op=u_op, x0=start, drift=drift, disturbances=disturbances, name=name
    )


def disturbance_column(make: Callable[[list[Disturbance]], Any], disturbance: Disturbance) -> np.ndarray:
    """The input column of a disturbance's force (the state's rate per N), measured on the plant.

    make(disturbances) makes the plant with those scheduled (and no sensor noise): one step of
    it with a 1 N force at the disturbance's place and direction, less one step without, over
    dt, with the inputs at zero, from the plant's initial state. First order in dt, and taken
    at the initial pose (the force's lever arms move with the pose)."""
    unit = Disturbance(
        "force",
        0.0,
        1.0,
        math.inf,
        at=disturbance.at,
        offset=disturbance.offset,
        direction=disturbance.direction,
    )
    free = make([])
    return (_one_step(make([unit])) - _one_step(free)) / float(free.dt)


def _one_step(plant: Any) -> np.ndarray:
    """The state after one plant step in a diagram (its scheduled disturbances act there only)."""
    sim = Simulation(plant)
    zero = sim.add(_Zero(input_names(plant)))
    for name in input_names(plant):
        sim.connect(zero.output(name), plant.input(name))
    result = sim.run(float(plant.dt))
    return np.array([float(result[str(s)][1]) for s in plant.state_names])


class _Zero(Block):
    """Holds every input of a plant at 0."""

    def __init__(self, inputs: Sequence[str]) -> None:
        super().__init__(outputs=dict.fromkeys(inputs, 1), name="zero")


def _window(d: Disturbance, dt: float) -> tuple[float, float, float]:
    """(first step, end step, N) of a disturbance, as the plant schedules it: from the step
    nearest its time, an impulse over one step, a force over its duration's steps."""
    start = round(d.time / dt)
    if d.kind == "impulse":
        return start, start + 1, d.value / dt
    end = math.inf if math.isinf(d.duration) else start + max(round(d.duration / dt), 1)
    return start, end, d.value


def _vector(key: str, values: Vector, size: int) -> np.ndarray:
    vector = np.asarray(values, dtype=float).reshape(-1)
    if vector.shape != (size,) or not np.all(np.isfinite(vector)):
        raise ParameterError(
            f"LinearModelPlant: {key} = {list(vector)} is invalid: expected {size} finite values"
        )
    return vector
