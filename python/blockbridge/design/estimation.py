"""State estimation: a Luenberger observer or a steady-state Kalman filter (``observer``)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import control
import numpy as np

from .. import blocks
from .._core import ParameterError
from ..linearization import port_names
from .generated import GeneratesC
from .state_feedback import DEFAULT_Q, lqr
from .targets import Designable, check_positive, is_cartpole, linear_system, operating_offsets, symmetric_psd

if TYPE_CHECKING:
    from ..operating_point import OperatingPoint

OBSERVER_INPUTS = ("force", "x", "phi")  # the cart-pole's: its input, then the measured outputs
OBSERVER_OUTPUTS = ("x_hat", "x_dot_hat", "phi_hat", "phi_dot_hat")  # each state's name + "_hat"

# ---------------------------------------------------------------------------------------------
# Observer: the full state from the measured outputs (the cart-pole: x and phi)
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class ObserverDesign(GeneratesC):
    """A discrete predictor observer x_hat[k+1] = A_d x_hat + B_d u + L_d (y - C x_hat), y = (x, phi).

    As a block (``bb.blocks.StateSpace``): state x_hat, inputs (force, x,
    phi), outputs the four estimates; A = A_d - L_d C, B = [B_d, L_d],
    C = I, D = 0 (no direct feedthrough, so a state feedback on the estimates
    closes no algebraic loop). Designed on a system with n states, m inputs
    and p outputs: inputs (its inputs, then its outputs), outputs the n
    estimates, L n x p.

    Attributes:
        L: the continuous gain (4x2): eig(A - L C) = ``poles``.
        Ld: the discrete gain (4x2) the block uses.
        poles: continuous observer poles (rad/s).
        discrete_poles: eig(A_d - L_d C).
        A, B, C, D: the block's matrices (4x4, 4x3, 4x4, 4x3; n x n, n x (m+p), n x n, n x (m+p)).
        dt: sample time, s. inputs, outputs, name: the block's port names and name.
        method: "place" or "kalman".
        at: the operating point designed at (None: the origin). About it the observer
            estimates x itself, fed u and y: it runs on u - u* and y - y* (y* = C x*), which
            adds the constant ``offset`` = (I - A_d) x* - B_d u* to the block's update.
        x_op, offset: x* and that constant (None without ``at``).
    """

    L: np.ndarray
    Ld: np.ndarray
    poles: np.ndarray
    discrete_poles: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt: float
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    name: str
    method: str
    at: OperatingPoint | None = None
    x_op: np.ndarray | None = None
    offset: np.ndarray | None = None

    def block(self, x0: Sequence[float] | None = None, **kwargs: Any) -> Any:
        """``bb.blocks.StateSpace`` of this observer; x0: the initial estimate (default zeros,
        or x* when designed at an operating point)."""
        start = self.x_op if x0 is None else x0
        if self.offset is not None:
            kwargs = {"offset": [float(v) for v in self.offset], **kwargs}
        options = {
            "x0": None if start is None else [float(v) for v in start],
            "sample_time": self.dt,
            "name": self.name,
            **kwargs,
        }
        return blocks.StateSpace(
            self.A.tolist(),
            self.B.tolist(),
            self.C.tolist(),
            self.D.tolist(),
            inputs=list(self.inputs),
            outputs=list(self.outputs),
            **options,
        )



def observer(
    params: Designable = None,
    *,
    poles: Sequence[complex] | None = None,
    kalman: tuple[Any, Any] | None = None,
    dt: float = 1e-3,
    name: str = "observer",
    outputs: Sequence[str] | None = None,
    at: OperatingPoint | None = None,
) -> ObserverDesign:
    """An observer of the state from the measured outputs (see :class:`ObserverDesign`):
    on the cart-pole, of (x, x_dot, phi, phi_dot) from x and phi; on a continuous
    ``control.StateSpace``, of its states from its outputs (C) and inputs.

    Pole placement (the default): continuous poles ``poles`` (n, Re < 0,
    complex ones in conjugate pairs, none repeated more often than there are
    outputs); default: 4x and 6x the real parts of the default LQR's
    closed-loop poles (:func:`lqr` with its default Q), i.e. 4-6 times faster
    than the loop they serve (about -19, -29, -34, -51 rad/s for the default
    cart-pole). L by control.place on (A, C); L_d by control.place on
    (A_d, C) with the poles mapped to exp(p dt), so the estimation error
    decays as designed, sample by sample.

    Kalman (``kalman=(Qn, Rn)``): steady-state gains. Qn is the process-noise
    intensity, m x m (noise on the inputs, G = B; the cart-pole: 1x1, on the
    force) or n x n (on each state, G = I); Rn the p x p intensity of the
    sensor noise (the cart-pole: 2x2, x and phi). L by control.lqe; L_d by
    control.dlqe on the discretized model with the usual sampled
    covariances Qn dt and Rn / dt.

    Args:
        params: a continuous ``control.StateSpace``, any plant (linearized at ``at``), or
            CartPoleParams, a bb.CartPole, or None (the cart-pole's defaults).
        dt: the observer's sample time, s (> 0).
        at: the operating point (``plant.equilibrium(...)``): linearized there, the block
            estimates x (not x - x*) from u and y.
        name, outputs: the block's name and its n output port names (default:
            each state's name + "_hat", "x_hat", ... so they do not collide
            with the plant's in logs).
    """
    check_positive("observer", dt=dt)
    if poles is not None and kalman is not None:
        raise ParameterError("observer: give poles or kalman, not both")
    sys = linear_system("observer", params, continuous=True, at=at)
    states = port_names(sys, "states")
    out_names = _port_names(tuple(f"{s}_hat" for s in states) if outputs is None else outputs, len(states))
    if not isinstance(name, str) or not name:
        raise ParameterError(f"observer: name must be a non-empty string, got {name!r}")
    a, b, c = (np.asarray(m) for m in (sys.A, sys.B, sys.C))
    sysd = control.sample_system(sys, dt, method="zoh")
    ad, bd = np.asarray(sysd.A), np.asarray(sysd.B)
    if kalman is None:
        want = _observer_poles(sys, poles, len(states), is_cartpole(params))
        gain = _place(a, c, want, "poles")
        gain_d = _place(ad, c, np.exp(want * dt), "poles (mapped to exp(p dt))")
        method = "place"
    else:
        gain, gain_d = _kalman(a, b, c, ad, kalman, dt)
        method = "kalman"
    offsets = operating_offsets("observer", sys, at)
    offset = None if offsets is None else (np.eye(len(ad)) - ad) @ offsets[0] - bd @ offsets[1]
    return ObserverDesign(
        L=gain,
        Ld=gain_d,
        poles=np.linalg.eigvals(a - gain @ c),
        discrete_poles=np.linalg.eigvals(ad - gain_d @ c),
        A=ad - gain_d @ c,
        B=np.hstack([bd, gain_d]),
        C=np.eye(len(states)),
        D=np.zeros((len(states), b.shape[1] + c.shape[0])),
        dt=float(dt),
        inputs=(*port_names(sys, "inputs"), *port_names(sys, "outputs")),
        outputs=out_names,
        name=name,
        method=method,
        at=at,
        x_op=None if offsets is None else offsets[0],
        offset=offset,
    )


def _observer_poles(
    sys: control.StateSpace, poles: Sequence[complex] | None, n: int, cartpole: bool
) -> np.ndarray:
    if poles is None:
        # sorted, a conjugate pair's two equal real parts are neighbours: 4x and 6x them keeps
        # the observer poles real and distinct
        sigma = np.sort(lqr(sys, DEFAULT_Q if cartpole else None).closed_loop_poles.real)
        return (sigma * np.resize([4.0, 6.0], n)).astype(complex)
    want = np.asarray(poles, dtype=complex).reshape(-1)
    if want.size != n or not np.isfinite(want).all() or not np.all(want.real < 0.0):
        raise ParameterError(f"observer: poles = {poles!r} is invalid: expected {n} finite poles with Re < 0")
    if not np.allclose(np.sort_complex(want), np.sort_complex(want.conj())):
        raise ParameterError(f"observer: poles = {poles!r}: complex poles must come in conjugate pairs")
    return want


def _place(a: np.ndarray, c: np.ndarray, poles: np.ndarray, what: str) -> np.ndarray:
    """Observer gain by duality: place(A^T, C^T, poles)^T."""
    try:
        return np.asarray(control.place(a.T, c.T, poles)).T
    except ValueError as err:  # e.g. a pole repeated more often than there are outputs
        raise ParameterError(f"observer: cannot place {what} {np.round(poles, 6).tolist()}: {err}") from err


def _kalman(
    a: np.ndarray, b: np.ndarray, c: np.ndarray, ad: np.ndarray, kalman: tuple[Any, Any], dt: float
) -> tuple[np.ndarray, np.ndarray]:
    try:
        qn_in, rn_in = kalman
    except (TypeError, ValueError) as err:
        raise ParameterError(f"observer: kalman must be a pair (Qn, Rn), got {kalman!r}") from err
    n, m, p = a.shape[0], b.shape[1], c.shape[0]
    qn, rn = np.array(qn_in, dtype=float), np.array(rn_in, dtype=float)
    if m != n and qn.size == m * m:  # noise on the inputs (the cart-pole: the force): G = B
        qn = qn.reshape(m, m)
        if not (np.isfinite(qn).all() and symmetric_psd(qn)):
            raise ParameterError(
                f"observer: kalman Qn = {qn_in!r} must be >= 0 (symmetric positive semidefinite)"
            )
        qn = b @ qn @ b.T
    elif qn.shape != (n, n):
        raise ParameterError(
            f"observer: kalman Qn must be {m}x{m} (input noise) or {n}x{n} (state noise), "
            f"got shape {qn.shape}"
        )
    if rn.shape != (p, p):
        raise ParameterError(
            f"observer: kalman Rn must be {p}x{p} (the measured outputs' noise), got shape {rn.shape}"
        )
    for label, m in (("Qn", qn), ("Rn", rn)):
        if not (np.isfinite(m).all() and symmetric_psd(m)):
            raise ParameterError(f"observer: kalman {label} must be symmetric positive semidefinite")
    if np.linalg.eigvalsh(rn).min() <= 0.0:
        raise ParameterError("observer: kalman Rn must be positive definite")
    # python-control wants exactly symmetric matrices (G Q G^T rounds asymmetrically): noise on
    # the states with G = I and the symmetrized covariance, the same filter.
    qn, rn, g = (qn + qn.T) / 2, (rn + rn.T) / 2, np.eye(n)
    gain = np.asarray(control.lqe(a, g, c, qn, rn)[0])
    # w held over a sample adds about Qn dt of covariance; v averaged over one, Rn / dt
    gain_d = np.asarray(control.dlqe(ad, g, c, qn * dt, rn / dt)[0])
    return gain, gain_d


def _port_names(names: Sequence[str], n: int) -> tuple[str, ...]:
    out = tuple(names) if not isinstance(names, str) else (names,)
    if len(out) != n or len(set(out)) != n or not all(isinstance(v, str) and v for v in out):
        raise ParameterError(f"observer: outputs must be {n} distinct non-empty names, got {names!r}")
    return out
