"""What a design is made for (a linear system, or the cart-pole's parameters), the shared
grids, and the argument checks every design uses."""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any, TypeAlias

import control
import numpy as np

from .. import _core, models
from .._core import ParameterError
from ..closed_loop import DISTURBANCE_INPUTS
from ..linearization import PROTOCOL, port_names
from ..models import ParamsLike
from ..settling import SETTLE_BAND_RAD

if TYPE_CHECKING:
    from ..operating_point import OperatingPoint

# What a design is made for: a linear system, the cart-pole's parameters (a convenience), or any
# plant of the plant protocol (linearized at the operating point ``at``).
Designable: TypeAlias = "ParamsLike | control.StateSpace | Any"

RESPONSE_DT = 1e-3  # s: the time grid of the impulse responses (the plant's base step)
DEFAULT_SETTLE_BAND = SETTLE_BAND_RAD  # rad: the one settling band (blockbridge.settling)
SYSTEM_DISTURBANCE = "input"  # a system's PID disturbance: an impulse at its (single) input


def is_cartpole(target: Any) -> bool:
    """Whether `target` means the cart-pole's parameters (None, CartPoleParams, a cart-pole plant)."""
    return target is None or isinstance(target, models.CartPoleParams | _core.CartPoleBase)


def is_plant(target: object) -> bool:
    """Whether `target` is a plant other than the cart-pole (a C++ plant or a Python block
    plant of the plant protocol), designed on at an operating point through its linear model."""
    if is_cartpole(target) or isinstance(target, control.LTI):
        return False
    return all(hasattr(target, attr) for attr in PROTOCOL)


def linear_system(
    owner: str, target: Designable, *, continuous: bool, at: OperatingPoint | None = None
) -> control.StateSpace:
    """The system designed on: `target` itself (a ``control.StateSpace``, already linear about
    its point), the cart-pole's model (``models.linearize(params)`` about upright, or
    ``models.linearize_plant(params, x*, u*)`` at ``at``), or any other plant linearized at
    ``at`` (``models.linearize_plant(plant, x*, u*)``; a plant needs its ``at``)."""
    if at is not None:
        check_operating_point(owner, at)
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
    if is_cartpole(target):
        params = models.params_of(target)
        if at is None or not off_upright(at):
            return models.linearize(params)  # the upright's model, exact, wherever the cart stands
        # the cart-pole's dynamics do not depend on where the cart is: linearized with it at 0
        x = [float(v) for v in at.state()]
        x[0] = 0.0
        return models.linearize_plant(params, x, [float(v) for v in at.input()])
    if not all(hasattr(target, attr) for attr in PROTOCOL):
        raise ParameterError(
            f"{owner}: expected a control.StateSpace, a plant or the cart-pole's parameters, got "
            f"{type(target).__name__}"
        )
    if at is None:
        raise ParameterError(
            f"{owner}: a {type(target).__name__} has no default operating point: design at one, "
            f"e.g. design.{owner}(plant, ..., at=plant.equilibrium(fixed={{...}}))"
        )
    return models.linearize_plant(target, list(at.state()), list(at.input()))


def cartpole_params(owner: str, target: Any) -> models.CartPoleParams:
    """The cart-pole's parameters of `target` (None, CartPoleParams or a cart-pole plant)."""
    if not is_cartpole(target):
        raise ParameterError(f"{owner}: a {type(target).__name__} is not the cart-pole")
    return models.params_of(target)


def off_upright(at: OperatingPoint) -> dict[str, float]:
    """What of a cart-pole operating point is not the upright at rest (phi = 0 mod 2 pi, every
    velocity and the force 0); the cart's x may be anything."""
    values = {**at.x, **at.u}
    return {
        k: v
        for k, v in values.items()
        if k != "x" and abs(math.remainder(v, 2 * math.pi) if k == "phi" else v) > 1e-9
    }


def check_upright(owner: str, at: OperatingPoint | None) -> None:
    """A cart-pole design on its transfer functions (about the upright) takes an operating
    point only there: phi* = 0 (mod 2 pi), at rest, no force; the cart's x* is free."""
    if at is None:
        return
    check_operating_point(owner, at)
    values = {**at.x, **at.u}
    off = off_upright(at)
    if off:
        raise ParameterError(
            f"{owner}: designs about the cart-pole's upright (phi = 0, at rest, no force), and at = "
            f"{dict(values)} is not it ({off}); for another point design on its linear model there: "
            f"design.{owner}(models.linearize_plant(params, x*, u*), ..., at=...)"
        )


def check_operating_point(owner: str, at: object) -> None:
    if isinstance(at, str):  # the old meaning of at= on the PID and cascade tuners
        raise ParameterError(
            f"{owner}: at = {at!r} is invalid: at is the operating point (plant.equilibrium(...)); "
            f"where the disturbance strikes is disturbance={at!r}"
        )
    if not (callable(getattr(at, "state", None)) and callable(getattr(at, "input", None))):
        raise ParameterError(
            f"{owner}: at = {at!r} is invalid: expected an OperatingPoint (plant.equilibrium(...))"
        )


def operating_offsets(
    owner: str, system: control.StateSpace, at: OperatingPoint | None
) -> tuple[np.ndarray, np.ndarray] | None:
    """(x*, u*) of `at` in the order of the system's states and inputs (by name, else by
    position when the counts agree); None without an operating point."""
    if at is None:
        return None
    x_op = _in_order(owner, "state", port_names(system, "states"), at.x, at.state())
    u_op = _in_order(owner, "input", port_names(system, "inputs"), at.u, at.input())
    return x_op, u_op


def _in_order(
    owner: str, kind: str, names: tuple[str, ...], values: Mapping[str, float], vector: np.ndarray
) -> np.ndarray:
    if all(name in values for name in names):
        return np.array([float(values[name]) for name in names])
    if len(vector) == len(names):
        return np.asarray(vector, dtype=float)
    raise ParameterError(
        f"{owner}: at names the {kind}s {list(values)}, the design's are {list(names)}: give the "
        "operating point of the plant designed on"
    )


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


def check_at(owner: str, disturbance: object) -> None:
    """Where a cart-pole disturbance strikes: "cart" or "tip"."""
    if disturbance not in DISTURBANCE_INPUTS:
        raise ParameterError(f"{owner}: disturbance = {disturbance!r} is invalid: expected 'cart' or 'tip'")


def check_gains(**gains: float) -> None:
    for key, value in gains.items():
        if not is_number(value):
            raise ParameterError(f"pid_metrics: {key} = {value!r} is invalid: expected a finite number")
