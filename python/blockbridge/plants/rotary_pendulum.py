"""The rotary inverted pendulum's (QUBE-Servo 2's) linear model, for design.

    import blockbridge as bb
    from blockbridge.plants import rotary_pendulum
    plant = bb.RotaryPendulum(alpha0=0.1)
    sys = rotary_pendulum.linear_model(plant)   # A[2][1] = 149.2751, B[3] = 49.1493, ...

The model is the workbook's, computed in C++ from the same parameter table
as the plant (``bb::rotary_pendulum_linear_model``).
"""

from __future__ import annotations

from collections.abc import Mapping

import control
import numpy as np

from .. import _core

STATE_NAMES = ("theta", "alpha", "theta_dot", "alpha_dot")
# What the QUBE-Servo 2 measures: the two encoder angles.
MEASURED = ("theta", "alpha")


def linear_model(plant: _core.RotaryPendulum | Mapping[str, float] | None = None) -> control.StateSpace:
    """The linear model at the upright: state (theta, alpha, theta_dot,
    alpha_dot), input voltage, outputs theta and alpha.

    ``plant``: a ``bb.RotaryPendulum`` (its parameters), a mapping of some
    of its parameters (the rest default), or None (the defaults).
    """
    params = dict(plant.params if isinstance(plant, _core.RotaryPendulum) else (plant or {}))
    a, b = _core.rotary_pendulum_linear_model(params)
    c = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]])
    return control.ss(
        np.array(a),
        np.array(b).reshape(4, 1),
        c,
        np.zeros((2, 1)),
        inputs=["voltage"],
        outputs=list(MEASURED),
        states=list(STATE_NAMES),
        name="rotary_pendulum_linear",
    )
