"""Plants written as Python ``bb.Block`` s that follow the plant protocol, for the tests of
the plant-agnostic layers (close_loop, linearize_plant, compare).

``LinearPlant`` steps x+ = Ad x + Bd u with (Ad, Bd) the exact zero-order-hold
discretization of (A, B) (scipy's expm of the augmented matrix), so its
continuous model is known exactly. It is a block in a diagram (outputs: its
states by name; inputs: its inputs by name) and, outside one, a plant of the
protocol: ``state()``, ``set_state()``, ``step(u)``, ``state_names``,
``input_names``, ``dt``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import scipy.linalg

import blockbridge as bb


def zoh(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(Ad, Bd) = the exact discretization of x' = A x + B u with u held over dt."""
    n, m = b.shape
    augmented = np.zeros((n + m, n + m))
    augmented[:n, :n], augmented[:n, n:] = a, b
    flow = scipy.linalg.expm(augmented * dt)
    return flow[:n, :n], flow[:n, n:]


class LinearPlant(bb.Block):
    """x' = A x + B u as a plant block, discretized exactly at dt."""

    def __init__(
        self,
        a: Any,
        b: Any,
        *,
        states: Sequence[str],
        inputs: Sequence[str],
        dt: float,
        x0: Sequence[float] | None = None,
        name: str = "plant",
    ) -> None:
        self.a, self.b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        self.ad, self.bd = zoh(self.a, self.b, dt)
        self.dt = dt
        self.state_names, self.input_names = tuple(states), tuple(inputs)
        initial = [0.0] * len(states) if x0 is None else [float(v) for v in x0]
        self._x = np.array(initial)
        super().__init__(
            inputs=dict.fromkeys(inputs, 1),
            outputs=dict.fromkeys(states, 1),
            state=initial,
            direct_feedthrough=False,
            name=name,
        )

    # -- in a diagram: the outputs are the state, the update steps it with the inputs held
    def outputs(self, ctx: Any, u: Any, y: Any) -> None:
        for name, value in zip(self.state_names, ctx.state, strict=True):
            y[name][0] = value

    def update(self, ctx: Any, u: Any) -> None:
        held = np.array([u[name][0] for name in self.input_names])
        ctx.state[:] = self.ad @ ctx.state + self.bd @ held

    # -- the plant protocol, outside any diagram
    def state(self) -> tuple[float, ...]:
        return tuple(float(v) for v in self._x)

    def set_state(self, state: Sequence[float]) -> None:
        self._x = np.array([float(v) for v in state])

    def step(self, u: float | Sequence[float]) -> None:
        held = np.atleast_1d(np.asarray(u, dtype=float))
        self._x = self.ad @ self._x + self.bd @ held


def dc_motor(dt: float = 1e-2, **options: Any) -> LinearPlant:
    """A DC motor's position: theta' = omega, omega' = (K V - omega) / tau (K = 2 rad/s/V, tau = 0.25 s)."""
    k, tau = 2.0, 0.25
    a = [[0.0, 1.0], [0.0, -1.0 / tau]]
    b = [[0.0], [k / tau]]
    return LinearPlant(a, b, states=("theta", "omega"), inputs=("voltage",), dt=dt, **options)
