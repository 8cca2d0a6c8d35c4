"""A paced run reports the loop's own clock: it never runs ahead of the wall clock."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import time

import pytest

import blockbridge as bb
from blockbridge import _core


def lqr_loop() -> bb.Simulation:
    sim = bb.Simulation(bb.CartPole(phi0=0.05))
    sim.close_loop(bb.blocks.StateFeedback(k=[-70.71, -37.83, 105.53, 20.92]))
    return sim


@pytest.mark.parametrize("factor", [1.0, 4.0])
def test_a_paced_loop_never_runs_ahead_of_its_factor(factor: float) -> None:
    sim = lqr_loop()
    start = time.perf_counter()
    result = sim.run(0.3, realtime=factor)
    wall = time.perf_counter() - start
    pacing = result.metadata["pacing"]
    # Every step sleeps to its deadline or ends late: simulated time can only lag the wall clock.
    assert 0.0 < pacing["achieved_factor"] <= factor * (1 + 1e-6)
    assert wall >= 0.3 / factor  # the run as a whole is paced too
    quantiles = (pacing["wake_lateness_p50"], pacing["wake_lateness_p99"])
    assert 0.0 < quantiles[0] <= quantiles[1]  # to the upper edge of a 10 us bin: never 0
    assert quantiles[1] <= pacing["worst_wake_lateness"] + 10e-6 + 1e-12  # a bin's edge past the worst


def test_an_unpaced_run_reports_no_pacing() -> None:
    result = lqr_loop().run(0.05)
    assert "pacing" not in result.metadata
    assert result.metadata["overruns"] == 0


def test_the_viewer_paces_the_same_way_and_logs_the_same_bytes() -> None:
    pytest.importorskip("viser")
    plain = lqr_loop().run(0.2, realtime=2.0)
    with bb.Viewer(quiet=True) as viewer:
        viewed = lqr_loop().run(0.2, realtime=2.0, view=viewer)
    assert 0.0 < viewed.metadata["pacing"]["achieved_factor"] <= 2.0 * (1 + 1e-6)
    assert viewed.columns()[1].tobytes() == plain.columns()[1].tobytes()


# -- a slow factor and Ctrl-C ------------------------------------------------------------------
# Run in a child process: before the pacing wait was interruptible, each of these sat out
# a whole step's 500 s sleep, and the parent's timeout is what failed.
SLOW_RUN = """
import json, os, signal, sys, threading
import blockbridge as bb
from blockbridge import _core

mode = sys.argv[1]

def ctrl_c(seconds):
    threading.Timer(seconds, os.kill, args=(os.getpid(), signal.SIGINT)).start()

class CtrlCAtStepZero(bb.Block):
    def __init__(self):
        super().__init__(outputs={"y": 1})

    def outputs(self, ctx, u, y):
        if ctx.step == 0:
            ctrl_c(0.3)  # lands in step 0's pacing wait
        y["y"][0] = 1.0

sim = bb.Simulation(dt=0.5)  # at the slowest factor a step takes 500 s of wall clock
sim.add(bb.blocks.Constant([1.0]))
if mode == "python":
    sim.add(CtrlCAtStepZero())
else:
    ctrl_c(1.0)
try:
    if mode == "link":  # the viewer's pacing (a live link with no viewer attached)
        engine = sim._make_engine(None, 1)
        link = _core.LiveLink(engine, [], 1 << 30)
        link.realtime = bb.REALTIME_MIN
        engine.run(100.0, 0.0, False, live=link)
    else:
        sim.run(100.0, realtime=bb.REALTIME_MIN)
except KeyboardInterrupt as err:
    if mode == "link":
        info = engine.last_result()
        print(json.dumps({"stop": info["kind"], "steps": info["steps"]}))
    else:
        print(json.dumps({"stop": err.partial_result.stop, "steps": err.partial_result.steps}))
"""


@pytest.mark.parametrize("mode", ["native", "python", "link"])
def test_ctrl_c_ends_a_run_paced_at_the_slowest_factor_in_its_wait(mode: str) -> None:
    proc = subprocess.run(
        [sys.executable, "-c", SLOW_RUN, mode], capture_output=True, text=True, timeout=60, check=False
    )
    assert proc.returncode == 0, proc.stderr
    # Step 0 ran; Ctrl-C ended its wait, so no later step ran.
    assert json.loads(proc.stdout) == {"stop": "interrupted", "steps": 1}


@pytest.mark.parametrize("factor", [0.0009, 1e-9, 1001.0, 1e300, math.nan, math.inf, -1.0])
def test_a_factor_outside_the_sane_range_is_refused_before_the_run(factor: float) -> None:
    sim = lqr_loop()
    with pytest.raises(bb.ParameterError, match=r"realtime.*between 0\.001 and 1000") as info:
        sim.run(0.01, realtime=factor)
    assert not hasattr(info.value, "partial_result")  # nothing ran
    link = _core.LiveLink(sim._make_engine(None, 1), [], 1)
    with pytest.raises(bb.ParameterError, match=r"realtime.*between 0\.001 and 1000"):
        link.realtime = factor
    assert link.realtime == 0.0


def test_the_bounds_themselves_are_allowed() -> None:
    assert (bb.REALTIME_MIN, bb.REALTIME_MAX) == (1e-3, 1e3)
    result = lqr_loop().run(0.002, realtime=bb.REALTIME_MAX)
    assert result.stop == "completed"
