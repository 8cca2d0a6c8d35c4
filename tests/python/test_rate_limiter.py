"""bb.blocks.RateLimiter in a Simulation: a pulse is followed at the rising slope and left at
the falling slope, per hit of its own period; it sits after a PID in a closed loop."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import blockbridge as bb
from blockbridge import config, disturbances
from blockbridge.errors import ParameterError

DT, TS = 0.01, 0.02  # base step; the limiter's period
RISING, FALLING, HIGH = 4.0, 1.0, 2.0  # units/s; the pulse's level
ON, OFF = 0.1, 1.1  # the pulse's edges, both hits of the limiter


def pulse_through(limiter: bb.blocks.RateLimiter, duration: float) -> tuple[np.ndarray, np.ndarray]:
    sim = bb.Simulation(dt=DT)
    src = sim.add(bb.blocks.Pulse(HIGH, 10.0, OFF - ON, delay=ON, name="src"))
    sim.add(limiter)
    sim.connect(src.output("y"), limiter.input("u"))
    result = sim.run(duration, log=[f"{limiter.name}.y"])
    return result.t, np.ravel(result[f"{limiter.name}.y"])


def test_a_pulse_ramps_up_at_the_rising_and_down_at_the_falling_slope() -> None:
    t, y = pulse_through(bb.blocks.RateLimiter(RISING, FALLING, sample_time=TS), 3.5)
    hit = np.round(t / DT).astype(int) % 2 == 0
    # Analytic: the hit at ON sees the pulse and moves RISING*TS, each later hit as much again
    # until HIGH; from the hit at OFF on, FALLING*TS a hit down to 0.
    last_hit = TS * np.floor(np.round(t / DT) / 2)  # the hit whose output each sample holds
    up = np.clip(RISING * (last_hit - ON + TS), 0.0, HIGH)
    down = np.clip(HIGH - FALLING * (last_hit - OFF + TS), 0.0, HIGH)
    expected = np.where(last_hit < OFF - DT / 2, up, down)
    np.testing.assert_allclose(y, expected, rtol=0, atol=1e-12)
    assert hit.sum() > 100 and np.all(y[~hit] == y[np.flatnonzero(~hit) - 1])  # held between hits
    assert y[-1] == 0.0 and np.max(y) == HIGH  # it reached both levels


def test_initial_is_the_output_before_the_first_hit() -> None:
    _, y = pulse_through(bb.blocks.RateLimiter(RISING, FALLING, initial=0.5, sample_time=TS), 0.1)
    # until ON the pulse is 0: the output falls from 0.5 at FALLING per hit, then rises
    np.testing.assert_allclose(y[:10:2], 0.5 - FALLING * TS * np.arange(1, 6), rtol=0, atol=1e-12)
    assert y[10] == pytest.approx(0.4 + RISING * TS, abs=1e-12)


def test_tuned_slopes_act_from_the_next_hit() -> None:
    limiter = bb.blocks.RateLimiter(RISING, FALLING, sample_time=TS)
    sim = bb.Simulation(dt=DT)
    src = sim.add(bb.blocks.Constant([10.0], name="src"))
    sim.add(limiter)
    sim.connect(src.output("y"), limiter.input("u"))
    first = np.ravel(sim.run(0.04, log=["rate_limiter.y"])["rate_limiter.y"])
    limiter.tune("rising", 10.0)
    assert limiter.parameters["rising"] == 10.0 and limiter.tunable_value("rising") == 10.0
    second = np.ravel(sim.run(0.04, resume=True)["rate_limiter.y"])
    np.testing.assert_allclose(first, [0.08, 0.08, 0.16, 0.16, 0.24], rtol=0, atol=1e-12)  # t = 0 .. 0.04
    # t = 0.05 .. 0.08: the output of 0.04 stays what it was (its update used its slope), the
    # hits at 0.06 and 0.08 move at the tuned one
    np.testing.assert_allclose(second, [0.24, 0.44, 0.44, 0.64], rtol=0, atol=1e-12)


def test_a_pid_into_a_rate_limiter_balances_the_cart_pole() -> None:
    plant = bb.CartPole(dt=1e-3, phi0=0.1, disturbances=[disturbances.impulse(0.3, 0.05, at="tip")])
    sim = bb.Simulation(plant, dt=1e-3)
    pid = sim.add(bb.blocks.PID(kp=60, ki=30, kd=6, n=80, sample_time=0.002, output="u"))
    limiter = sim.add(bb.blocks.RateLimiter(200.0, 150.0, sample_time=0.002, input="u", output="force"))
    sim.connect(plant.output("phi"), pid.input("phi"))
    sim.connect(pid.output("u"), limiter.input("u"))
    sim.connect(limiter.output("force"), plant.input("force"))
    result = sim.run(2.0, log=["plant.phi", "rate_limiter.force"])
    moves = np.diff(np.ravel(result["rate_limiter.force"])[::2])
    assert result.completed and abs(np.ravel(result["plant.phi"])[-1]) < 0.01
    assert np.isclose(moves.max(), 200.0 * 0.002) and np.isclose(moves.min(), -150.0 * 0.002)
    assert np.all(moves <= 200.0 * 0.002 + 1e-12) and np.all(moves >= -150.0 * 0.002 - 1e-12)


@pytest.mark.parametrize(
    ("kwargs", "words"),
    [
        ({"rising": 0.0, "falling": 1.0}, "'rising'"),
        ({"rising": 1.0, "falling": -2.0}, "'falling'"),
        ({"rising": 1.0, "falling": 1.0, "initial": float("nan")}, "'initial'"),
    ],
)
def test_bad_parameters_name_the_parameter(kwargs: dict, words: str) -> None:
    with pytest.raises(ParameterError, match=words):
        bb.blocks.RateLimiter(**kwargs, name="slew")


SLEWED = """
[run]
duration = 1.0
log = ["slew.y"]
[controller]
type = "pid"
kp = 100.0
ki = 20.0
kd = 20.0
[[blocks]]
type = "rate_limiter"
name = "slew"
rising = 300.0
falling = 300.0
[[connections]]
from = "plant.phi"
to = "controller.phi"
[[connections]]
from = "controller.force"
to = "slew.u"
[[connections]]
from = "slew.y"
to = "plant.force"
"""


def test_a_config_wires_a_rate_limiter_block(tmp_path: Path) -> None:
    from blockbridge import case_study

    path = tmp_path / "slew.toml"
    path.write_text(SLEWED)
    case = case_study.run(config.load(path))
    force, slewed = np.ravel(case.result["controller_force"]), np.ravel(case.result["slew.y"])
    dt = float(np.diff(case.result.t)[0])
    moves = np.diff(slewed)
    assert np.max(np.abs(moves)) == pytest.approx(300.0 * dt, abs=1e-12)  # it limits
    assert np.max(np.abs(np.diff(force))) > 300.0 * dt  # what it limited moved faster
    np.testing.assert_array_equal(np.ravel(case.result["force"]), slewed)  # the plant got its output
