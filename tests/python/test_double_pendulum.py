"""The double inverted pendulum on a cart: a URDF only, no code of its own.

Against its Lagrangian equations (double_pendulum_reference.py, integrated by
scipy here): the free response, the numerical linearization, and an LQR
designed on that linearization balancing the ODE plant.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import control
import double_pendulum_reference as ref
import numpy as np
import pytest
from double_pendulum_reference import DoublePendulumCartParams
from plant_protocol import linearize_by_steps

import blockbridge as bb
from blockbridge import plants

URDF = plants.urdf_path("double_pendulum_cart")
STATE = ("slider.q", "hinge1.q", "hinge2.q", "slider.qd", "hinge1.qd", "hinge2.qd")
P = DoublePendulumCartParams()


def _floats(text: str | None) -> list[float]:
    assert text is not None
    return [float(v) for v in text.split()]


def test_the_urdf_holds_the_references_parameters() -> None:
    """Uniform rods (COM at L/2, m L^2/12 about it), the cart's mass, the damping: read from the file."""
    robot = ET.parse(URDF).getroot()
    links = {link.get("name"): link for link in robot.findall("link")}
    joints = {joint.get("name"): joint for joint in robot.findall("joint")}

    def inertial(name: str) -> tuple[float, list[float], dict[str, float]]:
        node = links[name].find("inertial")
        assert node is not None
        mass = float(node.find("mass").get("value"))  # type: ignore[union-attr, arg-type]
        com = _floats(node.find("origin").get("xyz"))  # type: ignore[union-attr]
        tensor = {k: float(v) for k, v in node.find("inertia").attrib.items()}  # type: ignore[union-attr]
        return mass, com, tensor

    def damping(name: str) -> float:
        return float(joints[name].find("dynamics").get("damping"))  # type: ignore[union-attr, arg-type]

    assert inertial("cart")[0] == P.M and damping("slider") == P.b
    poles = (("pole1", "hinge1", P.m1, P.L1, P.d1), ("pole2", "hinge2", P.m2, P.L2, P.d2))
    for link, joint, m, length, d in poles:
        mass, com, tensor = inertial(link)
        assert mass == m and com == [0.0, 0.0, length / 2]
        assert tensor["iyy"] == pytest.approx(m * length**2 / 12, rel=1e-12)  # the swing axis
        assert damping(joint) == d
        assert _floats(joints[joint].find("axis").get("xyz")) == [0.0, 1.0, 0.0]  # type: ignore[union-attr]
    assert _floats(joints["hinge2"].find("origin").get("xyz")) == [0.0, 0.0, P.L1]  # type: ignore[union-attr]
    assert [j.get("name") for j in robot.findall("joint")] == ["slider", "hinge1", "hinge2"]


def test_the_reference_conserves_energy_and_its_jacobian_is_its_own() -> None:
    """Two checks of the hand-written equations: T + V kept without damping; the
    closed-form linearization equal to central differences of the equations."""
    undamped = P.undamped()
    t = np.linspace(0.0, 2.0, 401)
    y = ref.simulate(undamped, [0.0, 0.8, -0.5, 0.3, 0.0, 1.0], t)
    e = [ref.energy(undamped, y[:, i]) for i in range(len(t))]
    assert max(e) - min(e) < 1e-8
    a, b = ref.linearize(P)
    h = 1e-6
    f = ref.rhs(P)
    numeric = np.column_stack([(f(0.0, h * col) - f(0.0, -h * col)) / (2 * h) for col in np.eye(6)])
    np.testing.assert_allclose(a, numeric, rtol=1e-6, atol=1e-6)
    forced = (ref.rhs(P, h)(0.0, np.zeros(6)) - ref.rhs(P, -h)(0.0, np.zeros(6))) / (2 * h)
    np.testing.assert_allclose(b, forced, rtol=1e-6, atol=1e-9)


def test_ports_follow_the_urdf() -> None:
    plant = bb.UrdfPlant(URDF)
    assert tuple(plant.state_names) == STATE
    assert tuple(plant.input_names) == ("slider.effort",)  # from the <transmission>


def _free_response(x0: list[float], seconds: float, substeps: int) -> np.ndarray:
    plant = bb.UrdfPlant(URDF, dt=1e-3, substeps=substeps)
    plant.set_state(x0)
    rows = [plant.state()]
    for _ in range(round(seconds / plant.dt)):
        plant.step(0.0)
        rows.append(plant.state())
    return np.asarray(rows).T


@pytest.mark.parametrize(
    ("x0", "seconds", "tolerance"),
    [
        # Small swings about hanging down (measured: 1.6e-4 at 4 sub-steps).
        ([0.0, math.pi - 0.1, 0.05, 0.0, 0.0, 0.0], 2.0, 5e-4),
        # Large ones, the cart thrown sideways: strongly nonlinear, chaotic soon after (1.5e-3).
        ([0.0, math.pi - 1.0, 0.6, 0.5, 0.0, 0.0], 1.0, 3e-3),
        # Falling from near the upright, the upper pole turning 2.7 rad (1.5e-3).
        ([0.0, 0.05, -0.03, 0.0, 0.0, 0.0], 0.6, 3e-3),
    ],
    ids=["small", "large", "falling"],
)
def test_free_response_matches_the_lagrangian_equations(
    x0: list[float], seconds: float, tolerance: float
) -> None:
    t = np.arange(0.0, seconds + 5e-4, 1e-3)
    want = ref.simulate(P, x0, t)
    err = {n: np.abs(_free_response(x0, seconds, substeps=n)[:3] - want[:3]).max() for n in (4, 8)}
    assert err[4] < tolerance, f"max |q| error {err[4]:.2e} (m, rad)"
    # ODE's integrator is first order: twice the sub-steps, half the error.
    # The plant converges to these equations, not merely near them.
    assert 0.4 < err[8] / err[4] < 0.6, err


def _linearized() -> tuple[np.ndarray, np.ndarray]:
    return linearize_by_steps(lambda h: bb.UrdfPlant(URDF, dt=h, substeps=1), [0.0] * 6, [0.0])


def test_numerical_linearization_is_the_equations_jacobian() -> None:
    a, b = _linearized()
    want_a, want_b = ref.linearize(P)
    np.testing.assert_allclose(a, want_a, rtol=0.01, atol=1e-3)
    np.testing.assert_allclose(b[:, 0], want_b, rtol=0.01, atol=1e-4)  # one step: B[0..2] ~ B[3..5] h


def test_an_lqr_on_the_linearization_balances_the_ode_plant_from_small_angles() -> None:
    a, b = _linearized()
    k, _, _ = control.lqr(a, b, np.diag([10.0, 100.0, 100.0, 1.0, 1.0, 1.0]), 1.0)
    plant = bb.UrdfPlant(URDF, dt=1e-3, substeps=4, q0={"hinge1": 0.05, "hinge2": -0.05})
    sim = bb.Simulation(plant, dt=1e-3)
    lqr = sim.add(bb.blocks.StateFeedback(k=np.asarray(k).ravel().tolist(), states=list(STATE), output="u"))
    for name in STATE:
        sim.connect(plant.output(name), lqr.input(name))
    sim.connect(lqr.output("u"), plant.input("slider.effort"))
    result = sim.run(5.0, log=[plant.output(n) for n in STATE[:3]] + [lqr.output("u")])
    assert result.stop == "completed", result.reason
    t = result.t
    late = t >= 4.0
    for name in ("plant.hinge1.q", "plant.hinge2.q"):
        assert np.abs(result[name][late]).max() < 1e-3, name
    assert np.abs(result["plant.slider.q"][late]).max() < 0.05
    assert np.abs(result["state_feedback.u"]).max() < 100.0  # inside the URDF's effort limit
