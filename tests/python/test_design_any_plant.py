"""The PID tuner on any single-input plant, at an operating point."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import blockbridge as bb
from blockbridge import design
from blockbridge.block_ports import input_names, output_names

PENDULUM = Path(__file__).resolve().parents[1] / "data" / "urdf" / "pendulum.urdf"
# tests/data/urdf/pendulum.urdf: a 0.5 kg bob 0.4 m from the hinge, izz = 0.004 kg m^2 at the bob
MASS, ARM, IZZ, G = 0.5, 0.4, 0.004, 9.81
INERTIA = IZZ + MASS * ARM**2  # about the hinge


# the bob above the hinge, no torque
UPRIGHT = bb.OperatingPoint({"swing.q": math.pi, "swing.qd": 0.0}, {"swing.effort": 0.0})


def test_tune_pid_on_a_urdf_pendulum_balances_it_upright() -> None:
    pid = design.tune_pid(
        bb.UrdfPlant(PENDULUM),  # made hanging: the operating point, not its state, is designed at
        at=UPRIGHT,
        output="swing.q",
        impulse=0.05,
        peak_phi=0.1,
        settling_time=2.0,
        horizon=3.0,
    )
    assert (pid.measured, pid.actuated, pid.setpoint, pid.u_op) == ("swing.q", "swing.effort", math.pi, 0.0)
    assert pid.stable and pid.peak_phi <= 0.1 and pid.settling_time <= 2.0
    # the linear analysis, independently: upright, q'' = (u + m g l dq) / I; with the
    # filtered PID C = kp + ki/s + kd n s/(s + n) the closed loop's characteristic polynomial
    # is s (s + n) (s^2 - m g l / I) + ((kp + kd n) s^2 + (kp n + ki) s + ki n) / I
    a, n = MASS * G * ARM / INERTIA, pid.n
    open_loop = np.polymul([1.0, n, 0.0], [1.0, 0.0, -a])
    feedback = np.array([pid.kp + pid.kd * n, pid.kp * n + pid.ki, pid.ki * n]) / INERTIA
    roots = np.roots(np.polyadd(open_loop, feedback))
    assert np.all(roots.real < 0.0), roots
    # the ODE plant, from 0.05 rad off the upright, settles there under the tuned block
    sim = bb.Simulation(bb.UrdfPlant(PENDULUM, q0={"swing": math.pi + 0.05}))
    sim.close_loop(pid.block())
    run = sim.run(4.0)
    assert run.completed
    assert np.max(np.abs(run["swing.q"][-500:] - math.pi)) < 2e-3


def test_tune_pid_on_a_plant_names_what_is_wrong() -> None:
    plant = bb.UrdfPlant(PENDULUM)
    with pytest.raises(
        bb.ParameterError,
        match=r"pid_metrics: output = 'swing' is not an output of the system \(\['swing.q', 'swing.qd'\]\)",
    ):
        design.pid_metrics(plant, 1.0, 0.0, 0.0, at=UPRIGHT, output="swing")
    with pytest.raises(bb.ParameterError, match=r"tune_pid: at = 'tip' is invalid: at is the operating"):
        design.tune_pid(plant, at="tip", output="swing.q")


def test_tune_cascade_on_the_furuta_pendulum_holds_the_arm_and_the_pendulum() -> None:
    # the cart-pole's cascade on another plant of two degrees of freedom: the arm angle theta
    # (the outer loop, as the cart's x) around the pendulum angle alpha (the inner, as phi)
    furuta = bb.RotaryPendulum()
    rig = design.tune_cascade(
        furuta,
        at=furuta.equilibrium(fixed={"theta": 0.0, "alpha": 0.0}),  # upright at rest
        outer="theta",
        inner="alpha",
        impulse=0.05,
        force_limit=10.0,
        track_limit=1.0,
        horizon=4.0,
    )
    assert (rig.outer_output, rig.inner_output, rig.actuated, rig.setpoint) == (
        "theta",
        "alpha",
        "voltage",
        0.0,
    )
    assert rig.stable and rig.disturbance() == "an impulse of 0.05 at the input 'voltage'"
    assert rig.peak_force <= 0.8 * 10.0 and rig.peak_x <= 0.8 * 1.0 and rig.settling_time <= 3.0
    # the LQR mapping: the outer PD's gains are negative (the arm must first swing the pendulum
    # the other way), as the cart-pole's
    assert rig.outer.kp < 0.0 and rig.outer.kd < 0.0 and rig.inner.kp > 0.0
    outer, inner = rig.blocks(u_min=-10.0, u_max=10.0)
    assert input_names(outer) == ["theta"] and output_names(outer) == ["phi_ref"]
    assert input_names(inner) == ["alpha", "setpoint"] and output_names(inner) == ["voltage"]
    runs = bb.compare(lambda: rig.blocks(u_min=-10.0, u_max=10.0), lambda: bb.RotaryPendulum(alpha0=0.05))
    for name in ("linear", "ode"):
        run = runs[name]
        assert run.completed and "phi_ref" in run  # the outer loop's reference, logged
        assert abs(run["alpha"][-1]) < 1e-3 and abs(run["theta"][-1]) < 5e-3, name  # both held
    with pytest.raises(
        bb.ParameterError, match=r"name the states the loops measure: outer=\.\.\., inner=\.\.\."
    ):
        design.tune_cascade(bb.RotaryPendulum(), impulse=0.05, force_limit=10.0, track_limit=1.0)
    with pytest.raises(bb.ParameterError, match=r"an LQR on two positions and their rates; this plant has 2"):
        design.tune_cascade(
            bb.UrdfPlant(PENDULUM),
            at=UPRIGHT,
            outer="swing.q",
            inner="swing.qd",
            impulse=0.05,
            force_limit=1,
            track_limit=1,
        )
