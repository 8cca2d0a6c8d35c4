"""ns/step of the cart-pole driven through its FMU by fmpy's Python co-simulation loop, against
the same closed loop in-process, as ratios to the in-process C++ loop.

Every loop: the ODE cart-pole (its defaults: 4 sub-steps per 1 ms step) from phi0 = 0.1 rad,
held by the Control Tutorials' LQR, 1 ms steps; one run per loop and repeat, median of 5
(interleaved):

    in-process, C++ StateFeedback (bb.Simulation)   | in-process, Python LQR block
    FMU through fmpy: per step getReal, setReal, doStep (FMU2Slave), the LQR in Python

    python bench/bench_fmu.py [steps]
"""

from __future__ import annotations

import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import fmpy
import numpy as np
from fmpy.fmi2 import FMU2Slave

import blockbridge as bb
from blockbridge.fmi import export_fmu

K = [-70.71, -37.83, 105.53, 20.92]  # design.lqr(params, Q=[5000, 0, 100, 0], R=1)


class PythonLqr(bb.Block):
    """u = -K x in Python: the in-process counterpart of the fmpy loop's controller."""

    def __init__(self) -> None:
        super().__init__(inputs={"x": 1, "x_dot": 1, "phi": 1, "phi_dot": 1}, outputs={"force": 1})

    def outputs(self, ctx: bb.Context, u: dict, y: dict) -> None:
        x = (u["x"][0], u["x_dot"][0], u["phi"][0], u["phi_dot"][0])
        y["force"][0] = -(K[0] * x[0] + K[1] * x[1] + K[2] * x[2] + K[3] * x[3])


def in_process(controller: Callable[[], bb.Block | bb.NativeBlock]) -> Callable[[int], float]:
    def run(steps: int) -> float:
        sim = bb.Simulation(bb.CartPole(phi0=0.1))
        sim.close_loop(controller())
        start = time.perf_counter()
        result = sim.run(steps * sim.dt, log=[])
        elapsed = time.perf_counter() - start
        assert result.completed, result.reason
        return elapsed / steps * 1e9

    return run


def through_fmpy(unzipdir: str) -> Callable[[int], float]:
    md = fmpy.read_model_description(unzipdir)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    outputs = [vr[n] for n in ("x", "x_dot", "phi", "phi_dot")]
    force = [vr["force"]]

    def run(steps: int) -> float:
        fmu = FMU2Slave(
            guid=md.guid,
            unzipDirectory=unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="a",
        )
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setReal([vr["phi0"]], [0.1])
        fmu.exitInitializationMode()
        t, h = 0.0, 1e-3
        start = time.perf_counter()
        for k in range(steps):
            x = fmu.getReal(outputs)
            fmu.setReal(force, [-(K[0] * x[0] + K[1] * x[1] + K[2] * x[2] + K[3] * x[3])])
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            t = (k + 1) * h
        elapsed = time.perf_counter() - start
        assert abs(fmu.getReal([vr["phi"]])[0]) < 0.1  # it balanced
        fmu.terminate()
        fmu.freeInstance()
        return elapsed / steps * 1e9

    return run


def main() -> None:
    steps = int(sys.argv[1]) if len(sys.argv) > 1 else 20_000
    with tempfile.TemporaryDirectory() as tmp:
        unzipdir = fmpy.extract(str(export_fmu("cartpole", Path(tmp) / "cartpole.fmu")), unzipdir=tmp + "/u")
        loops: dict[str, Callable[[int], float]] = {
            "in-process, C++ StateFeedback": in_process(lambda: bb.blocks.StateFeedback(K)),
            "in-process, Python LQR block": in_process(PythonLqr),
            "FMU through fmpy (Python loop)": through_fmpy(unzipdir),
        }
        times: dict[str, list[float]] = {name: [] for name in loops}
        for _ in range(5):
            for name, loop in loops.items():
                times[name].append(loop(steps))
    floor = statistics.median(times["in-process, C++ StateFeedback"])
    print(f"cart-pole LQR at 1 ms, {steps} steps per run, median of 5 (ratio to in-process C++)")
    for name, samples in times.items():
        ns = float(np.median(samples))
        print(f"  {name:<34} {ns:8.0f} ns/step  {ns / floor:6.2f}x")


if __name__ == "__main__":
    main()
