"""The plant's state after a run is the log's last row; a resumed run goes on from there.

A run of T logs rows t = 0 .. T and advances the plant round(T/dt) times (as
an FMI doStep ends at its communication point): plant.state() after it is
the last row. run(T1) then run(T2, resume=True) log exactly the rows of one
run(T1 + T2), bit for bit: no row twice, none skipped. The same for bb.Batch.
"""

from __future__ import annotations

import numpy as np
import pytest

import blockbridge as bb

STATES = ("x", "x_dot", "phi", "phi_dot")
K = np.array([-70.71, -37.83, 105.53, 20.92])


class PI(bb.Block):
    """u = -K x - 5 * integral(phi): a Python block with discrete state."""

    def __init__(self) -> None:
        super().__init__(inputs=dict.fromkeys(STATES, 1), outputs={"force": 1}, state=[0.0])

    def outputs(self, ctx, u, y):
        y.force = -(K[0] * u.x + K[1] * u.x_dot + K[2] * u.phi + K[3] * u.phi_dot) - 5.0 * ctx.state[0]

    def update(self, ctx, u):
        ctx.state[0] += ctx.dt * u.phi


class VecPI(bb.Block):
    """The same law for every copy of a batch at once."""

    def __init__(self) -> None:
        super().__init__(inputs=dict.fromkeys(STATES, 1), outputs={"force": 1}, state=[0.0], vectorized=True)

    def outputs(self, ctx, u, y):
        y.force = -(K[0] * u.x + K[1] * u.x_dot + K[2] * u.phi + K[3] * u.phi_dot) - 5.0 * ctx.state[:, 0]

    def update(self, ctx, u):
        ctx.state[:, 0] += ctx.dt * u.phi


class Zero(bb.Block):
    """No force: the plant left to itself."""

    def __init__(self) -> None:
        super().__init__(inputs={}, outputs={"force": 1})

    def outputs(self, ctx, u, y):
        y.force = 0.0


def plant(i: int = 0, **extra) -> bb.CartPole:
    """A cart-pole whose every step counts: sensor noise (its draws), a tap at 1.3 s (its step)."""
    return bb.CartPole(
        phi0=0.05 + 0.01 * i,
        sensors={"phi": bb.Sensor(noise_std=1e-3)},
        seed=7 + i,
        disturbances=[bb.impulse(1.3, 0.04)],
        **extra,
    )


def closed_loop(i: int = 0, **extra) -> bb.Simulation:
    sim = bb.Simulation(plant(i, **extra))
    sim.close_loop(PI())
    return sim


def test_after_a_run_the_plant_is_at_the_logs_last_row():
    sim = closed_loop()
    result = sim.run(2.0)
    assert result.t.size == 2001 and result.t[-1] == 2.0 and result.metadata["t_end"] == 2.0
    # The true state (phi's output is noisy): x and x_dot are logged exactly.
    state = dict(zip(sim.plant.state_names, sim.plant.state(), strict=True))
    assert state["x"] == result["x"][-1] and state["x_dot"] == result["x_dot"][-1]


def test_a_run_advances_the_plant_round_duration_over_dt_times():
    # The reference: the plant stepped by hand with the forces the run applied.
    sim = bb.Simulation(bb.CartPole(phi0=0.1))
    sim.close_loop(PI())
    result = sim.run(0.5)
    by_hand = bb.CartPole(phi0=0.1)
    for force in result["force"][:-1]:  # the last row's force is never applied: no step follows it
        by_hand.step(float(force))
    assert sim.plant.state() == by_hand.state()
    assert result["phi"][-1] == by_hand.state()[2]


def test_a_stopped_run_leaves_the_plant_at_its_last_row():
    # Unforced from 0.3 rad, it falls past phi_limit: the row the stop was
    # asked in is the last, and the plant is not stepped past it.
    sim = bb.Simulation(bb.CartPole(phi0=0.3, phi_limit=0.5))
    sim.close_loop(Zero())
    result = sim.run(5.0)
    assert result.stop == "stop condition" and result["phi"][-1] > 0.5
    assert sim.plant.state() == tuple(result[name][-1] for name in STATES)


def test_two_runs_resumed_are_one_run_bit_for_bit():
    whole = closed_loop().run(2.0)
    sim = closed_loop()
    first = sim.run(0.7)
    second = sim.run(1.3, resume=True)
    assert (first.t[-1], second.t[0], second.t[-1]) == pytest.approx((0.7, 0.701, 2.0), abs=1e-12)
    assert first.t.size + second.t.size == whole.t.size
    for name in whole.names:
        joined = np.concatenate([first[name], second[name]])
        assert joined.tobytes() == whole[name].tobytes(), name
    assert np.concatenate([first.t, second.t]).tobytes() == whole.t.tobytes()
    assert sim.plant.state()[0] == whole["x"][-1]


def test_a_resumed_run_keeps_the_decimation_phase():
    whole = closed_loop().run(1.0, log_every=7)
    sim = closed_loop()
    joined = [sim.run(0.3, log_every=7), sim.run(0.7, log_every=7, resume=True)]
    assert np.concatenate([r.t for r in joined]).tobytes() == whole.t.tobytes()
    assert np.concatenate([r["force"] for r in joined]).tobytes() == whole["force"].tobytes()


def test_resume_says_why_it_cannot():
    sim = closed_loop()
    with pytest.raises(bb.ParameterError, match=r"none to continue"):
        sim.run(1.0, resume=True)
    sim.run(0.1)
    with pytest.raises(bb.ParameterError, match=r"log_every = 2 differs from the last run's 1"):
        sim.run(0.1, log_every=2, resume=True)
    with pytest.raises(bb.ParameterError, match=r"realtime cannot be given with resume"):
        sim.run(0.1, realtime=1.0, resume=True)
    fallen = bb.Simulation(bb.CartPole(phi0=1.4))
    fallen.close_loop(Zero())
    assert fallen.run(2.0).stop == "stop condition"
    with pytest.raises(bb.ParameterError, match=r"did not complete \(stop: 'stop condition' at t = "):
        fallen.run(1.0, resume=True)


def test_a_batch_resumed_is_one_batch_run_bit_for_bit():
    def make() -> bb.Batch:
        b = bb.Batch(lambda i: bb.Simulation(plant(i)), n=3, threads=2)
        b.close_loop(VecPI())
        return b

    whole = make().run(2.0)
    b = make()
    first, second = b.run(1.0), b.run(1.0, resume=True)
    assert np.concatenate([first.t, second.t]).tobytes() == whole.t.tobytes()
    for name in whole.names:
        assert np.concatenate([first[name], second[name]], axis=1).tobytes() == whole[name].tobytes(), name
    for i, sim in enumerate(b.copies):  # each copy's plant at its last row
        assert sim.plant.state()[0] == whole["x"][i, -1]
    # and a batch copy is its single run, resumed or not
    single = closed_loop(1).run(2.0)
    assert whole["force"][1].tobytes() == single["force"].tobytes()


class VecStopAt(VecPI):
    """VecPI that stops copy 1 at step 100 (its request: "enough")."""

    def outputs(self, ctx, u, y):
        super().outputs(ctx, u, y)
        if ctx.step == 100:
            ctx.request_stop("enough", [1])


def test_a_copy_the_vectorized_block_stops_is_at_its_last_row():
    b = bb.Batch(lambda i: bb.Simulation(bb.CartPole(phi0=0.05 + 0.01 * i)), n=2)
    b.close_loop(VecStopAt())
    result = b.run(0.5)
    assert result.stop == ["completed", "stop condition"] and result.steps[1] == 101
    for i, sim in enumerate(b.copies):
        rows = result.copy(i)
        assert sim.plant.state() == tuple(rows[name][-1] for name in STATES), i
