"""Model predictive control's front door (``mpc``): the QP and its OSQP block are
``blockbridge.mpc``'s."""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import control
import numpy as np

from .._core import ParameterError
from ..linearization import port_names
from .state_feedback import lqr_weights
from .targets import Designable, check_positive, is_cartpole, linear_system, operating_offsets, symmetric_psd

if TYPE_CHECKING:
    from ..operating_point import OperatingPoint

# ---------------------------------------------------------------------------------------------
# Model predictive control (blockbridge.mpc: the QP, its OSQP solver, the block)
# ---------------------------------------------------------------------------------------------

# The soft state bounds' penalty per unit (and per unit squared) of violation: large against the
# cost of the case study's states (an exact penalty above the bounds' multipliers), small enough
# to keep OSQP's iterations few (1e6 doubles them on the cart-pole's track limit).
MPC_SLACK_WEIGHT = 1e4


def mpc(
    sys: Designable,
    Q: Any = None,  # noqa: N803
    R: Any = 1.0,  # noqa: N803
    QN: Any = None,  # noqa: N803
    *,
    dt: float,
    horizon: int,
    at: OperatingPoint | None = None,
    u_min: Any = -math.inf,
    u_max: Any = math.inf,
    x_min: Any = None,
    x_max: Any = None,
    soft_state: bool = True,
    slack_weight: float = MPC_SLACK_WEIGHT,
    solver_settings: Mapping[str, Any] | None = None,
    states: Sequence[str] | None = None,
    name: str = "mpc",
) -> Any:
    """A constrained linear MPC block (``blockbridge.mpc.MpcController``), solved by OSQP every dt.

    Each sample it minimizes sum x_k' Q x_k + u_k' R u_k (k < horizon) + x_N' QN x_N over the
    horizon, subject to the model, u_min <= u <= u_max and x_min <= x <= x_max, from the
    measured state, and applies the first move. About an operating point (``at``) in deviation
    variables: the QP sees x - x*, its move is added to u*, and the bounds stay on x and u.
    The QP is assembled once (sparse, the states
    as variables), warm-started, and only the initial state's bounds change per sample.

    Args:
        sys: any ``control.StateSpace``: continuous (ZOH-discretized at dt here) or discrete
            with its own dt; any plant, linearized at ``at``; or the cart-pole's parameters
            (CartPoleParams, a bb.CartPole or None), meaning ``models.linearize(params)`` (or
            at ``at``). Its state names name the block's inputs and its input names the outputs.
        dt: the sample period (s), a whole multiple of the simulation's base step.
        horizon: N, the number of moves predicted (>= 1).
        Q, R: the weights, as for :func:`lqr` (Q defaults to the Control Tutorials' on the
            cart-pole, the identity for a system).
        QN: the terminal weight, n x n or n diagonal entries; default the discrete
            algebraic Riccati solution of (Q, R), so that without active constraints the
            MPC is exactly the discrete LQR of the same weights.
        u_min, u_max: input bounds, a number (every input) or one per input; +-inf: none.
        x_min, x_max: state bounds, one per state (+-inf for none) or a mapping of state
            name -> bound; None: no bound.
        soft_state: the state bounds soft (a slack with penalty ``slack_weight``), so the QP
            stays feasible from any state; False: hard (an infeasible QP falls back to LQR).
        solver_settings: OSQP settings over ``blockbridge.mpc.DEFAULT_SETTINGS`` (e.g.
            max_iter, the cap on the iterations per sample; eps_abs, eps_rel, polishing).
        states: the input port names (default the system's state names); an observer's
            estimates, e.g. ``design.OBSERVER_OUTPUTS``, to control from them.
        name: the block's name.
        at: the operating point (``plant.equilibrium(...)``) linearized at and regulated to.

    When OSQP does not solve a sample (not "solved"/"solved inaccurate" within max_iter),
    the block applies clip(-K x, u_min, u_max), K the discrete LQR gain of (Q, R) (the
    block's ``K``), and counts it (``block.fallbacks``, ``block.statistics()``).
    """
    from .. import mpc as mpc_package

    owner = "mpc"
    check_positive(owner, dt=dt)
    if isinstance(horizon, bool) or not isinstance(horizon, numbers.Integral) or horizon < 1:
        raise ParameterError(f"{owner}: horizon = {horizon!r} is invalid: expected a whole number >= 1")
    if not isinstance(soft_state, bool):
        raise ParameterError(f"{owner}: soft_state = {soft_state!r} is invalid: expected True or False")
    check_positive(owner, slack_weight=slack_weight)
    system = linear_system(owner, sys, continuous=False, at=at)
    if control.isctime(system, strict=True):
        sysd = control.sample_system(system, float(dt), method="zoh")
    elif abs(float(system.dt) - float(dt)) > 1e-12 * max(1.0, float(dt)):
        raise ParameterError(
            f"{owner}: dt = {dt!r} differs from the discrete system's own dt = {system.dt!r}"
        )
    else:
        sysd = system
    q, r = lqr_weights(owner, Q, R, system, cartpole=is_cartpole(sys))
    ad, bd = np.asarray(sysd.A, dtype=float), np.asarray(sysd.B, dtype=float)
    n = bd.shape[0]
    try:
        k, s, _ = control.dlqr(ad, bd, q, r)
    except (ValueError, np.linalg.LinAlgError) as err:
        raise ParameterError(
            f"{owner}: no LQR (so no default QN, no fallback) for this model: {err}"
        ) from None
    qn = np.asarray(s, dtype=float) if QN is None else _terminal_weight(owner, QN, n)
    state_names = port_names(system, "states")
    lo_u, hi_u = _bounds(owner, "u", u_min, u_max, port_names(system, "inputs"))
    lo_x, hi_x = _bounds(owner, "x", x_min, x_max, state_names)
    offsets = operating_offsets(owner, system, at)
    x_op, u_op = offsets if offsets is not None else (np.zeros(n), np.zeros(bd.shape[1]))
    qp = mpc_package.build_qp(
        ad,
        bd,
        q,
        r,
        qn,
        np.asarray(k),
        int(horizon),
        lo_u - u_op,  # the QP's variables are the deviations from the operating point
        hi_u - u_op,
        lo_x - x_op,
        hi_x - x_op,
        soft=soft_state,
        slack_weight=slack_weight,
    )
    ports = state_names if states is None else tuple(states)
    if len(ports) != n or len(set(ports)) != n or not all(isinstance(v, str) and v for v in ports):
        raise ParameterError(f"{owner}: states must be {n} distinct non-empty port names, got {states!r}")
    return mpc_package.MpcController(
        qp,
        np.asarray(k),
        lo_u,
        hi_u,
        lo_x,
        hi_x,
        float(dt),
        states=ports,
        inputs=port_names(system, "inputs"),
        settings=mpc_package.solver.settings_with(solver_settings),
        name=name,
        x_op=None if offsets is None else x_op,
        u_op=None if offsets is None else u_op,
    )


def _terminal_weight(owner: str, qn_in: Any, n: int) -> np.ndarray:
    qn = np.array(qn_in, dtype=float)
    if qn.shape == (n,):
        qn = np.diag(qn)
    if qn.shape != (n, n) or not np.isfinite(qn).all() or not symmetric_psd(qn):
        raise ParameterError(
            f"{owner}: QN must be a finite symmetric positive semidefinite {n}x{n} matrix or {n} "
            f"diagonal weights, got {qn_in!r}"
        )
    return qn


def _bounds(
    owner: str, kind: str, lower: Any, upper: Any, names: Sequence[str]
) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) per state or input: from a number, a sequence, a name -> bound mapping or None."""
    out = []
    for side, value, default in (("min", lower, -math.inf), ("max", upper, math.inf)):
        key = f"{kind}_{side}"
        bound = np.full(len(names), default)
        if isinstance(value, Mapping):
            unknown = sorted(set(value) - set(names))
            if unknown:
                raise ParameterError(f"{owner}: {key} names {unknown[0]!r}, not one of {list(names)}")
            for i, label in enumerate(names):
                bound[i] = value.get(label, default)
        elif value is not None:
            given = np.array(value, dtype=float).reshape(-1)
            if given.size == 1 and kind == "u":
                given = np.repeat(given, len(names))
            if given.size != len(names):
                raise ParameterError(
                    f"{owner}: {key} = {value!r} is invalid: expected {len(names)} bounds, one per "
                    f"{'input' if kind == 'u' else 'state'} {list(names)}"
                )
            bound = given
        if np.isnan(bound).any():
            raise ParameterError(f"{owner}: {key} = {value!r} is invalid: nan is not a bound")
        out.append(bound.astype(float))
    lo, hi = out
    if (lo == math.inf).any() or (hi == -math.inf).any():
        i = int(np.flatnonzero((lo == math.inf) | (hi == -math.inf))[0])
        raise ParameterError(
            f"{owner}: the bounds on {names[i]!r} ({lo[i]:g}, {hi[i]:g}) admit no value: a lower bound of "
            "+inf or an upper bound of -inf"
        )
    if (lo > hi).any():
        i = int(np.flatnonzero(lo > hi)[0])
        raise ParameterError(f"{owner}: {kind}_min > {kind}_max for {names[i]!r} ({lo[i]:g} > {hi[i]:g})")
    return lo, hi
