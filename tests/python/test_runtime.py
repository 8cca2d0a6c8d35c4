"""Ctrl-C, threads, lifetimes and leaks."""

from __future__ import annotations

import gc
import math
import os
import signal
import threading
import time
import tracemalloc

import numpy as np
import pytest

import blockbridge as bb
from recording import Recorder, calls


def send_sigint_after(seconds: float) -> threading.Timer:
    timer = threading.Timer(seconds, os.kill, args=(os.getpid(), signal.SIGINT))
    timer.start()
    return timer


def test_ctrl_c_stops_a_python_block_run_within_a_step() -> None:
    journal: list = []
    # Recorder's force ramps up: clamped to 1 N and without a phi limit, the
    # run neither falls nor diverges within the hour.
    plant = bb.CartPole(phi0=0.05, phi_limit=math.inf, force_limit=1.0)
    sim = bb.Simulation(plant)
    ctrl = sim.add(Recorder("ctrl", journal))
    sim.connect(plant.output("phi"), ctrl.input("u"))
    sim.connect(ctrl.output("y"), plant.input("force"))
    sim.add(Recorder("other", journal, has_input=False))
    timer = send_sigint_after(0.3)
    try:
        with pytest.raises(KeyboardInterrupt) as info:
            sim.run(3600.0)  # an hour of simulated time (3.6e6 rows): only Ctrl-C ends it
    finally:
        timer.cancel()
    partial = info.value.partial_result
    assert partial.stop == "interrupted" and 0 < partial.steps < 3_600_001
    assert len(partial["phi"]) == partial.steps
    # Python raises KeyboardInterrupt inside a callback or between steps:
    # either way no later step ran, and terminate ran once on each block.
    for block in ("ctrl", "other"):
        seen = calls(journal, block)
        assert seen[-1].startswith("terminate@") and sum(c.startswith("terminate") for c in seen) == 1
        assert max(int(c.split("@")[1]) for c in seen) <= partial.steps


def test_ctrl_c_stops_a_native_only_run() -> None:
    plant = bb.CartPole(phi0=0.05)
    sim = bb.Simulation(plant)
    sim.close_loop(bb.blocks.StateFeedback([-70.7107, -37.8345, 105.5298, 20.9238]))
    timer = send_sigint_after(0.3)
    started = time.monotonic()
    try:
        with pytest.raises(KeyboardInterrupt) as info:
            sim.run(1e6, log=[])  # a long run logs nothing
    finally:
        timer.cancel()
    assert time.monotonic() - started < 30.0
    assert info.value.partial_result.stop == "interrupted"
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # handler restored


def closed_loop_result(phi0: float, duration: float) -> np.ndarray:
    sim = bb.Simulation(bb.CartPole(phi0=phi0, substeps=1))  # one ODE step: threading is tested, not accuracy
    sim.close_loop(bb.blocks.PID(kp=100.0, ki=20.0, kd=20.0))
    return sim.run(duration)["phi"]


def test_native_runs_release_the_gil_and_threads_do_not_interfere() -> None:
    expected = {phi0: closed_loop_result(phi0, 20.0) for phi0 in (0.05, -0.1)}
    results: dict[float, np.ndarray] = {}
    ticks = 0
    threads = [
        threading.Thread(target=lambda p=p: results.__setitem__(p, closed_loop_result(p, 20.0)))
        for p in expected
    ]
    for t in threads:
        t.start()
    while any(t.is_alive() for t in threads):
        ticks += 1  # the main thread keeps running Python while the engines run
    for t in threads:
        t.join()
    for phi0, phi in expected.items():
        np.testing.assert_array_equal(results[phi0], phi)
    assert ticks > 1000


def test_a_dropped_python_block_stays_alive_while_the_simulation_holds_it() -> None:
    journal: list = []
    plant = bb.CartPole(phi0=0.05)
    sim = bb.Simulation(plant)
    ctrl = Recorder("ctrl", journal)
    sim.add(ctrl)
    sim.connect(plant.output("phi"), ctrl.input("u"))
    sim.connect(ctrl.output("y"), plant.input("force"))
    del ctrl
    gc.collect()
    assert sim.run(0.01).completed
    assert calls(journal, "ctrl")[0] == "initialize@0"


def test_views_kept_after_the_simulation_is_gone_stay_valid() -> None:
    kept: list = []

    class Keep(bb.Block):
        def __init__(self) -> None:
            super().__init__(inputs={"phi": 1}, outputs={"force": 1})

        def outputs(self, ctx: bb.Context, u: dict, y: dict) -> None:
            if not kept:
                kept.extend([u, y, ctx.state])
            y["force"][0] = -50.0 * u["phi"][0]

    sim = bb.Simulation(bb.CartPole(phi0=0.05))
    sim.close_loop(Keep())
    final_phi = sim.run(0.05)["phi"][-1]
    del sim
    gc.collect()
    u, y, _ = kept
    assert u["phi"][0] == final_phi and y["force"][0] == -50.0 * final_phi  # memory still owned


def test_no_leak_over_many_steps() -> None:
    class Pd(bb.Block):
        def __init__(self) -> None:
            super().__init__(inputs={"phi": 1, "phi_dot": 1}, outputs={"force": 1}, state=1)

        def outputs(self, ctx: bb.Context, u: dict, y: dict) -> None:
            y["force"][0] = 100.0 * u["phi"][0] + 20.0 * u["phi_dot"][0]
            ctx.state[0] = ctx.t

    def run_once() -> None:
        sim = bb.Simulation(bb.CartPole(phi0=0.0, substeps=1))  # one ODE step: memory is tested, not accuracy
        sim.close_loop(Pd())
        sim.run(100.0, log=[])  # 1e5 steps

    def rss_kib() -> int:
        with open("/proc/self/status") as f:
            return next(int(line.split()[1]) for line in f if line.startswith("VmRSS:"))

    run_once()  # warm-up: caches, lazy imports
    gc.collect()
    tracemalloc.start()
    before_py = tracemalloc.take_snapshot()
    rss_before = rss_kib()
    for _ in range(3):
        run_once()
    gc.collect()
    after_py = tracemalloc.take_snapshot()
    tracemalloc.stop()
    grown = sum(stat.size_diff for stat in after_py.compare_to(before_py, "filename"))
    assert grown < 64 * 1024, f"Python heap grew by {grown} bytes over 3e5 steps"
    assert rss_kib() - rss_before < 4096, "RSS grew by more than 4 MiB over 3e5 steps"
