"""The units of the logged signals, defined once for every figure and table.

The plant's signals are SI. A signal this table does not know gets no unit
(an empty string) rather than a guessed one: a block's ``y`` could be anything.
"""

from __future__ import annotations

TIME_UNIT = "s"

UNITS: dict[str, str] = {
    "x": "m",
    "x_dot": "m/s",
    "phi": "rad",
    "phi_dot": "rad/s",
    "force": "N",
    "force_applied": "N",  # the plant's probe: the force after its limit
    "controller_force": "N",  # the case study's controller output, before the low-pass
    # the rotary pendulum's (bb.RotaryPendulum)
    "theta": "rad",
    "theta_dot": "rad/s",
    "alpha": "rad",
    "alpha_dot": "rad/s",
    "voltage": "V",
    "controller_voltage": "V",
}


def unit_of(signal: str) -> str:
    """The SI unit of a logged signal ("" when unknown); ``name[i]`` columns share their vector's."""
    return UNITS.get(signal.split("[", 1)[0], "")


def label(signal: str, unit: str | None = None) -> str:
    """An axis label, ``"phi [rad]"``; just the name when the unit is unknown."""
    unit = unit_of(signal) if unit is None else unit
    return f"{signal} [{unit}]" if unit else signal
