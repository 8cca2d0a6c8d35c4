"""blockbridge_bench, the benchmarks' C++ floors: a development module beside the wheel's _core."""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

import blockbridge as bb

ROOT = Path(__file__).resolve().parents[2]
K = (-70.7107, -37.8345, 105.5298, 20.9238)  # the floors' LQR, u = -K x


@pytest.fixture(scope="module")
def floors() -> ModuleType:
    """$BB_BENCH_MODULE (make test sets it), else the one make build left in build/release/bench/."""
    explicit = os.environ.get("BB_BENCH_MODULE")
    built = sorted((ROOT / "build/release/bench").glob("blockbridge_bench*.so"))
    found = [Path(explicit)] if explicit else built
    if not found or not found[0].exists():
        pytest.fail("blockbridge_bench not found: set BB_BENCH_MODULE or run make build")
    spec = importlib.util.spec_from_file_location("blockbridge_bench", found[0])
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_bare_ode_floor_steps_the_plant_as_plant_step_does(floors: ModuleType) -> None:
    # The floor takes _core's CartPole (a type registered by the other module).
    fast, slow = bb.CartPole(phi0=0.1, substeps=1), bb.CartPole(phi0=0.1, substeps=1)
    seconds = floors.bare_ode_steps(fast, 200)
    for _ in range(200):
        slow.step(-float(np.dot(K, slow.state())))
    assert seconds > 0
    np.testing.assert_allclose(fast.state(), slow.state(), rtol=0, atol=1e-12)
    assert abs(fast.state()[2]) < 0.1  # the LQR is catching the pole


def test_the_lockstep_floor_steps_every_plant_on_threads(floors: ModuleType) -> None:
    plants = [bb.CartPole(phi0=0.05 * (i + 1), substeps=1) for i in range(3)]
    floors.bare_ode_lockstep(plants, 100, 2)
    for i, plant in enumerate(plants):
        alone = bb.CartPole(phi0=0.05 * (i + 1), substeps=1)
        floors.bare_ode_steps(alone, 100)
        assert plant.state() == alone.state()
    with pytest.raises(bb.ParameterError, match="threads"):
        floors.bare_ode_lockstep(plants, 1, 0)


def test_the_step_clock_is_a_block_the_engine_runs(floors: ModuleType) -> None:
    sim = bb.Simulation(bb.CartPole(phi0=0.1))
    clock = sim.add(floors.StepClock(16))
    sim.close_loop(bb.blocks.StateFeedback(K))
    sim.run(0.01, log=[])
    # One interval between each pair of the 11 major steps, each a positive time.
    assert len(clock.step_ns) == 10 and (clock.step_ns > 0).all()
