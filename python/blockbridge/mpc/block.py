"""The MPC controller block: reads the state, solves the QP, writes the first move."""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import _core
from ..block import Block
from .qp import MpcQp
from .solver import QpSolver
from .stats import SolveStats

if TYPE_CHECKING:
    from .._ports import PortMap


class MpcController(Block):
    """Linear MPC on OSQP, sampled every ``dt``; made by ``blockbridge.design.mpc``.

    Inputs: one width-1 port per state (the plant's state outputs, or an
    observer's estimates: ``states`` names them). Outputs: one width-1 port
    per input. At each sample the measured state becomes x_0 of the QP, OSQP
    solves it warm-started from the previous sample's solution, and u_0,
    clipped to the input bounds, is applied. When OSQP does not solve it (an
    iteration cap reached without a usable solution, a numerical failure) the
    block applies the saturated LQR of the same weights, u = clip(-K x), and
    counts it (``fallbacks``, and ``statistics()``).

    About an operating point (x_op, u_op) it works in deviation variables: the QP and the LQR
    see x - x_op, and u_op is added to their move (the bounds stay on u).

    Attributes:
        qp: the assembled QP (``blockbridge.mpc.qp.MpcQp``).
        K: the LQR gain of the same weights on the same discrete model, (inputs, states).
        dt: the sample period (s).
        states, inputs: the port names.
        x_op, u_op: the operating point regulated to (zeros: the origin).
        u_min, u_max, x_min, x_max: the bounds per input and state (+-inf: none).
        stats: this run's ``SolveStats`` (reset when a run starts).
    """

    def __init__(
        self,
        qp: MpcQp,
        lqr_gain: np.ndarray,
        u_min: np.ndarray,
        u_max: np.ndarray,
        x_min: np.ndarray,
        x_max: np.ndarray,
        dt: float,
        *,
        states: Sequence[str],
        inputs: Sequence[str],
        settings: Mapping[str, Any],
        name: str = "mpc",
        x_op: Sequence[float] | None = None,
        u_op: Sequence[float] | None = None,
    ) -> None:
        super().__init__(
            inputs=dict.fromkeys(states, 1), outputs=dict.fromkeys(inputs, 1), sample_time=dt, name=name
        )
        self.qp = qp
        self.K = np.array(lqr_gain, dtype=float).reshape(len(inputs), len(states))
        self.dt = float(dt)
        self.states, self.inputs = tuple(states), tuple(inputs)
        self.u_min, self.u_max = np.array(u_min, dtype=float), np.array(u_max, dtype=float)
        self.x_min, self.x_max = np.array(x_min, dtype=float), np.array(x_max, dtype=float)
        self.solver = QpSolver(qp, settings)
        self.stats = SolveStats(self.dt)
        # the per-sample arrays, written in place
        self._x = np.zeros(len(states))
        self._u = np.zeros(len(inputs))
        self._indexed_states = tuple(enumerate(self.states))
        self._indexed_inputs = tuple(enumerate(self.inputs))
        # the operating point, in deviation variables: the QP sees x - x_op, u_op + its move is applied
        self.x_op = np.zeros(len(states)) if x_op is None else np.array(x_op, dtype=float)
        self.u_op = np.zeros(len(inputs)) if u_op is None else np.array(u_op, dtype=float)
        self._deviations = x_op is not None or u_op is not None
        self._lo_dev, self._hi_dev = self.u_min - self.u_op, self.u_max - self.u_op

    @property
    def fallbacks(self) -> int:
        """Samples of this run at which the saturated LQR was applied instead of the QP's move."""
        return self.stats.fallbacks

    def statistics(self) -> dict[str, Any]:
        """This run's solve times against the period, iterations and fallbacks (``SolveStats.summary``)."""
        return self.stats.summary()

    def move(self, x: Sequence[float]) -> np.ndarray:
        """The input the block applies at state x (outside a run; it advances the warm start)."""
        self._x[:] = x
        self._control()
        return self._u.copy()

    def initialize(self, ctx: _core.Context) -> None:
        self.solver.setup()
        self.stats.reset()

    def outputs(self, ctx: _core.Context, u: PortMap, y: PortMap) -> None:
        x = self._x
        for i, state in self._indexed_states:
            x[i] = u[state][0]
        self._control()
        for i, name in self._indexed_inputs:
            y[name][0] = self._u[i]

    def _control(self) -> None:
        if self._deviations:
            np.subtract(self._x, self.x_op, out=self._x)
        start, cpu_start = time.perf_counter(), time.thread_time()
        solved = self.solver.solve(self._x)
        seconds, cpu_seconds = time.perf_counter() - start, time.thread_time() - cpu_start
        if solved:
            np.clip(self.solver.move, self._lo_dev, self._hi_dev, out=self._u)
        else:
            np.matmul(self.K, self._x, out=self._u)
            np.negative(self._u, out=self._u)
            np.clip(self._u, self._lo_dev, self._hi_dev, out=self._u)
        if self._deviations:
            np.add(self._u, self.u_op, out=self._u)
        self.stats.record(seconds, cpu_seconds, self.solver.iterations, not solved)


def with_solver_summary(summary: dict[str, Any], blocks: Sequence[Any]) -> dict[str, Any]:
    """A run's summary with its MPC block's solve statistics as "mpc" (``SolveStats.summary``);
    unchanged when no block of the diagram (`blocks`) is an MPC."""
    found = [b for b in blocks if isinstance(b, MpcController)]
    return {**summary, "mpc": found[0].statistics()} if found else summary
