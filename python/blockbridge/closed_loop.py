"""The linear loop of the cart-pole with the built-in PID blocks, as state spaces.

The loop is the case study's diagram, block for block, in continuous time:

    outer PID on x (optional) --r--> inner 2-DOF PID on phi --u--> [low-pass] --force--> plant

- plant: models.linearize (states x, x_dot, phi, phi_dot), with two disturbance
  inputs: a force on the cart ("cart", the column B) and a horizontal force at
  the pendulum tip ("tip", models.tip_force_input);
- inner PID (``bb.blocks.PID``): u = kp (b r - phi) + ki int(r - phi) + kd n s/(s+n) (c r - phi);
- outer PID on e = 0 - x: r = kp_o (b_o 0 - x) + ki_o int(e) + kd_o n_o s/(s+n_o) (c_o 0 - x),
  or r = 0 without one (the seed paper's angle-only loop);
- low-pass: 1/(tau s + 1), tau = 1/(2 pi lpf_hz), when lpf_hz > 0.

A disturbance impulse of J N*s is the response to J times its input column at
t = 0, what the plant sees from ``bb.impulse(t, J, at=...)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np

from . import models
from .models import ParamsLike

DISTURBANCE_INPUTS = ("cart", "tip")
OUTPUTS = ("x", "phi", "controller_force", "force")


@dataclass(frozen=True)
class PidGains:
    """The gains of one ``bb.blocks.PID``: kp, ki, kd, the filter n (rad/s), setpoint weights b, c."""

    kp: float
    ki: float
    kd: float
    n: float = 100.0
    b: float = 1.0
    c: float = 1.0


@dataclass(frozen=True)
class Response:
    """An impulse response of the closed loop: time (s), x (m), phi (rad), forces (N)."""

    t: np.ndarray
    x: np.ndarray
    phi: np.ndarray
    controller_force: np.ndarray
    force: np.ndarray


@dataclass(frozen=True)
class CascadeController:
    """xk' = Ak xk + Bk y, u = Cu xk + Du y (before the low-pass), force = Cf xk + Df y; y = (x, phi)."""

    a: np.ndarray
    b: np.ndarray
    c_u: np.ndarray
    d_u: np.ndarray
    c_f: np.ndarray
    d_f: np.ndarray


def closed_loop(
    params: ParamsLike, inner: PidGains, outer: PidGains | None = None, *, lpf_hz: float = 0.0
) -> control.StateSpace:
    """The closed loop: inputs ("cart", "tip") forces in N, outputs (x, phi, the controller's
    force before the low-pass, the force on the cart). States: the plant's 4, then the controller's."""
    p = models.params_of(params)
    a, b, c = _plant(p)
    k = cascade_controller(inner, outer, lpf_hz)
    nk = k.a.shape[0]
    a_cl = np.block([[a + b @ k.d_f @ c, b @ k.c_f], [k.b @ c, k.a]])
    b_cl = np.zeros((4 + nk, 2))
    b_cl[:4, 0] = b[:, 0]
    b_cl[:4, 1] = models.tip_force_input(p)[:, 0]
    c_cl = np.vstack(
        [
            np.hstack([c, np.zeros((2, nk))]),
            np.hstack([k.d_u @ c, k.c_u]),
            np.hstack([k.d_f @ c, k.c_f]),
        ]
    )
    return control.ss(
        a_cl, b_cl, c_cl, np.zeros((4, 2)), inputs=list(DISTURBANCE_INPUTS), outputs=list(OUTPUTS)
    )


def actuator_loop(
    params: ParamsLike, inner: PidGains, outer: PidGains | None = None, *, lpf_hz: float = 0.0
) -> control.StateSpace:
    """The loop broken at the force into the plant, L(s) = -force(s)/v(s) for a force v injected
    there (negative feedback, the convention of margins.loop_margins)."""
    a, b, c = _plant(models.params_of(params))
    k = cascade_controller(inner, outer, lpf_hz)
    nk = k.a.shape[0]
    a_ol = np.block([[a, np.zeros((4, nk))], [k.b @ c, k.a]])
    b_ol = np.vstack([b, np.zeros((nk, 1))])
    c_ol = -np.hstack([k.d_f @ c, k.c_f])
    return control.ss(a_ol, b_ol, c_ol, np.zeros((1, 1)))


def impulse_response(loop: control.StateSpace, impulse: float, at: str, t: np.ndarray) -> Response:
    """The closed loop's response to an impulse of ``impulse`` N*s at ``at`` ("cart" or "tip")."""
    column = DISTURBANCE_INPUTS.index(at)
    with np.errstate(all="ignore"):  # an unstable loop may overflow; the caller reports it
        y = np.asarray(control.impulse_response(loop, T=t, input=column).outputs).reshape(len(OUTPUTS), -1)
    y = y * impulse
    return Response(t=t, x=y[0], phi=y[1], controller_force=y[2], force=y[3])


def poles(loop: control.StateSpace) -> np.ndarray:
    """eig of the loop's A."""
    return np.linalg.eigvals(np.asarray(loop.A))


def _plant(p: models.CartPoleParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    lin = models.linearize(p)
    return np.asarray(lin.A), np.asarray(lin.B), np.asarray(lin.C)  # C: (x, phi)


def pid_state_space(g: PidGains) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One PID as a state space from (r, y) to u. States: [integral of r - y] (only if ki != 0),
    then the derivative filter w' = -n w + (c r - y), so kd n s/(s+n) e_d = kd n (e_d - n w)."""
    with_integral = g.ki != 0.0
    ns = 2 if with_integral else 1
    a, b = np.zeros((ns, ns)), np.zeros((ns, 2))
    c, d = np.zeros((1, ns)), np.array([[g.kp * g.b + g.kd * g.n * g.c, -g.kp - g.kd * g.n]])
    if with_integral:
        b[0] = (1.0, -1.0)
        c[0, 0] = g.ki
    a[-1, -1] = -g.n
    b[-1] = (g.c, -1.0)
    c[0, -1] = -g.kd * g.n * g.n
    return a, b, c, d


def cascade_controller(inner: PidGains, outer: PidGains | None, lpf_hz: float) -> CascadeController:
    """The controller from y = (x, phi) to the force: outer PID (r from x), inner PID, low-pass;
    for any plant y = (the outer loop's measurement, the inner loop's) (``siso_loop``)."""
    ai, bi, ci, di = pid_state_space(inner)  # inputs (r, phi)
    if outer is None:
        ao, bo, co, do = np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), np.zeros((1, 2))
    else:
        ao, bo_ry, co, do_ry = pid_state_space(outer)  # inputs (0, x): only its y column is used
        bo = np.column_stack([bo_ry[:, 1], np.zeros(len(ao))])
        do = np.array([[do_ry[0, 1], 0.0]])
    no, ni = ao.shape[0], ai.shape[0]
    phi_pick = np.array([[0.0, 1.0]])
    # inner: xi' = ai xi + bi[:,0] r + bi[:,1] phi, r = co xo + do y
    a = np.zeros((no + ni, no + ni))
    a[:no, :no] = ao
    a[no:, :no] = bi[:, :1] @ co
    a[no:, no:] = ai
    b = np.vstack([bo, bi[:, :1] @ do + bi[:, 1:] @ phi_pick])
    c_u = np.hstack([di[:, :1] @ co, ci])
    d_u = di[:, :1] @ do + di[:, 1:] @ phi_pick
    if lpf_hz <= 0.0:
        return CascadeController(a, b, c_u, d_u, c_u, d_u)
    tau = 1.0 / (2.0 * math.pi * lpf_hz)  # f' = (u - f) / tau
    size = a.shape[0] + 1
    a_f = np.zeros((size, size))
    a_f[:-1, :-1] = a
    a_f[-1, :-1] = c_u[0] / tau
    a_f[-1, -1] = -1.0 / tau
    b_f = np.vstack([b, d_u / tau])
    c_f = np.zeros((1, size))
    c_f[0, -1] = 1.0
    return CascadeController(a_f, b_f, np.hstack([c_u, [[0.0]]]), d_u, c_f, np.zeros((1, 2)))
