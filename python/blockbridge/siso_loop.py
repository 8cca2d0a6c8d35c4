"""The linear loop of a PID on any single-input system, as state spaces.

The counterpart of ``closed_loop`` (the cart-pole's case-study loop) for a
``control.StateSpace`` with one input u and a measured output y:

    disturbance d --+
                    v
    PID on y --u--> [low-pass] --applied--> (+) --> plant --y-->
     ^                                                      |
     +------------------------------------------------------+

- plant: x' = A x + B (applied + d), y = C_y x (the chosen row of C);
- PID (``bb.blocks.PID`` with setpoint 0): u = kp (0 - y) + ki int(0 - y) + kd n s/(s+n) (0 - y);
- low-pass: 1/(tau s + 1), tau = 1/(2 pi lpf_hz), when lpf_hz > 0.

An impulse of J (input units times s) at the plant's input is the response
to J times B at t = 0, what the plant sees from a ``bb.impulse`` on its
actuator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np
import scipy.signal

from .closed_loop import PidGains, cascade_controller, pid_state_space
from .errors import ParameterError
from .linearization import port_names

OUTPUTS = ("y", "controller_u", "u")


@dataclass(frozen=True)
class SisoPlant:
    """u -> y of a continuous system: its A, B (one column) and the measured row C_y."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    input: str
    output: str

    @classmethod
    def of(cls, system: control.StateSpace, output: str | None = None) -> SisoPlant:
        """The system's single input to its output `output` (default: its only output)."""
        if not control.isctime(system, strict=True):
            raise ParameterError(f"expected a continuous-time system, got one with dt = {system.dt!r}")
        inputs, outputs = list(port_names(system, "inputs")), list(port_names(system, "outputs"))
        labels = list(system.output_labels)
        if len(inputs) != 1:
            raise ParameterError(f"a PID drives one input; the system has {len(inputs)}: {inputs}")
        if output is None:
            if len(outputs) != 1:
                raise ParameterError(f"give output=, the measured one of the system's outputs {outputs}")
            output = outputs[0]
        if output not in outputs and output not in labels:
            raise ParameterError(f"output = {output!r} is not an output of the system ({outputs})")
        row = outputs.index(output) if output in outputs else labels.index(output)
        output = outputs[row]
        return cls(
            np.asarray(system.A, dtype=float),
            np.asarray(system.B, dtype=float).reshape(-1, 1),
            np.asarray(system.C, dtype=float)[row : row + 1],
            inputs[0],
            output,
        )

    def transfer(self, lpf_hz: float = 0.0) -> control.TransferFunction:
        """u -> y, behind the low-pass when lpf_hz > 0."""
        num, den = scipy.signal.ss2tf(self.a, self.b, self.c, np.zeros((1, 1)))
        # round-off coefficients (|c| < 1e-10 of the largest) are zeros: a numerator led by
        # 1e-17 is badly conditioned, not a pole at infinity
        num, den = (np.trim_zeros(_cleaned(np.ravel(v)), "f") for v in (num, den))
        tf = control.minreal(control.tf(num, den), tol=1e-9, verbose=False)
        if lpf_hz > 0.0:
            tf = tf * control.tf([1.0], [_tau(lpf_hz), 1.0])
        return tf


def closed_loop(plant: SisoPlant, gains: PidGains, *, lpf_hz: float = 0.0) -> control.StateSpace:
    """The closed loop from the disturbance d at the plant input to (y, the PID's u, the applied u)."""
    ak, bk, cu, du, cf, df = _controller(gains, lpf_hz)
    a, b, c = plant.a, plant.b, plant.c
    nk = ak.shape[0]
    a_cl = np.block([[a + b @ df @ c, b @ cf], [bk @ c, ak]])
    b_cl = np.vstack([b, np.zeros((nk, 1))])
    c_cl = np.vstack([np.hstack([c, np.zeros((1, nk))]), np.hstack([du @ c, cu]), np.hstack([df @ c, cf])])
    return control.ss(a_cl, b_cl, c_cl, np.zeros((3, 1)), inputs=["d"], outputs=list(OUTPUTS))


def actuator_loop(plant: SisoPlant, gains: PidGains, *, lpf_hz: float = 0.0) -> control.StateSpace:
    """The loop broken at the plant input, L = -applied/v for a v injected there (negative feedback)."""
    ak, bk, _, _, cf, df = _controller(gains, lpf_hz)
    a, b, c = plant.a, plant.b, plant.c
    n, nk = a.shape[0], ak.shape[0]
    a_ol = np.block([[a, np.zeros((n, nk))], [bk @ c, ak]])
    b_ol = np.vstack([b, np.zeros((nk, 1))])
    return control.ss(a_ol, b_ol, -np.hstack([df @ c, cf]), np.zeros((1, 1)))


def impulse_response(loop: control.StateSpace, impulse: float, t: np.ndarray) -> np.ndarray:
    """Rows (y, controller u, applied u) of the response to an impulse of `impulse` at the plant input."""
    with np.errstate(all="ignore"):  # an unstable loop may overflow; the caller reports it
        y = np.asarray(control.impulse_response(loop, T=t, input=0).outputs).reshape(len(OUTPUTS), -1)
    return y * impulse


def _controller(
    g: PidGains, lpf_hz: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(Ak, Bk, Cu, Du, Cf, Df): xk' = Ak xk + Bk y, u = Cu xk + Du y, applied = Cf xk + Df y."""
    a, b_ry, c, d_ry = pid_state_space(g)
    b, d = b_ry[:, 1:], d_ry[:, 1:]  # the setpoint is 0: only the measurement's column
    if lpf_hz <= 0.0:
        return a, b, c, d, c, d
    tau = _tau(lpf_hz)  # f' = (u - f) / tau
    size = a.shape[0] + 1
    a_f = np.zeros((size, size))
    a_f[:-1, :-1] = a
    a_f[-1, :-1] = c[0] / tau
    a_f[-1, -1] = -1.0 / tau
    b_f = np.vstack([b, d / tau])
    c_f = np.zeros((1, size))
    c_f[0, -1] = 1.0
    return a_f, b_f, np.hstack([c, [[0.0]]]), d, c_f, np.zeros((1, 1))


def _cleaned(coefficients: np.ndarray) -> np.ndarray:
    out = np.array(coefficients, dtype=float)
    out[np.abs(out) < 1e-10 * np.abs(out).max()] = 0.0
    return out


def _tau(lpf_hz: float) -> float:
    return 1.0 / (2.0 * math.pi * lpf_hz)


# ---------------------------------------------------------------------------------------------
# A cascade on any single-input system: an outer PID on one output making the reference of an
# inner PID on another, the cart-pole's position-around-angle loop (closed_loop) for any plant
# ---------------------------------------------------------------------------------------------

CASCADE_OUTPUTS = ("outer", "inner", "controller_u", "u")


@dataclass(frozen=True)
class CascadePlant:
    """u -> (outer y, inner y) of a continuous system: A, B (one column), C (those two rows)."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    input: str
    outer: str
    inner: str

    @classmethod
    def of(cls, system: control.StateSpace, outer: str, inner: str) -> CascadePlant:
        """The system's single input to its outputs `outer` and `inner` (two different ones)."""
        rows = [SisoPlant.of(system, name) for name in (outer, inner)]
        if rows[0].output == rows[1].output:
            raise ParameterError(f"the cascade's outer and inner loops measure the same output {outer!r}")
        return cls(
            rows[0].a,
            rows[0].b,
            np.vstack([r.c for r in rows]),
            rows[0].input,
            rows[0].output,
            rows[1].output,
        )


def cascade_closed_loop(
    plant: CascadePlant, inner: PidGains, outer: PidGains, *, lpf_hz: float = 0.0
) -> control.StateSpace:
    """The closed loop from a disturbance d at the plant input to (outer y, inner y, the inner
    PID's u, the applied u); the controller is ``closed_loop``'s, block for block."""
    k = cascade_controller(inner, outer, lpf_hz)
    a, b, c = plant.a, plant.b, plant.c
    nk = k.a.shape[0]
    a_cl = np.block([[a + b @ k.d_f @ c, b @ k.c_f], [k.b @ c, k.a]])
    b_cl = np.vstack([b, np.zeros((nk, 1))])
    c_cl = np.vstack(
        [np.hstack([c, np.zeros((2, nk))]), np.hstack([k.d_u @ c, k.c_u]), np.hstack([k.d_f @ c, k.c_f])]
    )
    return control.ss(a_cl, b_cl, c_cl, np.zeros((4, 1)), inputs=["d"], outputs=list(CASCADE_OUTPUTS))


def cascade_actuator_loop(
    plant: CascadePlant, inner: PidGains, outer: PidGains, *, lpf_hz: float = 0.0
) -> control.StateSpace:
    """The cascade broken at the plant input, L = -applied/v for a v injected there."""
    k = cascade_controller(inner, outer, lpf_hz)
    a, b, c = plant.a, plant.b, plant.c
    n, nk = a.shape[0], k.a.shape[0]
    a_ol = np.block([[a, np.zeros((n, nk))], [k.b @ c, k.a]])
    b_ol = np.vstack([b, np.zeros((nk, 1))])
    return control.ss(a_ol, b_ol, -np.hstack([k.d_f @ c, k.c_f]), np.zeros((1, 1)))


def cascade_impulse_response(loop: control.StateSpace, impulse: float, t: np.ndarray) -> np.ndarray:
    """Rows (outer y, inner y, controller u, applied u) of the response to an impulse at the input."""
    with np.errstate(all="ignore"):  # an unstable loop may overflow; the caller reports it
        y = np.asarray(control.impulse_response(loop, T=t, input=0).outputs).reshape(len(CASCADE_OUTPUTS), -1)
    return y * impulse
