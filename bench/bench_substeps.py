"""The ODE plant's integration error over the case study vs physics sub-steps, and its cost.

ODE's world step is first order, so at 1 ms per plant step the ODE plant
drifts from the exact equations of motion. For each `substeps` this runs the
case study (``blockbridge config --default``: the tuned PID, the 20 Hz
low-pass, two 1 N*s tip impulses, 10 s at 1 ms) on the ODE plant, and once
on the reference: the nonlinear model integrated by RK4 at 1 ms / 64 (its
own error is below 1e-12 rad), in the same closed loop. Error = max |phi_ode
- phi_ref| over the run; cost = wall time per plant step of the whole run
(C++ blocks only, GIL released), median of `repeats`, as a ratio to
substeps = 1 measured in the same interleaved rounds.

    python bench/bench_substeps.py [repeats]
"""

from __future__ import annotations

import dataclasses
import statistics
import sys
import time

import numpy as np

from blockbridge import case_study, config, design, models
from blockbridge.compare import compare
from blockbridge.result import Result

SUBSTEPS = (1, 2, 4, 8, 16, 20, 25, 32, 64)
REFERENCE_SUBSTEPS = 64
PARAM_KEYS = {"M", "m", "b", "l", "I", "g"}


def reference(case: config.CaseConfig) -> Result:
    """The case study's closed loop on the nonlinear model, RK4 at dt / 64."""
    params = models.CartPoleParams(**{k: v for k, v in case.plant.items() if k in PARAM_KEYS})
    factory, _ = case_study.controller_factory(case, params)
    options = {k: v for k, v in case.plant.items() if k not in PARAM_KEYS}
    runs = compare(
        factory,
        params,
        [case_study._disturbance(d) for d in case.disturbances],
        duration=case.duration,
        dt=case.dt,
        lpf_hz=case.lpf_hz or None,
        plants=("nonlinear",),
        **{**options, "substeps": REFERENCE_SUBSTEPS},
    )
    return runs["nonlinear"]


def ode_run(case: config.CaseConfig, substeps: int) -> tuple[Result, float]:
    """The case study on the ODE plant at `substeps`; (result, wall seconds of the run)."""
    sim, _ = case_study.build(dataclasses.replace(case, plant={**case.plant, "substeps": substeps}))
    start = time.perf_counter()
    result = sim.run(case.duration)
    return result, time.perf_counter() - start


def with_fixed_gains(case: config.CaseConfig) -> config.CaseConfig:
    """The case study with its PID tuned once, so that every run uses the same gains."""
    c = case.controller
    params = models.CartPoleParams(**{k: v for k, v in case.plant.items() if k in PARAM_KEYS})
    tuned = design.tune_pid(params, n=c.n, lpf_hz=case.lpf_hz, **c.tune)
    fixed = dataclasses.replace(c, tune={}, kp=tuned.kp, ki=tuned.ki, kd=tuned.kd)
    return dataclasses.replace(case, controller=fixed)


def main(repeats: int = 5) -> None:
    case = with_fixed_gains(config.load())
    ref = reference(case)
    assert ref.completed, ref.reason
    errors: dict[int, float] = {}
    walls: dict[int, list[float]] = {n: [] for n in SUBSTEPS}
    steps = len(ref.t)
    for _ in range(repeats):
        for n in SUBSTEPS:  # interleaved: a change in machine load hits every row alike
            result, wall = ode_run(case, n)
            assert result.completed and len(result.t) == steps, result.reason
            errors[n] = float(np.max(np.abs(result["phi"] - ref["phi"])))
            walls[n].append(wall / steps)
    base = statistics.median(walls[1])
    print(f"case study: {steps} steps, peak |phi| {np.max(np.abs(ref['phi'])):.4f} rad (reference)")
    print("| substeps | max phi error vs RK4 reference (rad) | ns per plant step | cost vs substeps = 1 |")
    print("|---|---|---|---|")
    for n in SUBSTEPS:
        cost = statistics.median(walls[n])
        print(f"| {n} | {errors[n]:.2e} | {cost * 1e9:.0f} | {cost / base:.2f}x |")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 5)
