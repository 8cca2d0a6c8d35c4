"""A PID and an LQR as compiled Python blocks: numba turns their bodies into C.

The same algorithms as examples/python_pid.py and python_lqr.py (and the C++
``bb.blocks.PID`` and ``StateFeedback``, bit-identical: tests/python/
test_compiled_blocks.py), written as ``bb.CompiledBlock`` callbacks: plain
functions of ``ctx, u, y`` with the gains in ``ctx.params`` and the memory in
``ctx.state``, since compiled code has no ``self``. The engine calls them
through a function pointer: no interpreter and no GIL per step, so a diagram
of C++ and compiled blocks runs with the GIL released and threads scale.
Needs numba: ``pip install 'blockbridge-ode[jit]'``.

    python examples/compiled_controllers.py
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import blockbridge as bb

TUTORIAL_K = (-70.7107, -37.8345, 105.5298, 20.9238)

# CompiledPID's state: the C++ PID's four, then what outputs hands to update.
INTEGRAL, DERIVATIVE, PREV_ERROR, STARTED, ERROR, D_NOW, V_NOW = range(7)


class CompiledPID(bb.CompiledBlock):
    """u = kp e + I + D with e = setpoint - phi; filtered derivative, clamping anti-windup."""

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
        params = {"kp": kp, "ki": ki, "kd": kd, "n": n, "u_min": u_min, "u_max": u_max, "setpoint": setpoint}
        super().__init__(
            inputs={"phi": 1},
            outputs={"force": 1},
            sample_time=sample_time,
            state=7,
            params=params,
            name=name,
        )

    @staticmethod
    def outputs(ctx: Any, u: Any, y: Any) -> None:
        p, s = ctx.params, ctx.state
        e = p.setpoint - u.phi
        e_prev = s[PREV_ERROR] if s[STARTED] != 0.0 else e
        d = (s[DERIVATIVE] + p.kd * p.n * (e - e_prev)) / (1.0 + p.n * ctx.sample_period)
        v = p.kp * e + s[INTEGRAL] + d
        y.force = p.u_min if v < p.u_min else (p.u_max if v > p.u_max else v)
        s[ERROR], s[D_NOW], s[V_NOW] = e, d, v

    @staticmethod
    def update(ctx: Any, u: Any) -> None:
        p, s = ctx.params, ctx.state
        step = p.ki * ctx.sample_period * s[ERROR]
        v = s[V_NOW]
        if not ((v > p.u_max and step > 0.0) or (v < p.u_min and step < 0.0)):
            s[INTEGRAL] += step
        s[DERIVATIVE] = s[D_NOW]
        s[PREV_ERROR] = s[ERROR]
        s[STARTED] = 1.0


class CompiledLQR(bb.CompiledBlock):
    """u = nbar * reference - sum(k_i * x_i), in StateFeedback's order of operations."""

    def __init__(
        self, k: Sequence[float], *, nbar: float = 0.0, reference: float = 0.0, name: str | None = None
    ) -> None:
        if len(k) != 4:
            raise bb.ParameterError(f"CompiledLQR: k needs 4 gains, got {len(k)}")
        super().__init__(
            inputs=dict.fromkeys(("x", "x_dot", "phi", "phi_dot"), 1),
            outputs={"force": 1},
            params={"k": k, "r": nbar * reference},
            name=name,
        )

    @staticmethod
    def outputs(ctx: Any, u: Any, y: Any) -> None:
        k = ctx.params.k
        y.force = ctx.params.r - k[0] * u.x - k[1] * u.x_dot - k[2] * u.phi - k[3] * u.phi_dot


def main() -> None:
    for controller in (CompiledPID(kp=100.0, ki=20.0, kd=20.0), CompiledLQR(TUTORIAL_K)):
        sim = bb.Simulation(bb.CartPole(phi0=0.1, disturbances=[bb.impulse(2.0, 0.5, at="tip")]))
        sim.close_loop(controller)
        result = sim.run(5.0)
        print(
            f"{controller.name}: max |phi| = {abs(result['phi']).max():.4f} rad, "
            f"final phi = {result['phi'][-1]:.2e} rad, {result.steps} steps, {result.stop}"
        )


if __name__ == "__main__":
    main()
