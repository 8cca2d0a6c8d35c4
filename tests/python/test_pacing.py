"""A paced run reports the loop's own clock: it never runs ahead of the wall clock."""

from __future__ import annotations

import time

import pytest

import blockbridge as bb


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
