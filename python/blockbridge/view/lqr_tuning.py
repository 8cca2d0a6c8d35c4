"""LQR weights on the page: sliders for Q's diagonal and R that re-design a cart-pole's state feedback.

Moving one re-designs the LQR on the plant's linear model (``design.lqr``, or
``design.dlqr`` at the block's own period) and sends the new K and nbar to the
StateFeedback block together, so all five land at the same step.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from .. import _core, design

CARTPOLE_STATES = ["x", "x_dot", "phi", "phi_dot"]
# The sliders start at the Control Tutorials' weights (design.lqr's defaults):
# Q = diag(5000, 0, 100, 0), R = 1.
WEIGHTS: list[tuple[str, float, float, float]] = [  # name, min, max, initial
    ("q_x", 0.0, 20000.0, 5000.0),
    ("q_x_dot", 0.0, 1000.0, 0.0),
    ("q_phi", 0.0, 2000.0, 100.0),
    ("q_phi_dot", 0.0, 200.0, 0.0),
    ("r", 0.01, 10.0, 1.0),
]


def applies(block: Any, plant: Any) -> bool:
    """Whether `block` is a cart-pole's state feedback that an LQR re-design can drive."""
    return (
        isinstance(block, _core.StateFeedback)
        and hasattr(plant, "params")
        and [name for name, _, _ in block.inputs] == CARTPOLE_STATES
    )


def gains(block: Any, plant: Any, weights: dict[str, float]) -> list[tuple[str, float]]:
    """(key, value) of the block's k0..k3 and nbar for the LQR with these weights."""
    q = np.diag([weights["q_x"], weights["q_x_dot"], weights["q_phi"], weights["q_phi_dot"]])
    period = float(block.sample_time[0])
    found = (
        design.dlqr(plant, q, weights["r"], dt=period) if period > 0 else design.lqr(plant, q, weights["r"])
    )
    return [(f"k{i}", float(k)) for i, k in enumerate(found.K)] + [("nbar", float(found.nbar))]


def add_sliders(
    gui: Any, block: Any, plant: Any, send: Callable[[list[tuple[str, float]]], None]
) -> dict[str, Any]:
    """The folder of weight sliders for `block`; `send` gets the re-designed gains. Returns the sliders."""
    sliders: dict[str, Any] = {}
    with gui.add_folder(f"{block.name} LQR weights"):
        for name, lo, hi, initial in WEIGHTS:
            sliders[name] = gui.add_slider(name, min=lo, max=hi, step=(hi - lo) / 400, initial_value=initial)

    def redesign(_: Any) -> None:
        send(gains(block, plant, {name: float(s.value) for name, s in sliders.items()}))

    for slider in sliders.values():
        slider.on_update(redesign)
    return sliders
