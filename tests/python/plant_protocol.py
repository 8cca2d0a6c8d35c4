"""Finite-difference linearization through the plants protocol alone.

``plant.set_state``, ``plant.step`` and ``plant.state``: nothing of
blockbridge's own linearization, so the tests check the physics against
published numbers with a path of their own.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np


def linearize_by_steps(
    make_plant: Callable[[float], object],
    x0: Sequence[float],
    u0: Sequence[float],
    *,
    eps: float = 1e-6,
    du: float = 1e-3,
    h: float = 1e-6,
) -> tuple[np.ndarray, np.ndarray]:
    """A and B of ``d/dt x = f(x, u)`` about (x0, u0), from one plant step of ``h`` s.

    ``make_plant(h)`` builds the plant with period ``h`` and one sub-step;
    the derivative is (state after one step - state) / h, differenced
    centrally in each state and input.
    """
    plant = make_plant(h)
    x0 = np.asarray(x0, float)
    u0 = np.asarray(u0, float)

    def derivative(x: np.ndarray, u: np.ndarray) -> np.ndarray:
        plant.set_state(list(x))  # type: ignore[attr-defined]
        plant.step(list(u))  # type: ignore[attr-defined]
        return (np.asarray(plant.state()) - x) / h  # type: ignore[attr-defined]

    n, m = len(x0), len(u0)
    a = np.zeros((n, n))
    for j in range(n):
        e = np.zeros(n)
        e[j] = eps
        a[:, j] = (derivative(x0 + e, u0) - derivative(x0 - e, u0)) / (2 * eps)
    b = np.zeros((n, m))
    for j in range(m):
        e = np.zeros(m)
        e[j] = du
        b[:, j] = (derivative(x0, u0 + e) - derivative(x0, u0 - e)) / (2 * du)
    return a, b
