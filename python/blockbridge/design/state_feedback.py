"""LQR state feedback, continuous (``lqr``) and discrete (``dlqr``)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import control
import numpy as np

from .. import _core, blocks, models
from .._core import ParameterError
from ..linearization import port_names
from .generated import GeneratesC
from .targets import (
    RESPONSE_DT,
    Designable,
    check_positive,
    is_cartpole,
    linear_system,
    operating_offsets,
    symmetric_psd,
)

if TYPE_CHECKING:
    from ..operating_point import OperatingPoint

DEFAULT_Q = np.diag([5000.0, 0.0, 100.0, 0.0])  # the Control Tutorials' LQR weights

# ---------------------------------------------------------------------------------------------
# LQR state feedback
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class LqrDesign(GeneratesC):
    """State feedback u = nbar r - K x (x = (x, x_dot, phi, phi_dot), r: a cart-position reference);
    about an operating point (``at``): u = u* + nbar r - K (x - x*).

    Designed on a system: x its states (``states``), u its input(s)
    (``inputs``), and r a reference for its first output.

    Attributes:
        K: gains, shape (n,) for one input (the cart-pole: (4,)), (inputs, n) for more.
        nbar: reference scaling, so that the first output -> r in steady state (the
            cart-pole: x; CTMS "rscale"); nan for more than one input.
        closed_loop_poles: eig(A - B K) (continuous) or eig(A_d - B_d K) (discrete).
        S: the Riccati solution.
        discrete: whether designed on the ZOH-discretized model.
        dt: its sample time (s), or None for a continuous design.
        states, inputs: the names of the states and inputs (the block's ports).
        at: the operating point designed at (None: the system's origin, the cart-pole's upright).
        x_op, u_op: x* and u* in the order of ``states`` and ``inputs`` (None without ``at``).
    """

    K: np.ndarray
    nbar: float
    closed_loop_poles: np.ndarray
    S: np.ndarray
    discrete: bool
    dt: float | None
    states: tuple[str, ...] = models.STATE_NAMES
    inputs: tuple[str, ...] = ("force",)
    at: OperatingPoint | None = None
    x_op: np.ndarray | None = None
    u_op: np.ndarray | None = None

    def block(self, reference: float = 0.0, **kwargs: Any) -> _core.StateFeedback:
        """``bb.blocks.StateFeedback`` with K, nbar and (discrete designs) sample_time = dt,
        reading the states by name and writing the input, regulating to the operating point
        (x_op, u_op) when designed at one; kwargs (states, output, reference_input, name, ...)
        pass through. One input only."""
        if self.K.ndim != 1:
            raise ParameterError(
                f"LqrDesign.block: bb.blocks.StateFeedback drives one input; this design has "
                f"{len(self.inputs)} ({list(self.inputs)}): use K directly"
            )
        ports: dict[str, Any] = {"states": list(self.states), "output": self.inputs[0], **kwargs}
        if self.x_op is not None and self.u_op is not None:
            ports = {"x_op": [float(v) for v in self.x_op], "u_op": float(self.u_op[0]), **ports}
        return blocks.StateFeedback(
            [float(k) for k in self.K], nbar=self.nbar, reference=reference, sample_time=self.dt, **ports
        )



def lqr(
    params: Designable = None,
    Q: Any = None,  # noqa: N803
    R: Any = 1.0,  # noqa: N803
    *,
    at: OperatingPoint | None = None,
) -> LqrDesign:
    """Continuous LQR via control.lqr, on a system, a plant or linearize(params).

    Args:
        params: a continuous ``control.StateSpace`` (linear about its point already), any
            plant (``models.linearize_plant(plant, x*, u*)`` at ``at``, which a plant other
            than the cart-pole needs), or CartPoleParams, a bb.CartPole, or None (the
            cart-pole's defaults: about upright, or at ``at``).
        Q: state weight, n x n symmetric positive semidefinite, or n diagonal
            entries; None: the Control Tutorials' diag(5000, 0, 100, 0) for the
            cart-pole, the identity for a system.
        R: input weight: > 0 for one input; m x m positive definite or m
            diagonal entries for m inputs.
        at: the operating point (``plant.equilibrium(...)``): the design linearizes there and
            its block regulates to it, u = u* - K (x - x*).

    For the cart-pole's defaults K = [-70.7107, -37.8345, 105.5298, 20.9238] and
    nbar = -70.7107, the Control Tutorials' numbers.
    """
    sys = linear_system("lqr", params, continuous=True, at=at)
    q, r = lqr_weights("lqr", Q, R, sys, cartpole=is_cartpole(params))
    a, b = np.asarray(sys.A), np.asarray(sys.B)
    k, s, poles = control.lqr(a, b, q, r)
    # Nbar = -1 / (C_r (A - B K)^-1 B): the DC gain from r to the first output made 1.
    nbar = _nbar(sys, lambda c_r: c_r @ np.linalg.solve(a - b @ k, b))
    return _lqr_design("lqr", sys, k, nbar, s, poles, None, at)


def dlqr(
    params: Designable = None,
    Q: Any = None,  # noqa: N803
    R: Any = 1.0,  # noqa: N803
    *,
    dt: float | None = None,
    at: OperatingPoint | None = None,
) -> LqrDesign:
    """Discrete LQR via control.dlqr: a continuous system (or linearize(params), or a plant
    linearized at ``at``) ZOH-discretized at dt (control.sample_system; default 1 ms), or a
    discrete system at its own dt.

    Same system, Q, R and ``at`` as :func:`lqr`, applied per sample; dt > 0 in s. K tends
    to lqr's K as dt -> 0, to first order in dt (about 1.3 % off at 1 ms for
    the cart-pole's defaults). The block it makes runs at sample_time = dt.
    nbar = -1 / (C_r (A_d - B_d K - I)^-1 B_d), so the first output -> r in the discrete loop.
    """
    if dt is not None:
        check_positive("dlqr", dt=dt)
    sys = linear_system("dlqr", params, continuous=False, at=at)
    if control.isctime(sys, strict=True):
        period = RESPONSE_DT if dt is None else float(dt)
        sysd = control.sample_system(sys, period, method="zoh")
    else:
        period = float(sys.dt)
        if dt is not None and abs(float(dt) - period) > 1e-15:
            raise ParameterError(f"dlqr: dt = {dt!r} differs from the discrete system's own dt = {period!r}")
        sysd = sys
    q, r = lqr_weights("dlqr", Q, R, sys, cartpole=is_cartpole(params))
    ad, bd = np.asarray(sysd.A), np.asarray(sysd.B)
    k, s, poles = control.dlqr(ad, bd, q, r)
    nbar = _nbar(sys, lambda c_r: c_r @ np.linalg.solve(ad - bd @ k - np.eye(len(ad)), bd))
    return _lqr_design("dlqr", sys, k, nbar, s, poles, period, at)


def _nbar(sys: control.StateSpace, dc_gain: Any) -> float:
    """-1 / dc_gain(C_r) for the first output's row C_r; nan if there is no single input or output."""
    b, c = np.asarray(sys.B), np.asarray(sys.C)
    if b.shape[1] != 1 or c.shape[0] == 0:
        return math.nan
    with np.errstate(all="ignore"):
        gain = float(np.asarray(dc_gain(c[:1])).item())
    return -1.0 / gain if gain != 0.0 and math.isfinite(gain) else math.nan


def _lqr_design(
    owner: str,
    sys: control.StateSpace,
    k: Any,
    nbar: float,
    s: Any,
    poles: Any,
    dt: float | None,
    at: OperatingPoint | None,
) -> LqrDesign:
    gains = np.asarray(k)
    offsets = operating_offsets(owner, sys, at)
    return LqrDesign(
        K=gains.reshape(-1) if gains.shape[0] == 1 else gains,
        nbar=nbar,
        closed_loop_poles=np.asarray(poles),
        S=np.asarray(s),
        discrete=dt is not None,
        dt=dt,
        states=port_names(sys, "states"),
        inputs=port_names(sys, "inputs"),
        at=at,
        x_op=None if offsets is None else offsets[0],
        u_op=None if offsets is None else offsets[1],
    )


def lqr_weights(
    owner: str, q_in: Any, r_in: Any, sys: control.StateSpace, *, cartpole: bool
) -> tuple[np.ndarray, np.ndarray]:
    """Q and R checked against the system's sizes; Q defaults to the identity for a system or
    a plant, to the Control Tutorials' weights for the cart-pole's parameters."""
    n, m = np.asarray(sys.B).shape
    q: np.ndarray
    if q_in is None:
        q = DEFAULT_Q.copy() if cartpole and n == len(DEFAULT_Q) else np.eye(n)
    else:
        q = np.array(q_in, dtype=float)
    if q.shape == (n,):
        q = np.diag(q)
    if q.shape != (n, n) or not np.isfinite(q).all():
        raise ParameterError(
            f"{owner}: Q must be a finite {n}x{n} matrix or {n} diagonal weights, got shape {np.shape(q_in)}"
        )
    if not symmetric_psd(q):
        raise ParameterError(f"{owner}: Q must be symmetric positive semidefinite, got {q.tolist()}")
    r = np.array(r_in, dtype=float)
    if r.size == m and r.ndim <= 1:
        r = np.diag(r.reshape(-1))
    if (
        r.shape != (m, m)
        or not np.isfinite(r).all()
        or not symmetric_psd(r)
        or np.linalg.eigvalsh(r).min() <= 0
    ):
        expected = (
            "one finite weight > 0" if m == 1 else f"{m} weights > 0 or an {m}x{m} positive definite matrix"
        )
        raise ParameterError(f"{owner}: R = {r_in!r} is invalid: expected {expected}")
    return q, r
