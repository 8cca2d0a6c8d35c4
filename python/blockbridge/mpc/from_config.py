"""[controller] type = "mpc": the config's keys -> design.mpc, for the cart-pole and any other plant."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from ..errors import ConfigError, ParameterError

CONTROLLER = "controller"  # the block's name in a config's diagram


def mpc_factory(
    controller: Any, designed_on: Any, *, force_limit: float = math.inf, at: Any = None
) -> tuple[Callable[[], Any], str]:
    """(make a fresh MPC block, a note on it) from a config's [controller] (``config.Controller``).

    designed_on: the cart-pole's parameters or another plant's linear model (``control.StateSpace``).
    force_limit: the rig's, the default input bound (the cart-pole: [plant] force_limit).
    at: the operating point the block regulates to (``mechanism_run.operating_point``); None:
    the origin of the model."""
    from .. import design

    options = controller.mpc
    solver_settings = {} if options.max_iter is None else {"max_iter": options.max_iter}
    kwargs: dict[str, Any] = {
        "QN": None if options.qn is None else np.diag(options.qn),
        "u_min": -force_limit if options.u_min is None else options.u_min,
        "u_max": force_limit if options.u_max is None else options.u_max,
        "x_min": options.x_min,
        "x_max": options.x_max,
        "soft_state": options.soft_state,
        "solver_settings": solver_settings,
        "name": CONTROLLER,
    }
    if options.slack_weight is not None:
        kwargs["slack_weight"] = options.slack_weight
    q = np.diag(controller.q) if controller.q else None

    # A partial, not a closure: a sweep ships the factory to its Dask workers (pickled).
    make = functools.partial(
        design.mpc,
        designed_on,
        q,
        controller.r,
        dt=controller.sample_time,
        horizon=options.horizon,
        at=at,
        **kwargs,
    )
    try:
        block = make()  # checked now: a bad key fails before the run, named
    except ParameterError as err:
        raise ConfigError(f"config [controller] type = 'mpc': {err}") from None
    return make, _note(block, controller, options)


def _note(block: Any, controller: Any, options: Any) -> str:
    dt, n = block.dt, options.horizon
    u = ", ".join(
        f"{v} in [{a:g}, {b:g}]" for v, a, b in zip(block.inputs, block.u_min, block.u_max, strict=True)
    )
    bounded = [
        f"{v} in [{a:g}, {b:g}]"
        for v, a, b in zip(block.states, block.x_min, block.x_max, strict=True)
        if math.isfinite(a) or math.isfinite(b)
    ]
    states = (
        ", ".join(bounded) + (" (soft)" if options.soft_state else " (hard)")
        if bounded
        else "no state bounds"
    )
    q = "identity" if not controller.q else f"diag{tuple(controller.q)}"
    qn = "the Riccati solution" if options.qn is None else f"diag{tuple(options.qn)}"
    return (
        f"MPC (OSQP) every {dt:g} s over {n} moves ({n * dt:g} s), Q={q}, R={controller.r:g}, QN={qn}; "
        f"{u}; {states}; falls back to the saturated LQR K={[round(float(v), 4) for v in block.K.ravel()]}"
    )
