"""Per-sample solve statistics of an MPC run: the time each QP took against the sample period,
OSQP's iterations, and how often the block fell back to its saturated LQR.

Each solve is timed twice: by the wall clock (what a real-time loop sees, preemption by other
processes included) and by this thread's CPU clock (the solver's own cost, which a loaded
machine does not inflate)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

INITIAL_CAPACITY = 4096  # samples; doubled when a run is longer (rare, and never per sample)
# what the summary reports of each time series
REDUCTIONS: tuple[tuple[str, Callable[[np.ndarray], Any]], ...] = (
    ("mean", np.mean),
    ("p99", lambda v: np.percentile(v, 99)),
    ("max", np.max),
)


class SolveStats:
    """Records one entry per sample into preallocated arrays; ``summary`` reduces them."""

    def __init__(self, period: float) -> None:
        self.period = float(period)
        self._seconds = np.zeros(INITIAL_CAPACITY)
        self._cpu_seconds = np.zeros(INITIAL_CAPACITY)
        self._iterations = np.zeros(INITIAL_CAPACITY, dtype=np.int64)
        self._count = 0
        self.fallbacks = 0

    def reset(self) -> None:
        """Forgets the previous run (the arrays are kept)."""
        self._count = 0
        self.fallbacks = 0

    def record(self, seconds: float, cpu_seconds: float, iterations: int, fallback: bool) -> None:
        """One sample: the solver call's wall and CPU time (s), its iterations, whether the LQR
        was applied."""
        if self._count == len(self._seconds):
            self._seconds = np.concatenate([self._seconds, np.zeros_like(self._seconds)])
            self._cpu_seconds = np.concatenate([self._cpu_seconds, np.zeros_like(self._cpu_seconds)])
            self._iterations = np.concatenate([self._iterations, np.zeros_like(self._iterations)])
        self._seconds[self._count] = seconds
        self._cpu_seconds[self._count] = cpu_seconds
        self._iterations[self._count] = iterations
        self._count += 1
        if fallback:
            self.fallbacks += 1

    @property
    def samples(self) -> int:
        return self._count

    @property
    def seconds(self) -> np.ndarray:
        """The solve times of this run (s), a copy."""
        return self._seconds[: self._count].copy()

    @property
    def cpu_seconds(self) -> np.ndarray:
        """The solves' CPU times of this run (s), a copy."""
        return self._cpu_seconds[: self._count].copy()

    @property
    def iterations(self) -> np.ndarray:
        return self._iterations[: self._count].copy()

    def summary(self) -> dict[str, Any]:
        """Mean, 99th percentile and max solve time (wall clock, s, and as a fraction of the sample
        period; and the CPU time), mean and max iterations, and the fallbacks to the LQR; None
        for the times of an empty run."""
        t, it = self._seconds[: self._count], self._iterations[: self._count]
        cpu = self._cpu_seconds[: self._count]
        out: dict[str, Any] = {"samples": self._count, "sample_period_s": self.period}
        for key, reduce in REDUCTIONS:
            value = float(reduce(t)) if len(t) else None
            out[f"solve_time_{key}_s"] = value
            out[f"period_used_{key}"] = value / self.period if value is not None else None
        for key, reduce in REDUCTIONS:
            out[f"cpu_time_{key}_s"] = float(reduce(cpu)) if len(cpu) else None
        out["iterations_mean"] = float(it.mean()) if len(it) else None
        out["iterations_max"] = int(it.max()) if len(it) else None
        out["fallbacks"] = self.fallbacks
        return out

    def describe(self) -> str:
        """One line: the solve times against the period, the iterations and the fallbacks."""
        s = self.summary()
        if not s["samples"]:
            return "no samples"
        return (
            f"solve time mean {1e3 * s['solve_time_mean_s']:.3f} / p99 {1e3 * s['solve_time_p99_s']:.3f} / "
            f"max {1e3 * s['solve_time_max_s']:.3f} ms of the {1e3 * self.period:g} ms period "
            f"({100 * s['period_used_mean']:.1f} / {100 * s['period_used_p99']:.1f} / "
            f"{100 * s['period_used_max']:.1f} %; CPU {1e3 * s['cpu_time_mean_s']:.3f} / "
            f"{1e3 * s['cpu_time_p99_s']:.3f} / {1e3 * s['cpu_time_max_s']:.3f} ms), iterations mean "
            f"{s['iterations_mean']:.1f} max {s['iterations_max']}, {s['fallbacks']} of {s['samples']} "
            "samples fell back to the LQR"
        )
