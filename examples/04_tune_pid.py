"""4. PID on the pendulum angle: the Control Tutorials' gains, then gains tuned from design goals.

The loop is the tutorials' "Inverted Pendulum: PID Controller Design": a 1 N*s
impulse on the cart, C(s) = kp + ki/s + kd n s/(s + n) on phi alone. The tuned
block is then run on the ODE plant.

    python examples/04_tune_pid.py
"""

from __future__ import annotations

import numpy as np

import blockbridge as bb
from blockbridge import design
from blockbridge.settling import settling_time


def report(label: str, d: design.PidDesign) -> None:
    poles = ", ".join(
        f"{p.real:.4g}{p.imag:+.4g}j" if p.imag else f"{p.real:.4g}" for p in d.closed_loop_poles
    )
    print(f"{label}: kp={d.kp:.4g} ki={d.ki:.4g} kd={d.kd:.4g} n={d.n:g}  stable={d.stable}")
    print(
        f"    peak |phi| = {d.peak_phi:.4f} rad, settling (|phi| < {d.settle_band:g} rad) "
        f"= {d.settling_time:.3f} s, peak force = {d.peak_force:.1f} N"
    )
    print(f"    {d.margins.describe()}")
    print(f"    closed-loop poles: {poles}")


def run_on_ode(d: design.PidDesign) -> bb.Result:
    sim = bb.Simulation(bb.CartPole(disturbances=[bb.impulse(0.0, d.impulse, at="cart")]))
    sim.close_loop(d.block())
    return sim.run(10.0)


def main() -> None:
    report("CTMS gains, ideal derivative (n = 1e4)", design.pid_metrics(None, 100.0, 1.0, 20.0, n=1e4))
    report("CTMS gains, bb.blocks.PID filter (n = 100)", design.pid_metrics(None, 100.0, 1.0, 20.0))
    tuned = design.tune_pid(peak_phi=0.05, settling_time=2.0)
    report("tune_pid(peak_phi=0.05, settling_time=2.0)", tuned)
    result = run_on_ode(tuned)
    settled = settling_time(result.t, result["phi"], tuned.settle_band)
    print(
        f"tuned block on the ODE plant: peak |phi| = {np.abs(result['phi']).max():.4f} rad, "
        f"settled at {settled:.3f} s, peak force = {np.abs(result['force']).max():.1f} N, {result.stop}"
    )


if __name__ == "__main__":
    main()
