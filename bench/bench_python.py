"""ns/step of closed loops driven from Python, as ratios to the bare ODE step.

One run per loop and repeat, 1e6 steps, median of 5 (interleaved, so a change
in machine load hits every loop alike):

    bare ODE step (C++ loop, the floor) | plant + C++ PID | plant + Python PID
    block | plant + Python block doing nothing

    python bench/bench_python.py [steps]
"""

from __future__ import annotations

import math
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

from floors import floors  # blockbridge_bench: the C++ floors (bench/floors.py)

import blockbridge as bb

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
from python_pid import PythonPID


class DoNothing(bb.Block):
    """The cost of the call itself: one input, one output, an empty body."""

    def __init__(self) -> None:
        super().__init__(inputs={"phi": 1}, outputs={"force": 1})

    def outputs(self, ctx: bb.Context, u: dict, y: dict) -> None:
        pass


def closed_loop(
    controller: Callable[[], bb.Block | bb.NativeBlock], phi_limit: float = math.pi / 2
) -> Callable[[int], float]:
    def run(steps: int) -> float:
        sim = bb.Simulation(bb.CartPole(phi0=0.1, substeps=1, phi_limit=phi_limit))
        sim.close_loop(controller())
        start = time.perf_counter()
        result = sim.run((steps - 1) * sim.dt, log=[])
        elapsed = time.perf_counter() - start
        assert result.completed, result.reason  # every loop does all its steps
        return elapsed / steps * 1e9

    return run


def bare(steps: int) -> float:
    return floors.bare_ode_steps(bb.CartPole(phi0=0.1, substeps=1), steps) / steps * 1e9


def main() -> None:
    steps = int(sys.argv[1]) if len(sys.argv) > 1 else 1_000_000
    loops: dict[str, Callable[[int], float]] = {
        "bare ODE cart-pole step (floor)": bare,
        "plant + C++ PID": closed_loop(lambda: bb.blocks.PID(kp=100.0, ki=20.0, kd=20.0)),
        "plant + Python PID block": closed_loop(lambda: PythonPID(kp=100.0, ki=20.0, kd=20.0)),
        # With no force the pendulum falls and swings: no angle limit, so it runs every step.
        "plant + Python block doing nothing": closed_loop(DoNothing, phi_limit=math.inf),
    }
    times: dict[str, list[float]] = {name: [] for name in loops}
    for _ in range(5):
        for name, loop in loops.items():
            times[name].append(loop(steps))
    floor = statistics.median(times["bare ODE cart-pole step (floor)"])
    print(f"blockbridge Python benchmark: {steps} steps per run, median of 5")
    for name, samples in times.items():
        ns = statistics.median(samples)
        print(f"  {name:<38} {ns:8.0f} ns/step  {ns / floor:5.2f}x")


if __name__ == "__main__":
    main()
