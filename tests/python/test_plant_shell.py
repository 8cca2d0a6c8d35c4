"""bb.Plant, the plant protocol every C++ plant keeps, and generic disturbances."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import blockbridge as bb
from blockbridge import models
from blockbridge.disturbances import describe

CARTPOLE_STATE = ("x", "x_dot", "phi", "phi_dot")


def _plants() -> list[bb.Plant]:
    return [bb.CartPole(phi0=0.1), bb._core.CartPoleNonlinearModel(phi0=0.1), models.linear_plant(phi0=0.1)]


def test_every_cartpole_plant_is_a_plant_with_the_protocol() -> None:
    for plant in _plants():
        assert isinstance(plant, bb.Plant)
        assert plant.state_names == CARTPOLE_STATE
        assert plant.input_names == ("force",)
        assert plant.initial_state == (0.0, 0.0, 0.1, 0.0)
        assert plant.dt == 1e-3 and plant.substeps == bb._core.plant_defaults()["substeps"]
        assert plant.state() == pytest.approx((0.0, 0.0, 0.1, 0.0))


def test_step_takes_a_float_or_one_value_per_input() -> None:
    a, b, c = bb.CartPole(), bb.CartPole(), bb.CartPole()
    a.step(2.0)
    b.step([2.0])
    c.step(np.array([2.0]))
    assert a.state() == b.state() == c.state()
    assert a.state()[1] > 0.0  # pushed along +x
    with pytest.raises(bb.ParameterError, match=re.escape("needs 1 value (force), got 2")):
        a.step([1.0, 2.0])
    with pytest.raises(bb.ParameterError, match="'force'"):
        a.step(math.nan)


def test_set_state_names_what_it_expects() -> None:
    plant = bb.CartPole()
    plant.set_state([0.1, 0.2, 0.3, 0.4])
    assert plant.state() == pytest.approx((0.1, 0.2, 0.3, 0.4))
    with pytest.raises(bb.ParameterError, match=re.escape("needs 4 values (x, x_dot, phi, phi_dot), got 3")):
        plant.set_state([0.0, 0.0, 0.0])
    with pytest.raises(bb.ParameterError, match=re.escape("'state.phi'")):
        plant.set_state([0.0, 0.0, math.inf, 0.0])


def test_disturbances_are_generic_and_the_old_kinds_still_parse() -> None:
    d = bb.Disturbance("impulse", 2.0, 0.05, at="pole", offset=(0, 0, 0.3), direction=(0, 0, -2))
    assert (d.kind, d.at, d.offset) == ("impulse", "pole", (0.0, 0.0, 0.3))
    assert d.direction == (0.0, 0.0, -2.0)
    old = bb.Disturbance("cart_force", 1.0, 0.3, 0.5)
    assert (old.kind, old.at, old.duration) == ("force", "cart", 0.5)
    tip = bb.impulse(2.0, 0.05)
    assert (tip.kind, tip.at) == ("impulse", "tip")
    assert (tip.offset, tip.direction) == ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0))
    with pytest.raises(bb.ParameterError, match="'at': is required with kind 'force'"):
        bb.Disturbance("force", 1.0, 1.0)
    with pytest.raises(bb.ParameterError, match="'cart' contradicts kind 'tip_impulse'"):
        bb.Disturbance("tip_impulse", 1.0, 1.0, at="cart")
    with pytest.raises(bb.ParameterError, match=r"'offset'.*3 numbers"):
        bb.Disturbance("force", 1.0, 1.0, at="tip", offset=(1, 2))


def test_the_plant_checks_a_disturbance_where_and_which_way() -> None:
    with pytest.raises(bb.ParameterError, match=re.escape("'nose' is not a link or place of the cart-pole")):
        bb.CartPole(disturbances=[bb.impulse(1.0, 0.1, at="nose")])
    no_direction = "'disturbances[0].direction': (0, 0, 0) has no direction"
    with pytest.raises(bb.ParameterError, match=re.escape(no_direction)):
        bb.CartPole(disturbances=[bb.impulse(1.0, 0.1, direction=(0, 0, 0))])
    with pytest.raises(bb.ParameterError, match="is not a place the linear model takes"):
        models.linear_plant(disturbances=[bb.force_step(0.0, 1.0, at="pole", offset=(0, 0, 0.3))])


def test_a_force_along_any_direction_acts_as_its_unit_vector_times_value() -> None:
    # 1 N along (3, 0, 4) at the cart: only its x part, 0.6 N, moves the cart.
    slanted = bb.CartPole(b=0.0, disturbances=[bb.force_step(0.0, 1.0, direction=(3, 0, 4))])
    along_x = bb.CartPole(b=0.0, disturbances=[bb.force_step(0.0, 0.6)])
    runs = []
    for plant in (slanted, along_x):
        sim = bb.Simulation(plant, dt=1e-3)
        sim.close_loop(bb.blocks.StateFeedback(k=[0.0, 0.0, 0.0, 0.0]))
        runs.append(sim.run(0.2))
    np.testing.assert_allclose(runs[0]["x"], runs[1]["x"], rtol=1e-9, atol=1e-12)
    assert runs[0]["x"][-1] > 1e-3


def test_describe_names_the_place() -> None:
    assert describe(bb.impulse(2.0, 0.05)) == "0.05 N·s impulse at the tip, t = 2 s"
    assert describe(bb.force_step(1.0, 0.3, duration=0.5)) == "0.3 N force on the cart for 0.5 s, t = 1 s"
    far = bb.force_step(1.0, 2.0, at="pole", offset=(0, 0, 0.3), direction=(0, 0, -1))
    assert describe(far) == "2 N force at link 'pole' + (0, 0, 0.3) m along (0, 0, -1), t = 1 s"
