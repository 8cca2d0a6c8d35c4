"""A PID controller written in Python, balancing the ODE cart-pole.

The same algorithm as the C++ ``bb.blocks.PID`` (parallel form, backward-Euler
filtered derivative, forward-Euler integral, clamping anti-windup), so the two
give bit-identical trajectories (tests/python/test_reference_controllers.py).
Written in the recommended fast style: ``u.phi`` reads the input as a Python
float and ``y.force = value`` writes the output, with no numpy scalar made.

    python examples/python_pid.py
"""

from __future__ import annotations

import math

import blockbridge as bb


class PythonPID(bb.Block):
    """u = kp e + I + D with e = setpoint - measurement.

    D[k] = (D[k-1] + kd n (e[k] - e[k-1])) / (1 + n Ts); I[k+1] = I[k] + ki Ts e[k]
    unless the unclamped output is past a limit and e pushes it further.
    """

    def __init__(
        self,
        kp: float,
        ki: float = 0.0,
        kd: float = 0.0,
        *,
        n: float = 100.0,
        u_min: float = -math.inf,
        u_max: float = math.inf,
        setpoint: float = 0.0,
        sample_time: float | None = None,
        name: str | None = None,
    ) -> None:
        super().__init__(inputs={"phi": 1}, outputs={"force": 1}, sample_time=sample_time, name=name)
        self.kp, self.ki, self.kd, self.n = kp, ki, kd, n
        self.u_min, self.u_max, self.setpoint = u_min, u_max, setpoint

    def initialize(self, ctx: bb.Context) -> None:
        ts = ctx.sample_period
        # What the body reads every step, in one tuple (one attribute read a step, not
        # seven), with the products the C++ PID forms first (kd n, 1 + n Ts, ki Ts)
        # made once: the same bits, fewer steps.
        kd_n, den, ki_ts = self.kd * self.n, 1.0 + self.n * ts, self.ki * ts
        self.gains = (self.setpoint, self.kp, kd_n, den, ki_ts, self.u_min, self.u_max)
        self.integral = 0.0
        self.derivative = 0.0
        self.previous_error: float | None = None  # none before the first hit: no derivative kick

    def outputs(self, ctx: bb.Context, u: bb.Ports, y: bb.Ports) -> None:
        # u.phi is a float, y.force = stores one; locals and plain comparisons
        # instead of min/max: the body runs every step, and these are the cheap spellings.
        setpoint, kp, kd_n, den, ki_ts, lo, hi = self.gains
        e = setpoint - u.phi
        e_prev = self.previous_error
        d = (self.derivative + kd_n * (e - (e if e_prev is None else e_prev))) / den
        integral = self.integral
        v = kp * e + integral + d
        # The memory advances here, not in update(): the engine calls outputs once per
        # hit, with update after it (the block contract), and all the next hit needs is
        # known now; one Python call per step instead of two is a quarter of this
        # block's cost. (A block whose next state needs an input that outputs does not
        # read, one not direct feedthrough, keeps that work in update().)
        step = ki_ts * e
        # Clamping anti-windup: past a limit, the integral only moves back towards it.
        if v > hi:
            y.force = hi
            if step <= 0.0:
                self.integral = integral + step
        elif v < lo:
            y.force = lo
            if step >= 0.0:
                self.integral = integral + step
        else:
            y.force = v
            self.integral = integral + step
        self.derivative, self.previous_error = d, e


def main() -> None:
    plant = bb.CartPole(phi0=0.1, disturbances=[bb.impulse(2.0, 1.0, at="tip")])
    sim = bb.Simulation(plant)
    pid = sim.close_loop(PythonPID(kp=100.0, ki=20.0, kd=20.0))
    result = sim.run(5.0)
    print(
        f"{pid.name}: max |phi| = {abs(result['phi']).max():.4f} rad, "
        f"final phi = {result['phi'][-1]:.2e} rad, {result.steps} steps, {result.stop}"
    )


if __name__ == "__main__":
    main()
