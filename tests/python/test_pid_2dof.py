"""bb.blocks.PID's setpoint weights against the textbook 2-DOF PID, and why a cascade needs them.

Textbook (Astrom & Hagglund, "Advanced PID Control", sec. 3.4; Simulink's PID block):
    u = kp (b r - y) + ki int(r - y) + kd n s/(s + n) (c r - y),
integrated here independently with scipy.signal.lsim on fine steps.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.signal

import blockbridge as bb

DT = 1e-4
T = np.arange(0, 2.0 + DT / 2, DT)


def reference(t: np.ndarray) -> np.ndarray:
    return np.where(t >= 0.5, 1.0, 0.0) + 0.3 * np.sin(3.0 * t)  # a step and a sine


def measurement(t: np.ndarray) -> np.ndarray:
    return 0.4 * np.sin(5.0 * t + 0.2) + 0.1 * t


def textbook(kp: float, ki: float, kd: float, n: float, b: float, c: float) -> np.ndarray:
    """The continuous law; the block starts as if its inputs had been constant before t = 0 (no
    derivative kick), i.e. the filter w = e_d/(s + n) starts at rest at w(0) = e_d(0)/n."""
    r, y = reference(T), measurement(T)
    e_d = c * r - y
    integral = scipy.signal.lsim(([ki], [1.0, 0.0]), r - y, T)[1]
    w = scipy.signal.lsim(([[-n]], [[1.0]], [[1.0]], [[0.0]]), e_d, T, X0=[e_d[0] / n])[1]
    return kp * (b * r - y) + integral + kd * n * (e_d - n * w)


class Signals(bb.Block):
    def __init__(self) -> None:
        super().__init__(outputs={"r": 1, "y": 1}, name="signals")

    def outputs(self, ctx: bb.Context, u: dict, y: dict) -> None:
        y["r"][0] = reference(np.array(ctx.t)).item()
        y["y"][0] = measurement(np.array(ctx.t)).item()


def block_output(**options: float) -> np.ndarray:
    sim = bb.Simulation(dt=DT)
    src = sim.add(Signals())
    pid = sim.add(bb.blocks.PID(setpoint_input=True, input="y", output="u", **options))
    sim.connect(src.output("r"), pid.input("setpoint"))
    sim.connect(src.output("y"), pid.input("y"))
    return sim.run(T[-1], log=[pid.output("u")])["pid.u"]


@pytest.mark.parametrize(("b", "c"), [(1.0, 1.0), (0.5, 0.0), (0.0, 0.0), (1.0, 0.0), (0.7, 0.3)])
def test_the_block_is_the_textbook_two_degree_of_freedom_pid(b: float, c: float) -> None:
    gains = {"kp": 2.0, "ki": 3.0, "kd": 0.5, "n": 40.0}
    u = block_output(b=b, c=c, **gains)
    want = textbook(b=b, c=c, **gains)
    step = np.flatnonzero(T >= 0.5)[0]
    smooth = np.abs(T - 0.5) > 0.1  # away from the step the discretization error is O(dt)
    np.testing.assert_allclose(u[smooth], want[smooth], atol=5e-3)
    # at the step the output jumps by kp b + kd n c / (1 + n dt) (the backward-Euler filter)
    jump = u[step] - u[step - 1]
    assert jump == pytest.approx(2.0 * b + 0.5 * 40.0 * c / (1 + 40.0 * DT), abs=0.01)


def test_b_and_c_of_one_are_the_one_degree_of_freedom_pid() -> None:
    gains = {"kp": 2.0, "ki": 3.0, "kd": 0.5, "n": 40.0}
    np.testing.assert_array_equal(block_output(**gains), block_output(b=1.0, c=1.0, **gains))


def test_bad_weights_are_named() -> None:
    with pytest.raises(bb.ParameterError, match=r"'c'"):
        bb.blocks.PID(kp=1.0, c=math.nan)


def cascade_peak_force(c: float) -> tuple[float, bool]:
    """A position loop on x feeding the angle PID's setpoint (the case-study cascade's gains),
    after a cart impulse, with the derivative on the error (c = 1) or on the measurement (c = 0)."""
    plant = bb.CartPole(disturbances=[bb.impulse(0.5, 0.2, at="cart")])
    sim = bb.Simulation(plant)
    outer = sim.add(bb.blocks.PID(kp=-0.45, kd=-0.29, input="x", output="phi_ref", name="position"))
    inner = sim.add(bb.blocks.PID(kp=52.4, ki=2.6, kd=10.3, c=c, setpoint_input=True, name="angle"))
    sim.connect(plant.output("x"), outer.input("x"))
    sim.connect(outer.output("phi_ref"), inner.input("setpoint"))
    sim.connect(plant.output("phi"), inner.input("phi"))
    sim.connect(inner.output("force"), plant.input("force"))
    result = sim.run(3.0, log=[inner.output("force")])
    return float(np.abs(result["angle.force"]).max()), result.completed


def test_derivative_on_measurement_keeps_a_cascade_from_asking_spikes_of_force() -> None:
    # The outer loop's derivative of x makes phi_ref jump with the cart velocity; differentiated
    # again by the inner loop that asks kd n times the jump at once.
    (on_error, kept_up), (on_measurement, balanced) = cascade_peak_force(1.0), cascade_peak_force(0.0)
    assert balanced and on_measurement < 10.0
    assert on_error > 5 * on_measurement
    assert not kept_up  # those spikes (thousands of N) throw the pendulum past its limit
