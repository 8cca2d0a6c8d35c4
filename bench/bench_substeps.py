"""The ODE plant's integration error over the case study vs physics sub-steps, and its cost.

ODE's world step is first order, so at 1 ms per plant step the ODE plant
drifts from the exact equations of motion. For each `substeps` this runs the
case study (``blockbridge config --default``: the rig's cascade, designed
once, the 20 Hz low-pass, the tip taps, 10 s at 1 ms) on the ODE plant, and
once on the reference: the nonlinear model integrated by RK4 at 1 ms / 64
(its own error is below 1e-12 rad), in the same closed loop. Error = max
|phi_ode - phi_ref| over the run; cost = wall time per plant step of the
whole run (C++ blocks only, GIL released; building the diagram included,
a few ms), median of `repeats`, as a ratio to substeps = 1 measured in the
same interleaved rounds.

    python bench/bench_substeps.py [repeats]
"""

from __future__ import annotations

import statistics
import sys
import time
from typing import Any

import numpy as np

from blockbridge import case_study, config, models
from blockbridge.comparison import compare
from blockbridge.result import Result

SUBSTEPS = (1, 2, 4, 8, 16, 20, 25, 32, 64)
REFERENCE_SUBSTEPS = 64
PARAM_KEYS = {"M", "m", "b", "l", "I", "g"}


def runs(case: config.CaseConfig, plant: str, substeps: int, factory: Any) -> tuple[Result, float]:
    """The case study's closed loop on `plant` at `substeps`; (result, wall seconds)."""
    params = models.CartPoleParams(**{k: v for k, v in case.plant.items() if k in PARAM_KEYS})
    options = {k: v for k, v in case.plant.items() if k not in PARAM_KEYS}
    start = time.perf_counter()
    result = compare(
        factory,
        params,
        [case_study._disturbance(d) for d in case.disturbances],
        duration=case.duration,
        dt=case.dt,
        lpf_hz=case.lpf_hz or None,
        plants=(plant,),
        **{**options, "substeps": substeps},
    )[plant]
    return result, time.perf_counter() - start


def main(repeats: int = 5) -> None:
    case = config.load()
    params = models.CartPoleParams(**{k: v for k, v in case.plant.items() if k in PARAM_KEYS})
    factory, _ = case_study.controller_factory(case, params)  # designed once
    ref, _ = runs(case, "nonlinear", REFERENCE_SUBSTEPS, factory)
    assert ref.completed, ref.reason
    errors: dict[int, float] = {}
    walls: dict[int, list[float]] = {n: [] for n in SUBSTEPS}
    steps = len(ref.t)
    for _ in range(repeats):
        for n in SUBSTEPS:  # interleaved: a change in machine load hits every row alike
            result, wall = runs(case, "ode", n, factory)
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
