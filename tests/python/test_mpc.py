"""design.mpc: the OSQP MPC block against the LQR, the rig's limits, infeasible starts and failures."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

import blockbridge as bb
from blockbridge import design

# The rig (case_study.toml): +-0.4 m of track, 15 N of force; the Control Tutorials' Q.
TRACK, FORCE = 0.4, 15.0
Q_CTMS = np.diag([5000.0, 0.0, 100.0, 0.0])
R_TIGHT = 0.1  # an LQR that asks ~30 N after the tap below, and so saturates
BOUND = 0.35  # the MPC's bound on x: 5 cm short of the end stops
TAP = 0.06  # N*s at the pendulum tip (the case study taps with 0.05)
DT, HORIZON = 0.02, 50  # 50 Hz, a 1 s preview
# tight enough that the first move is the QP's exact solution map to ~1e-9
EXACT = {"eps_abs": 1e-11, "eps_rel": 1e-11, "polishing": True, "max_iter": 100000}


def _gain_by_probing(block: bb.Block, n: int, size: float = 1e-3) -> np.ndarray:
    """-d u_0 / d x_0 of the QP's solution, one unit state at a time (the map is linear when no
    bound is active)."""
    return np.array([-block.move(size * np.eye(n)[i]) / size for i in range(n)]).T  # type: ignore[attr-defined]


def _finite_horizon_gain(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, qn: np.ndarray, n: int):
    """The first gain of the finite-horizon LQR by the backward Riccati recursion (an independent
    reference for the QP: same cost, same horizon, no constraints)."""
    p = qn
    for _ in range(n):
        k = np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)
        p = q + a.T @ p @ (a - b @ k)
    return k


def _rig_run(controller: bb.Block, *, tap: float = TAP, x0: float = 0.0, duration: float = 5.0) -> bb.Result:
    plant = bb.CartPole(
        track_limit=TRACK, force_limit=FORCE, x0=x0, disturbances=[bb.impulse(1.0, tap, at="tip")]
    )
    sim = bb.Simulation(plant)
    sim.close_loop(controller)
    sim.log(controller.output("force"), "asked")
    return sim.run(duration)


def test_unconstrained_mpc_is_the_lqr_of_the_same_weights() -> None:
    """QN defaults to the Riccati solution: with no bound the first move is -K x of dlqr."""
    block = design.mpc(None, Q_CTMS, 1.0, solver_settings=EXACT, dt=0.01, horizon=60)
    k = design.dlqr(None, Q_CTMS, 1.0, dt=0.01).K
    probed = _gain_by_probing(block, 4)
    np.testing.assert_allclose(probed.reshape(-1), k, rtol=0, atol=1e-6)
    np.testing.assert_allclose(block.K.reshape(-1), k, rtol=0, atol=1e-12)


def test_mpc_gain_is_the_finite_horizon_riccati_gain_for_another_terminal_weight() -> None:
    """QN = I over 5 steps is not the LQR; the QP must match the backward Riccati recursion."""
    a = np.array([[0.0, 1.0], [2.0, -0.5]])  # an unstable 2-state system with 2 inputs
    b = np.array([[0.0, 1.0], [1.0, 0.3]])
    sys = control.ss(a, b, np.eye(2), 0, states=["p", "v"], inputs=["f1", "f2"])
    q, r = np.diag([3.0, 0.5]), np.diag([0.2, 1.5])
    block = design.mpc(sys, q, r, QN=np.eye(2), solver_settings=EXACT, dt=0.05, horizon=5)
    assert block.input_widths == {"p": 1, "v": 1} and block.output_widths == {"f1": 1, "f2": 1}
    sysd = control.sample_system(sys, 0.05, method="zoh")
    ad, bd = np.asarray(sysd.A), np.asarray(sysd.B)
    expected = _finite_horizon_gain(ad, bd, q, r, np.eye(2), 5)
    np.testing.assert_allclose(_gain_by_probing(block, 2), expected, rtol=0, atol=1e-6)
    lqr = np.asarray(control.dlqr(ad, bd, q, r)[0])
    assert np.abs(expected - lqr).max() > 1e-2  # so the comparison above tells the two apart


def test_mpc_keeps_the_rig_within_its_limits_where_the_lqr_of_the_same_weights_leaves_the_track() -> None:
    lqr = _rig_run(design.dlqr(None, Q_CTMS, R_TIGHT, dt=DT).block())
    assert lqr.stop == "stop condition" and np.abs(lqr["x"]).max() >= TRACK  # the end stop
    assert np.abs(lqr["asked"]).max() > 2 * FORCE  # it asked for more than the rig has
    block = design.mpc(
        None,
        Q_CTMS,
        R_TIGHT,
        u_min=-FORCE,
        u_max=FORCE,
        x_min={"x": -BOUND},
        x_max={"x": BOUND},
        dt=DT,
        horizon=HORIZON,
    )
    mpc = _rig_run(block)
    assert mpc.stop == "completed"
    assert np.abs(mpc["x"]).max() < BOUND
    assert np.abs(mpc["asked"]).max() <= FORCE
    assert abs(mpc["phi"][-1]) < 0.01 and abs(mpc["x"][-1]) < 0.05  # recovered, back at the centre
    stats = block.statistics()
    assert stats["samples"] == 251 and stats["fallbacks"] == 0  # 5 s at 50 Hz, t = 0 included
    assert 0 < stats["iterations_mean"] <= stats["iterations_max"] <= 500


def test_a_start_outside_the_state_bounds_is_steered_back_by_the_slack() -> None:
    """x0 = 0.3 m with |x| <= 0.25: the soft QP stays feasible; the hard one cannot, and falls back.

    (The cart first moves further out: to bring the pendulum back left it must first tilt it
    left, pushing right; the slack is what lets the QP say so.)"""
    bounds = {"u_min": -FORCE, "u_max": FORCE, "x_min": {"x": -0.25}, "x_max": {"x": 0.25}}
    soft = design.mpc(None, Q_CTMS, 1.0, **bounds, dt=DT, horizon=HORIZON)
    result = _rig_run(soft, tap=0.0, x0=0.3, duration=3.0)
    assert result.stop == "completed" and soft.fallbacks == 0
    assert np.abs(result["x"][result.t > 1.0]).max() < 0.25  # back inside, and kept there
    hard = design.mpc(None, Q_CTMS, 1.0, soft_state=False, **bounds, dt=DT, horizon=HORIZON)
    hard.move([0.3, 0.0, 0.0, 0.0])
    assert hard.fallbacks == 1 and hard.solver.status != "solved"
    soft.move([0.3, 0.0, 0.0, 0.0])
    assert soft.fallbacks == 0 and soft.solver.status == "solved"


def test_a_solver_failure_applies_the_saturated_lqr_and_is_counted(monkeypatch: pytest.MonkeyPatch) -> None:
    """OSQP reporting every solve unfinished: each sample applies clip(-K x) and counts it."""
    import osqp

    solve = osqp.OSQP.solve
    calls = []

    def unfinished(self: osqp.OSQP, raise_error: bool | None = None) -> object:
        result = solve(self, raise_error=False)
        result.info.status_val = osqp.SolverStatus.OSQP_MAX_ITER_REACHED
        result.info.status = "maximum iterations reached"
        calls.append(result.info.iter)
        return result

    monkeypatch.setattr(osqp.OSQP, "solve", unfinished)
    block = design.mpc(None, Q_CTMS, R_TIGHT, u_min=-FORCE, u_max=FORCE, dt=DT, horizon=20)
    result = _rig_run(block, duration=2.0)
    stats = block.statistics()
    assert block.fallbacks == stats["samples"] == len(calls) > 50
    # the same loop with the discrete LQR clamped by the block's own bound
    lqr = design.dlqr(None, Q_CTMS, R_TIGHT, dt=DT)
    states = np.column_stack([result[s] for s in ("x", "x_dot", "phi", "phi_dot")])
    hits = np.round(result.t / DT, 9) % 1 == 0
    expected = np.clip(-states[hits] @ lqr.K, -FORCE, FORCE)
    np.testing.assert_allclose(result["asked"][hits], expected, rtol=0, atol=1e-9)
    assert np.abs(expected).max() == FORCE  # the clamp took part


def test_an_iteration_cap_too_low_to_converge_falls_back() -> None:
    block = design.mpc(
        None, Q_CTMS, 1.0, u_min=-FORCE, u_max=FORCE, solver_settings={"max_iter": 1}, dt=DT, horizon=20
    )
    block.move([0.1, 0.0, 0.2, 0.0])
    assert block.fallbacks == 1 and block.solver.iterations == 1
    assert block.solver.status == "maximum iterations reached"


def test_the_whole_run_is_deterministic() -> None:
    def once() -> bytes:
        block = design.mpc(
            None,
            Q_CTMS,
            R_TIGHT,
            u_min=-FORCE,
            u_max=FORCE,
            x_min=[-BOUND, -math.inf, -1, -math.inf],
            x_max=[BOUND, math.inf, 1, math.inf],
            dt=DT,
            horizon=HORIZON,
        )
        result = _rig_run(block, duration=2.0)
        return (
            b"".join(np.ascontiguousarray(result[name]).tobytes() for name in result.names)
            + result.t.tobytes()
        )

    assert once() == once()


def test_the_block_runs_the_same_twice_in_one_simulation() -> None:
    """A second run starts from a fresh solver (no warm start carried over)."""
    block = design.mpc(None, Q_CTMS, R_TIGHT, u_min=-FORCE, u_max=FORCE, dt=DT, horizon=20)
    plant = bb.CartPole(track_limit=TRACK, force_limit=FORCE, disturbances=[bb.impulse(0.5, TAP, at="tip")])
    sim = bb.Simulation(plant)
    sim.close_loop(block)
    first = sim.run(1.0)["force"].copy()
    assert block.statistics()["samples"] == 51
    np.testing.assert_array_equal(sim.run(1.0)["force"], first)
    assert block.statistics()["samples"] == 51


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"horizon": 0}, "horizon = 0 is invalid"),
        ({"dt": -0.01}, "dt = -0.01 is invalid"),
        ({"x_max": [0.3, 1.0]}, "x_max = [0.3, 1.0] is invalid: expected 4 bounds, one per state"),
        ({"x_min": {"cart": -0.3}}, "x_min names 'cart', not one of ['x', 'x_dot', 'phi', 'phi_dot']"),
        ({"u_min": 5.0, "u_max": -5.0}, "u_min > u_max for 'force' (5 > -5)"),
        ({"x_max": [math.nan] * 4}, "nan is not a bound"),
        ({"x_min": {"phi": math.inf}}, "the bounds on 'phi' (inf, inf) admit no value"),
        ({"u_max": -math.inf}, "the bounds on 'force' (-inf, -inf) admit no value"),
        ({"QN": np.eye(3)}, "QN must be a finite symmetric positive semidefinite 4x4"),
        ({"soft_state": 1}, "soft_state = 1 is invalid"),
        ({"states": ["a", "a", "b", "c"]}, "states must be 4 distinct non-empty port names"),
        ({"solver_settings": {"max_iter": -3}}, "OSQP rejected the problem or its settings"),
    ],
)
def test_bad_arguments_are_named(kwargs: dict, message: str) -> None:
    args = {"dt": DT, "horizon": 10, **kwargs}
    with pytest.raises(bb.ParameterError) as err:
        design.mpc(None, **args)
    assert message in str(err.value)


def test_a_discrete_system_must_be_sampled_at_dt() -> None:
    sysd = control.sample_system(bb.models.linearize(), 0.01)
    assert design.mpc(sysd, dt=0.01, horizon=5).dt == 0.01
    with pytest.raises(bb.ParameterError, match="differs from the discrete system's own dt"):
        design.mpc(sysd, dt=0.02, horizon=5)


def test_the_mpc_controls_from_an_observers_estimate() -> None:
    """states= names the input ports: the observer's estimates from x and phi alone."""
    obs = design.observer()
    block = design.mpc(
        None, Q_CTMS, 1.0, u_min=-FORCE, u_max=FORCE, states=design.OBSERVER_OUTPUTS, dt=DT, horizon=20
    )
    plant = bb.CartPole(phi0=0.05)
    sim = bb.Simulation(plant)
    estimator = sim.add(obs.block())
    sim.add(block)
    sim.connect(plant.output("x"), estimator.input("x"))
    sim.connect(plant.output("phi"), estimator.input("phi"))
    sim.connect(block.output("force"), plant.input("force"))
    sim.connect(block.output("force"), estimator.input("force"))
    for name in design.OBSERVER_OUTPUTS:
        sim.connect(estimator.output(name), block.input(name))
    result = sim.run(3.0)
    assert result.stop == "completed" and abs(result["phi"][-1]) < 1e-3 and block.fallbacks == 0


def test_solve_stats_reduce_what_was_recorded_past_the_initial_capacity() -> None:
    from blockbridge.mpc import stats as solve_stats

    stats = solve_stats.SolveStats(0.01)
    rng = np.random.default_rng(3)
    wall = rng.uniform(1e-4, 2e-3, solve_stats.INITIAL_CAPACITY + 10)
    for i, seconds in enumerate(wall):
        stats.record(seconds, seconds / 2, i % 7, fallback=i % 100 == 0)
    s = stats.summary()
    assert s["samples"] == len(wall) and s["fallbacks"] == len(range(0, len(wall), 100))
    assert s["solve_time_mean_s"] == pytest.approx(wall.mean(), rel=1e-12)
    assert s["solve_time_p99_s"] == pytest.approx(sorted(wall)[int(0.99 * (len(wall) - 1))], rel=0.01)
    assert s["solve_time_max_s"] == wall.max() and s["period_used_max"] == wall.max() / 0.01
    assert s["cpu_time_max_s"] == wall.max() / 2 and s["iterations_max"] == 6
    stats.reset()
    assert stats.summary()["samples"] == 0 and stats.summary()["solve_time_mean_s"] is None


def test_a_sample_leaves_no_python_object_behind() -> None:
    """The per-sample work is in place: a run of 200 more samples keeps no more objects alive
    (one per sample would be 200; a run itself keeps a few, whatever its length)."""
    import gc
    import sys

    block = design.mpc(
        None, Q_CTMS, R_TIGHT, u_min=-FORCE, u_max=FORCE, x_max={"x": BOUND}, dt=0.01, horizon=20
    )
    plant = bb.CartPole(track_limit=TRACK, force_limit=FORCE, disturbances=[bb.impulse(0.5, TAP, at="tip")])
    sim = bb.Simulation(plant)
    sim.close_loop(block)

    def alive_after(seconds: float) -> int:
        sim.run(seconds)
        gc.collect()
        return sys.getallocatedblocks()

    alive_after(1.0)  # caches warmed
    short, long = alive_after(2.0), alive_after(4.0)
    assert block.statistics()["samples"] == 401
    assert long - short < 100
