"""The Python PID and LQR of examples/ against the C++ blocks, and mixed diagrams."""

from __future__ import annotations

import numpy as np
import pytest

import blockbridge as bb
from conftest import load_example

pid_example = load_example("python_pid")
lqr_example = load_example("python_lqr")


def case_study_plant() -> bb.CartPole:
    # With the 20 Hz low-pass and a 30 N limit the pendulum falls: the two
    # controllers are compared all the way regardless (no phi limit).
    return bb.CartPole(
        phi0=0.1,
        force_limit=40.0,
        phi_limit=np.inf,
        disturbances=[bb.impulse(1.0, 0.5), bb.impulse(3.0, -0.3, at="cart")],
    )


def run_with(controller: bb.Block | bb.NativeBlock, lpf_hz: float | None) -> bb.Result:
    plant = case_study_plant()
    sim = bb.Simulation(plant)
    sim.add(controller)
    sim.connect(plant.output("phi"), controller.input("phi"))
    if lpf_hz is None:
        sim.connect(controller.output("force"), plant.input("force"))
    else:
        lpf = sim.add(bb.blocks.LowPass(lpf_hz))
        sim.connect(controller.output("force"), lpf.input("u"))
        sim.connect(lpf.output("y"), plant.input("force"))
    return sim.run(5.0)


@pytest.mark.parametrize("lpf_hz", [None, 20.0])
def test_python_pid_equals_the_cpp_pid(lpf_hz: float | None) -> None:
    gains = {"kp": 100.0, "ki": 20.0, "kd": 20.0, "n": 80.0, "u_min": -30.0, "u_max": 30.0}
    cpp = run_with(bb.blocks.PID(**gains), lpf_hz)
    py = run_with(pid_example.PythonPID(**gains), lpf_hz)
    assert cpp.completed and py.completed
    assert np.abs(cpp["force"]).max() == pytest.approx(30.0)  # the limits and anti-windup were exercised
    for name in ("x", "x_dot", "phi", "phi_dot", "force"):
        np.testing.assert_allclose(py[name], cpp[name], rtol=0, atol=1e-12, err_msg=name)


def test_python_pid_at_its_own_sample_time_equals_the_cpp_pid() -> None:
    cpp = run_with(bb.blocks.PID(kp=100.0, ki=20.0, kd=20.0, sample_time=0.005), None)
    py = run_with(pid_example.PythonPID(kp=100.0, ki=20.0, kd=20.0, sample_time=0.005), None)
    np.testing.assert_allclose(py["phi"], cpp["phi"], rtol=0, atol=1e-12)
    assert np.all(cpp["force"][1:5] == cpp["force"][0])  # held between hits


def test_python_lqr_equals_the_cpp_state_feedback() -> None:
    results = []
    for controller in (
        bb.blocks.StateFeedback(lqr_example.TUTORIAL_K, nbar=-70.7107, reference=0.2),
        lqr_example.PythonLQR(lqr_example.TUTORIAL_K, nbar=-70.7107, reference=0.2),
    ):
        sim = bb.Simulation(bb.CartPole(phi0=0.05, disturbances=[bb.impulse(3.0, 0.2, at="cart")]))
        sim.close_loop(controller)
        results.append(sim.run(6.0))
    cpp, py = results
    for name in ("x", "phi", "force"):
        np.testing.assert_allclose(py[name], cpp[name], rtol=0, atol=1e-12, err_msg=name)
    # Nbar = -70.7107 tracks the cart reference of 0.2 m (CTMS sign convention).
    assert cpp["x"][-1] == pytest.approx(0.2, abs=5e-3)


def test_mixed_cpp_and_python_blocks_in_one_diagram() -> None:
    """C++ PID -> Python gain-and-record -> C++ saturation -> plant."""
    seen: list[float] = []

    class Halve(bb.Block):
        def __init__(self) -> None:
            super().__init__(inputs={"u": 1}, outputs={"y": 1})

        def outputs(self, ctx: bb.Context, u: dict, y: dict) -> None:
            y["y"][0] = 0.5 * u["u"][0]
            seen.append(float(u["u"][0]))

    plant = bb.CartPole(phi0=0.1)
    sim = bb.Simulation(plant)
    pid = sim.add(bb.blocks.PID(kp=200.0, ki=40.0, kd=40.0))
    halve = sim.add(Halve())
    sat = sim.add(bb.blocks.Saturation(-8.0, 8.0))
    sim.connect(plant.output("phi"), pid.input("phi"))
    sim.connect(pid.output("force"), halve.input("u"))
    sim.connect(halve.output("y"), sat.input("u"))
    sim.connect(sat.output("y"), plant.input("force"))
    sim.log(pid.output("force"), "pid_force")
    result = sim.run(5.0)
    assert sim.execution_order() == ["plant", "pid", "halve", "saturation"]
    np.testing.assert_array_equal(seen, result["pid_force"])  # the Python block saw the C++ output
    np.testing.assert_array_equal(result["force"], np.clip(0.5 * result["pid_force"], -8, 8))
    assert result.completed and abs(result["phi"][-1]) < 1e-2


def test_same_controller_block_class_on_two_plants() -> None:
    """One controller class, two plants with different masses: different, finite runs."""
    finals = []
    for mass in (0.2, 0.3):
        sim = bb.Simulation(bb.CartPole(m=mass, phi0=0.1))
        sim.close_loop(pid_example.PythonPID(kp=100.0, ki=20.0, kd=20.0))
        finals.append(sim.run(3.0)["phi"])
    assert not np.array_equal(finals[0], finals[1])
    assert all(abs(f[-1]) < 1e-2 for f in finals)
