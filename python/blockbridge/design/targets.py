"""What a design is made for (a linear system, or the cart-pole's parameters), the shared
grids, and the argument checks every design uses."""

from __future__ import annotations

import math
import numbers
from typing import Any, TypeAlias

import control
import numpy as np

from .. import _core, linearization, models
from .._core import ParameterError
from ..block import Block
from ..closed_loop import DISTURBANCE_INPUTS
from ..models import ParamsLike
from ..settling import SETTLE_BAND_RAD

# What a design is made for: a linear system, the cart-pole's parameters (a convenience), or a
# plant (the designs that take one linearize it at their operating point).
Designable: TypeAlias = "ParamsLike | control.StateSpace | _core.Plant | Block"

RESPONSE_DT = 1e-3  # s: the time grid of the impulse responses (the plant's base step)
DEFAULT_SETTLE_BAND = SETTLE_BAND_RAD  # rad: the one settling band (blockbridge.settling)
SYSTEM_DISTURBANCE = "input"  # a system's PID disturbance: an impulse at its (single) input


def linear_system(owner: str, target: Designable, *, continuous: bool) -> control.StateSpace:
    """The system designed on: `target` itself, or the cart-pole's linearize(params)."""
    if isinstance(target, control.StateSpace):
        if continuous and not control.isctime(target, strict=True):
            raise ParameterError(
                f"{owner}: expected a continuous-time system, got one with dt = {target.dt!r}"
            )
        if target.dt is True:
            raise ParameterError(f"{owner}: the system is discrete with an unspecified dt; give it its dt")
        return target
    if isinstance(target, control.LTI):
        raise ParameterError(
            f"{owner}: expected a control.StateSpace, got {type(target).__name__} (control.ss(...))"
        )
    return models.linearize(cartpole_params(owner, target))


def is_plant(target: object) -> bool:
    """Whether `target` is a plant other than the cart-pole (a C++ plant or a Python block
    plant of the plant protocol), designed on at an operating point through its linear model."""
    if target is None or isinstance(target, models.CartPoleParams | _core.CartPoleBase | control.LTI):
        return False
    return all(hasattr(target, attr) for attr in linearization.PROTOCOL)


def cartpole_params(owner: str, target: Any) -> models.CartPoleParams:
    """The cart-pole's parameters of `target`; another plant is told to pass its linear model."""
    if isinstance(target, _core.Plant) and not isinstance(target, _core.CartPoleBase):
        raise ParameterError(
            f"{owner}: a {type(target).__name__} is not the cart-pole; design on its linear model: "
            f"design.{owner}(models.linearize_plant(plant), ...)"
        )
    return models.params_of(target)


# ---------------------------------------------------------------------------------------------
# argument checks
# ---------------------------------------------------------------------------------------------


def symmetric_psd(m: np.ndarray) -> bool:
    """Symmetric and positive semidefinite, up to round-off."""
    return bool(np.allclose(m, m.T) and np.linalg.eigvalsh(m).min() >= -1e-9 * max(1.0, np.abs(m).max()))


def is_number(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)


def check_positive(owner: str, **values: float) -> None:
    for key, value in values.items():
        if not (is_number(value) and value > 0):
            raise ParameterError(f"{owner}: {key} = {value!r} is invalid: expected a finite value > 0")


def check_at(owner: str, at: object) -> None:
    if at not in DISTURBANCE_INPUTS:
        raise ParameterError(f"{owner}: at = {at!r} is invalid: expected 'cart' or 'tip'")


def check_gains(**gains: float) -> None:
    for key, value in gains.items():
        if not is_number(value):
            raise ParameterError(f"pid_metrics: {key} = {value!r} is invalid: expected a finite number")
