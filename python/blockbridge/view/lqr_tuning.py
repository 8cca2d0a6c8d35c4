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
from .controls import CheckedSlider, Controls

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
    controls: Controls, block: Any, plant: Any, send: Callable[[list[tuple[str, float]]], None]
) -> dict[str, CheckedSlider]:
    """The folder of weight sliders for `block`; `send` gets the re-designed gains. Returns the sliders.

    A weight is acted on only if the LQR with it exists (``design`` raises otherwise: refused).
    """
    sliders: dict[str, CheckedSlider] = {}

    def redesign(name: str) -> Callable[[float], None]:
        def act(value: float) -> None:
            weights = {other: s.value for other, s in sliders.items()} | {name: value}
            send(gains(block, plant, weights))

        return act

    with controls.gui.add_folder(f"{block.name} LQR weights"):
        for name, lo, hi, initial in WEIGHTS:
            sliders[name] = controls.slider(name, lo=lo, hi=hi, initial=initial, act=redesign(name))
    return sliders


def show_initial(sliders: dict[str, CheckedSlider]) -> None:
    """Puts the weights' initial values back on the page (a reset: the block's own gains come back too)."""
    initial = {name: value for name, _, _, value in WEIGHTS}
    for name, slider in sliders.items():
        slider.show(initial[name])
