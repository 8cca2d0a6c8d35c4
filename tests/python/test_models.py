"""Models against the Control Tutorials' numbers, scipy, and the ODE plant."""

from __future__ import annotations

import control
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import blockbridge as bb
from blockbridge import models

OTHER = models.CartPoleParams(M=1.2, m=0.4, b=0.5, l=0.5, I=0.02, g=9.81)


def coefficients(tf: control.TransferFunction) -> tuple[np.ndarray, np.ndarray]:
    return np.asarray(tf.num[0][0], float), np.asarray(tf.den[0][0], float)


def test_state_space_matches_the_tutorials() -> None:
    sys = models.linearize()
    a, b, c = sys.A, sys.B[:, 0], sys.C
    np.testing.assert_allclose(
        [a[1, 1], a[1, 2], a[3, 1], a[3, 2]], [-0.1818, 2.6727, -0.4545, 31.1818], atol=1e-4
    )
    np.testing.assert_allclose(b, [0, 1.8182, 0, 4.5455], atol=1e-4)
    np.testing.assert_array_equal(c, [[1, 0, 0, 0], [0, 0, 1, 0]])  # x and phi, not the seed's x, x_dot
    assert sys.input_labels == ["force"] and sys.output_labels == ["x", "phi"]


def test_transfer_functions_match_the_tutorials() -> None:
    p_pend, p_cart = models.transfer_functions()
    num, den = coefficients(p_pend)
    np.testing.assert_allclose(num, [4.5455, 0], atol=1e-4)  # the origin pole/zero cancelled
    np.testing.assert_allclose(den, [1, 0.1818, -31.1818, -4.4545], atol=1e-4)
    num, den = coefficients(p_cart)
    np.testing.assert_allclose(num, [1.8182, 0, -44.5455], atol=1e-4)
    np.testing.assert_allclose(den, [1, 0.1818, -31.1818, -4.4545, 0], atol=1e-4)
    np.testing.assert_allclose(np.sort(control.poles(p_cart).real), [-5.6041, -0.1428, 0, 5.5651], atol=1e-4)


@pytest.mark.parametrize("p", [models.CartPoleParams(), OTHER])
def test_transfer_functions_equal_the_errata_closed_forms(p: models.CartPoleParams) -> None:
    q = (p.M + p.m) * (p.I + p.m * p.l**2) - (p.m * p.l) ** 2
    j = p.I + p.m * p.l**2
    p_pend, p_cart = models.transfer_functions(p)
    pend_den = [1, p.b * j / q, -(p.M + p.m) * p.m * p.g * p.l / q, -p.b * p.m * p.g * p.l / q]
    np.testing.assert_allclose(coefficients(p_pend)[0], [p.m * p.l / q, 0], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(coefficients(p_pend)[1], pend_den, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(
        coefficients(p_cart)[0], [j / q, 0, -p.g * p.m * p.l / q], rtol=1e-9, atol=1e-12
    )
    np.testing.assert_allclose(coefficients(p_cart)[1], [*pend_den, 0], rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("p", [models.CartPoleParams(), OTHER])
def test_numerical_linearization_of_the_ode_plant_is_within_one_percent(p: models.CartPoleParams) -> None:
    ode = models.linearize_plant(p)
    ref = models.linearize(p)
    for name, got, want in (("A", ode.A, ref.A), ("B", ode.B, ref.B)):
        nonzero = want != 0
        np.testing.assert_allclose(got[nonzero], want[nonzero], rtol=0.01, err_msg=name)
        np.testing.assert_allclose(got[~nonzero], 0, atol=1e-3, err_msg=name)


def test_nonlinear_model_block_matches_scipy() -> None:
    """The C++ RK4 model plant against scipy's solve_ivp of models.nonlinear_ode."""
    t = np.arange(0, 1001) * 1e-3
    ref = solve_ivp(
        models.nonlinear_ode(OTHER, force=0.3),
        (0, 1.0),
        [0, 0, 0.2, 0],
        t_eval=t,
        rtol=1e-11,
        atol=1e-12,
        method="DOP853",
    )
    sim = bb.Simulation(models.nonlinear_plant(OTHER, phi0=0.2, phi_limit=np.inf))  # it falls over: follow it
    push = sim.add(bb.blocks.Constant([0.3]))
    sim.connect(push.output("y"), sim.plant.input("force"))
    result = sim.run(1.0)
    np.testing.assert_allclose(result["phi"], ref.y[2], atol=1e-8)
    np.testing.assert_allclose(result["x"], ref.y[0], atol=1e-8)


def test_ode_plant_matches_scipy_over_half_a_second() -> None:
    t = np.arange(0, 501) * 1e-3
    ref = solve_ivp(models.nonlinear_ode(), (0, 0.5), [0, 0, 0.05, 0], t_eval=t, rtol=1e-11, atol=1e-12)
    plant = bb.CartPole(phi0=0.05)
    phi = [plant.state()[2]]
    for _ in range(500):
        plant.step(0.0)
        phi.append(plant.state()[2])
    assert np.max(np.abs(np.array(phi) - ref.y[2])) < 2e-3


def test_linear_plant_block_is_the_exact_discretization() -> None:
    sys = models.linearize()
    full = control.ss(sys.A, sys.B, np.eye(4), np.zeros((4, 1)))
    t = np.arange(0, 301) * 1e-3
    ref = control.initial_response(full, T=t, X0=[0.1, 0, 0.05, 0]).outputs
    sim = bb.Simulation(models.linear_plant(x0=0.1, phi0=0.05))
    zero = sim.add(bb.blocks.Constant([0.0]))
    sim.connect(zero.output("y"), sim.plant.input("force"))
    result = sim.run(0.3)
    np.testing.assert_allclose(result["phi"], ref[2], rtol=1e-7, atol=1e-12)
    np.testing.assert_allclose(result["x_dot"], ref[1], rtol=1e-7, atol=1e-12)


def test_tip_impulse_enters_the_linear_model_like_the_plant() -> None:
    for plant in (
        bb.CartPole(disturbances=[bb.impulse(0.0, 0.1)]),
        models.linear_plant(disturbances=[bb.impulse(0.0, 0.1)]),
        models.nonlinear_plant(disturbances=[bb.impulse(0.0, 0.1)]),
    ):
        sim = bb.Simulation(plant)
        zero = sim.add(bb.blocks.Constant([0.0]))
        sim.connect(zero.output("y"), plant.input("force"))
        result = sim.run(0.001)
        jump = 0.1 * models.tip_force_input()[:, 0]
        assert result["x_dot"][1] == pytest.approx(jump[1], rel=0.01), plant.name
        assert result["phi_dot"][1] == pytest.approx(jump[3], rel=0.01), plant.name


def test_state_space_block_from_continuous_and_discrete_systems() -> None:
    first_order = control.ss([[-2.0]], [[2.0]], [[1.0]], [[0.0]], inputs=["u"], outputs=["y"])
    for block in (
        models.state_space_block(first_order, dt=0.01),
        models.state_space_block(control.sample_system(first_order, 0.01), name="discrete"),
    ):
        sim = bb.Simulation(dt=0.01)
        one = sim.add(bb.blocks.Constant([1.0]))
        sim.add(block)
        sim.connect(one.output("y"), block.input("u"))
        y = sim.run(1.0, log=[block.output("y")])[f"{block.name}.y"]
        np.testing.assert_allclose(y, 1 - np.exp(-2.0 * np.arange(101) * 0.01), atol=1e-12)
    with pytest.raises(bb.ParameterError, match="needs dt"):
        models.state_space_block(first_order)
    with pytest.raises(bb.ParameterError, match=r"'B'.*rows"):
        bb.blocks.StateSpace([[1.0]], [[1.0], [2.0]], [[1.0]], [[0.0]], ["u"], ["y"])


def test_state_space_block_feedthrough_follows_d() -> None:
    pass_through = control.ss([[0.5]], [[1.0]], [[1.0]], [[2.0]], dt=True, inputs=["u"], outputs=["y"])
    block = models.state_space_block(pass_through)
    assert block.inputs == [("u", 1, True)]
    lagging = models.state_space_block(control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], dt=True), name="lag")
    assert lagging.inputs[0][2] is False


def test_params_are_validated_and_shared_with_the_plant() -> None:
    with pytest.raises(bb.ParameterError, match="'M' = -1"):
        models.CartPoleParams(M=-1)
    plant = OTHER.plant(phi0=0.1)
    assert models.CartPoleParams.from_plant(plant) == OTHER
    assert models.params_of(models.linear_plant(OTHER)) == OTHER
