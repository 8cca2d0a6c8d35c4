"""MPC per-sample solve time: design.mpc (OSQP) against python-control's optimal-control MPC.

The problem (both solvers, the same): the cart-pole rig's linear model ZOH-
discretized at the sample period, Q = diag(5000, 0, 100, 0), R = 0.1, QN the
Riccati solution, |F| <= 15 N, |x| <= 0.35 m (soft in the OSQP block, hard in
python-control's), on the ODE plant from phi = 0.1 rad (the first moves
saturate at 15 N) and a 0.06 N*s tap at the tip after 1 s.

1. design.mpc's block at horizon 10, 20, 50 and 100 Hz, 1 kHz: solve time per
   sample (mean, p99, max; wall time of the OSQP call, timed by the block)
   against the sample period, OSQP iterations, fallbacks.
2. python-control's ``control.optimal`` on the same problem (scipy's SLSQP):
   one ``solve_ocp`` per sample, warm-started from the previous solution as
   ``create_mpc_iosystem`` does (which solves twice per sample: in its output
   and its update), timed on the first few samples of the OSQP run's states.
3. The closed loops of the two on the ODE plant (100 Hz, horizon 10, 0.6 s:
   a short run for the slow one): max |phi_osqp - phi_python_control|.

Target (issue 16): horizon 20 at 100 Hz uses < 10 % of the sample period.
Run: .venv/bin/python bench/bench_mpc.py  [--quick]. Timings on a loaded machine
are provisional (the 2-core machine is shared): read the ratios of one run.
"""

from __future__ import annotations

import os
import sys
from time import perf_counter as clock
from typing import Any

import control
import control.optimal as opt
import numpy as np
import scipy.optimize

import blockbridge as bb
from blockbridge import design, models

Q = np.diag([5000.0, 0.0, 100.0, 0.0])
R = 0.1
FORCE, TRACK, BOUND = 15.0, 0.4, 0.35
PHI0, TAP = 0.1, 0.06
HORIZONS = (10, 20, 50)
RATES = (100, 1000)  # Hz
OCP_SOLVES = {10: 5, 20: 3, 50: 1}  # python-control solves timed per horizon (each takes seconds)
AGREE_RATE, AGREE_HORIZON, AGREE_SECONDS = 100, 10, 0.6
AGREE_TOLERANCE = 1e-3  # rad


def plant() -> bb.CartPole:
    return bb.CartPole(
        phi0=PHI0, track_limit=TRACK, force_limit=FORCE, disturbances=[bb.impulse(1.0, TAP, at="tip")]
    )


def osqp_block(dt: float, horizon: int) -> Any:
    return design.mpc(
        None, Q, R, u_min=-FORCE, u_max=FORCE, x_min={"x": -BOUND}, x_max={"x": BOUND}, dt=dt, horizon=horizon
    )


def run(controller: bb.Block, seconds: float) -> bb.Result:
    sim = bb.Simulation(plant())
    sim.close_loop(controller)
    return sim.run(seconds)


class PythonControlMpc(bb.Block):
    """python-control's MPC on the same problem, as a block: one OCP solve per sample, warm-started
    from the previous solution shifted by one step (create_mpc_iosystem's update)."""

    def __init__(self, dt: float, horizon: int) -> None:
        super().__init__(inputs=dict.fromkeys(models.STATE_NAMES, 1), outputs={"force": 1}, sample_time=dt)
        self.ocp = ocp_problem(dt, horizon)
        self.seconds: list[float] = []
        self.guess: np.ndarray | None = None

    def initialize(self, ctx: bb.Context) -> None:
        self.guess, self.seconds = None, []

    def outputs(self, ctx: bb.Context, u: bb.Ports, y: bb.Ports) -> None:
        x = np.array([u[s][0] for s in models.STATE_NAMES])
        start = clock()
        result = self.ocp.compute_trajectory(x, initial_guess=self.guess, print_summary=False)
        self.seconds.append(clock() - start)
        if not result.success:
            raise RuntimeError(f"python-control's OCP failed at t = {ctx.time:g}: {result.message}")
        inputs = np.asarray(result.inputs).reshape(1, -1)
        self.guess = np.hstack([inputs[:, 1:], inputs[:, -1:]])
        y.force = float(inputs[0, 0])


def ocp_problem(dt: float, horizon: int) -> opt.OptimalControlProblem:
    """The QP's problem in control.optimal's terms: the cost sums x'Qx + u'Ru over k < N, plus the
    terminal x_N' QN x_N; the bounds hold at every time point (x_0 is inside them here)."""
    sys = control.sample_system(models.linearize(), dt, method="zoh")
    a, b = np.asarray(sys.A), np.asarray(sys.B)
    _, qn, _ = control.dlqr(a, b, Q, R)
    cart = np.array([[1.0, 0.0, 0.0, 0.0, 0.0]])  # x in (states, inputs)
    return opt.OptimalControlProblem(
        sys,
        np.arange(horizon + 1) * dt,
        opt.quadratic_cost(sys, Q, np.array([[R]])),
        trajectory_constraints=[
            opt.input_range_constraint(sys, [-FORCE], [FORCE]),
            (scipy.optimize.LinearConstraint, cart, [-BOUND], [BOUND]),
        ],
        terminal_cost=opt.quadratic_cost(sys, np.asarray(qn), None),
    )


def osqp_times(quick: bool) -> dict[tuple[int, int], dict[str, Any]]:
    print("design.mpc (OSQP), per-sample solve time on the ODE plant (phi0 = 0.1 rad, a tap at 1 s):")
    print("  (wall: the OSQP call by the wall clock, preemption included; CPU: this thread's CPU time)")
    print(f"  {'rate':>7} {'N':>3} {'samples':>7} {'wall mean':>9} {'p99':>6} {'max ms':>7} "
          f"{'mean %':>7} {'p99 %':>6} {'CPU mean':>8} {'p99 ms':>6} {'p99 %':>6} {'iters':>6} "
          f"{'fallbacks':>9}")  # fmt: skip
    out = {}
    for rate in RATES:
        for horizon in HORIZONS:
            dt = 1.0 / rate
            block = osqp_block(dt, horizon)
            seconds = (1.5 if quick else 3.0) if rate == 100 else (1.2 if quick else 1.5)
            result = run(block, seconds)
            s = block.statistics()
            out[(rate, horizon)] = {**s, "states": np.column_stack([result[n] for n in models.STATE_NAMES])}
            print(
                f"  {rate:>4} Hz {horizon:>3} {s['samples']:>7} {1e3 * s['solve_time_mean_s']:>8.3f} "
                f"{1e3 * s['solve_time_p99_s']:>7.3f} {1e3 * s['solve_time_max_s']:>7.3f} "
                f"{100 * s['period_used_mean']:>6.1f}% {100 * s['period_used_p99']:>5.1f}% "
                f"{1e3 * s['cpu_time_mean_s']:>8.3f} {1e3 * s['cpu_time_p99_s']:>6.3f} "
                f"{100 * s['cpu_time_p99_s'] / dt:>5.1f}% {s['iterations_mean']:>6.1f} {s['fallbacks']:>9}  "
                f"({result.stop})"
            )
    return out


def python_control_times(osqp: dict[tuple[int, int], dict[str, Any]], quick: bool) -> None:
    print("python-control (control.optimal, SLSQP), the same problem, one solve per sample, warm-started:")
    for rate, horizon in ((rate, horizon) for rate in RATES for horizon in HORIZONS):
        if quick and horizon == 50:
            continue
        dt = 1.0 / rate
        ocp = ocp_problem(dt, horizon)
        states = osqp[(rate, horizon)]["states"][:: round(dt / 1e-3)]
        guess, seconds = None, []
        for x in states[: OCP_SOLVES[horizon]]:
            start = clock()
            result = ocp.compute_trajectory(x, initial_guess=guess, print_summary=False)
            seconds.append(clock() - start)
            inputs = np.asarray(result.inputs).reshape(1, -1)
            guess = np.hstack([inputs[:, 1:], inputs[:, -1:]])
        mean = float(np.mean(seconds))
        block_mean = osqp[(rate, horizon)]["solve_time_mean_s"]
        print(
            f"  {rate:>4} Hz N={horizon:>2}: {mean * 1e3:9.1f} ms per solve ({len(seconds)} solves; "
            f"{100 * mean / dt:.0f} % of the period; create_mpc_iosystem solves twice per sample), "
            f"{mean / block_mean:.0f}x the OSQP block's mean"
        )


def agreement() -> float:
    dt = 1.0 / AGREE_RATE
    ours = osqp_block(dt, AGREE_HORIZON)
    theirs = PythonControlMpc(dt, AGREE_HORIZON)
    a, b = run(ours, AGREE_SECONDS), run(theirs, AGREE_SECONDS)
    assert a.stop == b.stop == "completed"
    diff = float(np.abs(a["phi"] - b["phi"]).max())
    force = float(np.abs(a["force"] - b["force"]).max())
    print(
        f"closed loops on the ODE plant, {AGREE_RATE} Hz, N = {AGREE_HORIZON}, {AGREE_SECONDS} s from phi0 = "
        f"{PHI0} rad (first moves at the 15 N bound): max |phi_osqp - phi_python_control| = {diff:.2e} rad "
        f"(target < {AGREE_TOLERANCE:g}), max |force difference| = {force:.2e} N; python-control "
        f"{1e3 * float(np.mean(theirs.seconds)):.0f} ms per sample, the OSQP block "
        f"{1e3 * ours.statistics()['solve_time_mean_s']:.3f} ms"
    )
    return diff


def main() -> None:
    quick = "--quick" in sys.argv
    print(f"load average before: {os.getloadavg()[0]:.2f} (cores: {os.cpu_count()})")
    osqp = osqp_times(quick)
    target = osqp[(100, 20)]
    cpu_p99 = target["cpu_time_p99_s"] / target["sample_period_s"]
    print(
        f"target (< 10 % of the period): horizon 20 at 100 Hz uses {100 * target['period_used_mean']:.1f} % "
        f"on average by the wall clock ({'met' if target['period_used_mean'] < 0.1 else 'MISSED'}), "
        f"{100 * cpu_p99:.1f} % at p99 in CPU time ({'met' if cpu_p99 < 0.1 else 'MISSED'}), "
        f"{100 * target['period_used_p99']:.1f} % at p99 by the wall clock "
        f"({'met' if target['period_used_p99'] < 0.1 else 'MISSED'}: preemption on this machine)"
    )
    python_control_times(osqp, quick)
    diff = agreement()
    print(f"load average after: {os.getloadavg()[0]:.2f}")
    if diff >= AGREE_TOLERANCE:
        raise SystemExit(f"the closed loops differ by {diff:.2e} rad >= {AGREE_TOLERANCE:g}")


if __name__ == "__main__":
    main()
