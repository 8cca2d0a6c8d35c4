"""bb.compare on any plant: its linear model at an operating point beside the ODE plant."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import blockbridge as bb
from blockbridge import linearization, models
from blockbridge.linear_model_plant import LinearModelPlant, disturbance_column, linear_model_plant

PENDULUM = Path(__file__).resolve().parents[1] / "data" / "urdf" / "pendulum.urdf"
# tests/data/urdf/pendulum.urdf: a 0.5 kg bob 0.4 m from the hinge, izz = 0.004 kg m^2 at the bob
MASS, ARM, IZZ, G = 0.5, 0.4, 0.004, 9.81
INERTIA = IZZ + MASS * ARM**2  # about the hinge
HELD = math.pi / 6  # the operating point: held 30 degrees out by a constant torque
TRIM = MASS * G * ARM * math.sin(HELD)  # the torque that holds it there


class Point:
    """An operating point as design functions take one (state() and input())."""

    def __init__(self, x: list[float], u: list[float]) -> None:
        self.x, self.u = np.array(x), np.array(u)

    def state(self) -> np.ndarray:
        return self.x

    def input(self) -> np.ndarray:
        return self.u


HELD_POINT = Point([HELD, 0.0], [TRIM])


class Hold(bb.Block):
    """The trim torque, whatever the state."""

    def __init__(self) -> None:
        super().__init__(outputs={"swing.effort": 1}, name="controller")

    def outputs(self, ctx: bb.Context, u: dict, y: dict) -> None:
        y["swing.effort"][0] = TRIM


def pendulum(q0: float) -> bb.UrdfPlant:
    return bb.UrdfPlant(PENDULUM, q0={"swing": q0})


def test_the_linear_model_of_a_urdf_pendulum_has_its_ports_and_the_analytic_slopes() -> None:
    linear = linear_model_plant(pendulum(HELD), HELD_POINT)
    assert isinstance(linear, LinearModelPlant)
    assert linear.state_names == ("swing.q", "swing.qd") and linear.input_names == ("swing.effort",)
    assert bb.block_ports.output_names(linear) == ["swing.q", "swing.qd"]
    # q'' = (u - m g l sin q) / I about the hinge: d/dq = -m g l cos(q*) / I, d/du = 1 / I
    # (to the ODE step's first-order error at 1 ms)
    assert linear.a[1, 0] == pytest.approx(-MASS * G * ARM * math.cos(HELD) / INERTIA, rel=2e-3)
    assert linear.b[1, 0] == pytest.approx(1.0 / INERTIA, rel=2e-3)
    # the model linearizes back to itself: it follows the plant protocol
    again = models.linearize_plant(linear, [HELD, 0.0], [TRIM])
    np.testing.assert_allclose(again.A, linear.a, atol=1e-6)
    assert linearization.port_names(again, "states") == ("swing.q", "swing.qd")


def test_at_the_operating_point_the_linear_model_outputs_it_and_the_ode_plant_stays() -> None:
    runs = bb.compare(Hold, lambda: pendulum(HELD), at=HELD_POINT, duration=1.0)
    # the URDF plant's nonlinear model (Pinocchio) is the third run
    assert list(runs.results) == ["linear", "nonlinear", "ode"] and not runs.stopped
    linear, ode = runs["linear"], runs["ode"]
    # x* itself, to the drift the model keeps from the plant: one ODE step from the trim moves
    # it by ~6e-10 rad/s (the trim torque's round-off), which the model follows
    np.testing.assert_allclose(linear["swing.q"], HELD, rtol=0, atol=1e-6)
    np.testing.assert_allclose(linear["swing.qd"], 0.0, rtol=0, atol=1e-6)
    assert np.max(np.abs(ode["swing.q"] - HELD)) < 1e-6  # the trim torque holds the physics there
    # with no drift (an exact equilibrium) the model's output at rest is x* exactly
    model = linear_model_plant(pendulum(HELD), HELD_POINT)
    system = models.linearize_plant(pendulum(HELD), [HELD, 0.0], [TRIM])
    exact = LinearModelPlant(system, dt=1e-3, x_op=[HELD, 0.0], u_op=[TRIM])
    still = bb.compare(Hold, plants={"exact": exact}, duration=0.2)["exact"]
    assert np.all(still["swing.q"] == HELD) and np.all(still["swing.qd"] == 0.0)
    assert abs(model.drift[1]) < 1e-6  # the drift at the trim is the plant's residual


def test_the_linear_model_agrees_with_the_ode_plant_to_first_order_in_the_disturbance() -> None:
    # An initial offset d from the held pose, the trim torque held: the runs part as d^2
    # (what the linear model leaves out), so the difference relative to d halves with d.
    def relative(d: float) -> float:
        runs = bb.compare(Hold, lambda: pendulum(HELD + d), at=HELD_POINT, duration=1.0)
        swing = np.max(np.abs(runs["ode"]["swing.q"] - HELD))
        assert swing == pytest.approx(d, rel=0.05)  # it oscillates about the held pose
        return runs.difference("linear", "ode", "swing.q") / d

    small, large = relative(0.01), relative(0.02)
    assert small < 5e-3
    assert large / small == pytest.approx(2.0, rel=0.1)


def test_compare_takes_further_model_plants_as_more_entries() -> None:
    # one more model-only plant with the plant's port names (here a second linear model,
    # about the hanging pose) is one more run, with no special case
    hanging = linear_model_plant(pendulum(HELD), Point([0.0, 0.0], [0.0]), name="hanging")
    runs = bb.compare(
        Hold,
        lambda: pendulum(HELD),
        at=HELD_POINT,
        plants={"linear": "linear", "hanging": hanging, "ode": "ode"},
        duration=0.5,
    )
    assert list(runs.results) == ["linear", "hanging", "ode"]
    # about the hanging pose the trim torque is not a trim: that model leaves the held pose
    assert runs.difference("hanging", "ode", "swing.q") > 10 * runs.difference("linear", "ode", "swing.q")
    with pytest.raises(
        ValueError, match=r"unknown plants \['rigid'\]; choose from \('linear', 'nonlinear', 'ode'\)"
    ):
        bb.compare(Hold, lambda: pendulum(HELD), plants=["rigid"])
    with pytest.raises(bb.ParameterError, match="at= is another plant's operating point"):
        bb.compare(Hold, None, at=HELD_POINT)
    with pytest.raises(bb.ParameterError, match="is not an operating point"):
        bb.compare(Hold, lambda: pendulum(HELD), at=(HELD, 0.0))  # type: ignore[arg-type]


def test_the_furuta_preset_compares_with_its_linear_model() -> None:
    furuta = bb.RotaryPendulum()
    k = np.array([-1.0, 40.7, -1.66, 3.07])  # an LQR of its upright (Q = I, R = 1)
    runs = bb.compare(
        lambda: bb.blocks.StateFeedback(list(k), states=list(furuta.state_names), output="voltage"),
        lambda: bb.RotaryPendulum(alpha0=0.02),
        duration=0.3,
    )
    linear, ode = runs["linear"], runs["ode"]
    assert linear.names == ["theta", "alpha", "theta_dot", "alpha_dot"]
    assert linear["alpha"][0] == ode["alpha"][0] == 0.02  # both start where the plant starts
    # both catch the pendulum: |alpha| shrinks on each
    assert abs(linear["alpha"][-1]) < 0.02 and abs(ode["alpha"][-1]) < 0.02
    assert runs.difference("linear", "ode", "alpha") < 0.01


def test_a_disturbance_at_a_link_acts_on_the_linear_model_through_its_measured_column() -> None:
    def make(disturbances: list[bb.Disturbance]) -> bb.UrdfPlant:
        return bb.UrdfPlant(PENDULUM, q0={"swing": HELD}, disturbances=disturbances)

    at_bob = {"at": "bob", "offset": (0.0, -ARM, 0.0)}  # the bob, 0.4 m down its link
    # a horizontal force F at the bob held at q* turns the hinge by F l cos(q*): q'' = that / I
    column = disturbance_column(make, bb.force_step(0.0, 1.0, **at_bob))
    assert column[1] == pytest.approx(ARM * math.cos(HELD) / INERTIA, rel=1e-3)

    def relative(kick: float) -> float:
        d = bb.impulse(0.3, kick, **at_bob)
        linear = linear_model_plant(make([]), HELD_POINT, disturbances=[(d, column)])
        runs = bb.compare(Hold, plants={"linear": linear, "ode": lambda: make([d])}, duration=1.0)
        swing = np.max(np.abs(runs["ode"]["swing.q"] - HELD))
        # the kick's rate J l cos(q*) / I over the swing's frequency sqrt(m g l cos(q*) / I)
        frequency = math.sqrt(MASS * G * ARM * math.cos(HELD) / INERTIA)
        assert swing == pytest.approx(kick * column[1] / frequency, rel=0.05)
        return runs.difference("linear", "ode", "swing.q") / swing

    small, large = relative(0.02), relative(0.04)
    assert small < 0.02  # the kick lands in the same step on both
    assert large / small == pytest.approx(2.0, rel=0.15)  # the rest is second order
