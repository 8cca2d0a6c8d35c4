"""Python blocks called by the engine: order, rates, views, context."""

from __future__ import annotations

import numpy as np
import pytest

import blockbridge as bb
from recording import Recorder, calls


def chain(journal: list, **mid: object) -> tuple[bb.Simulation, Recorder, Recorder, Recorder]:
    """src -> mid -> sink, added out of order (sink first)."""
    sim = bb.Simulation(dt=0.1)
    sink = sim.add(Recorder("sink", journal))
    mid_block = sim.add(Recorder("mid", journal, **mid))
    src = sim.add(Recorder("src", journal, has_input=False))
    sim.connect(src.output("y"), mid_block.input("u"))
    sim.connect(mid_block.output("y"), sink.input("u"))
    return sim, sink, mid_block, src


def test_call_order_follows_the_step_contract() -> None:
    journal: list = []
    sim, *_ = chain(journal)
    result = sim.run(0.1)  # two major steps
    assert result.completed and result.steps == 2
    seen = [f"{name}.{cb}@{step}" for name, cb, step, _ in journal]
    assert seen == [
        "sink.initialize@0",
        "mid.initialize@0",
        "src.initialize@0",
        "src.outputs@0",
        "mid.outputs@0",
        "sink.outputs@0",
        "src.update@0",
        "mid.update@0",
        "sink.update@0",
        "src.outputs@1",
        "mid.outputs@1",
        "sink.outputs@1",  # the last step: no update, nothing advances past t = T
        "src.terminate@1",
        "mid.terminate@1",
        "sink.terminate@1",
    ]
    # Feedthrough: sink sees mid's output of the same step (10k + 10k).
    assert [v for n, cb, _, v in journal if n == "sink" and cb == "outputs"] == [0.0, 20.0]


def test_multi_rate_hits_and_held_outputs() -> None:
    journal: list = []
    sim, _, mid, _ = chain(journal, sample_time=(0.3, 0.1))
    result = sim.run(0.7, log=[mid.output("y")])
    assert calls(journal, "mid") == [
        "initialize@0",
        "outputs@1",
        "update@1",
        "outputs@4",
        "update@4",
        "outputs@7",  # the run's last step: no update
        "terminate@7",
    ]
    np.testing.assert_array_equal(result["mid.y"], [0, 20, 20, 20, 80, 80, 80, 140])
    sink_saw = [v for n, cb, _, v in journal if n == "sink" and cb == "outputs"]
    assert sink_saw == [0, 20, 20, 20, 80, 80, 80, 140]


def test_sample_time_must_fit_the_base_step() -> None:
    sim = bb.Simulation(dt=1e-3)
    sim.add(Recorder("odd", [], has_input=False, sample_time=0.0015))
    with pytest.raises(bb.DiagramError, match=r"'odd'.*whole multiple"):
        sim.run(0.01)


def test_context_state_params_and_request_stop() -> None:
    seen: list[tuple[float, int, float, float]] = []

    class Counter(bb.Block):
        def __init__(self) -> None:
            super().__init__(outputs={"y": 1}, state=[5.0], params={"gain": 2.0}, sample_time=0.02)

        def outputs(self, ctx: bb.Context, u: dict, y: dict) -> None:
            y["y"][0] = ctx.state[0] * ctx.params["gain"][0]
            seen.append((ctx.t, ctx.step, ctx.sample_period, ctx.dt))

        def update(self, ctx: bb.Context, u: dict) -> None:
            ctx.state[0] += 1.0
            if ctx.step == 6:
                ctx.request_stop("counted enough")

    sim = bb.Simulation(dt=0.01)
    counter = sim.add(Counter())
    result = sim.run(1.0, log=[counter.output("y")])
    assert result.stop == "stop condition" and result.reason == "counted enough" and result.block == "counter"
    np.testing.assert_array_equal(result["counter.y"], [10, 10, 12, 12, 14, 14, 16])
    assert [s for _, s, _, _ in seen] == [0, 2, 4, 6]
    assert seen[1][0] == pytest.approx(0.02) and seen[0][2] == pytest.approx(0.02) and seen[0][3] == 0.01
    again = sim.run(0.0, log=[counter.output("y")])  # state is reset each run
    assert again["counter.y"][0] == 10


def test_inputs_are_read_only_and_outputs_cannot_be_rebound() -> None:
    class WritesInput(bb.Block):
        def __init__(self) -> None:
            super().__init__(inputs={"phi": 1}, outputs={"force": 1})

        def outputs(self, ctx: bb.Context, u: dict, y: dict) -> None:
            u["phi"][0] = 1.0

    class Rebinds(bb.Block):
        def __init__(self) -> None:
            super().__init__(inputs={"phi": 1}, outputs={"force": 1})

        def outputs(self, ctx: bb.Context, u: dict, y: dict) -> None:
            y["force"] = np.zeros(1)

    cases = ((WritesInput(), ValueError, "read-only"), (Rebinds(), TypeError, "write into"))
    for block, error, text in cases:
        sim = bb.Simulation(bb.CartPole())
        sim.close_loop(block)
        with pytest.raises(error, match=text):
            sim.run(0.01)


def test_views_are_the_engine_buffers() -> None:
    """y written in outputs() is what the next block reads, with no copy."""
    kept: dict[str, object] = {}

    class Keep(bb.Block):
        def __init__(self) -> None:
            super().__init__(inputs={"phi": 1}, outputs={"force": 1})

        def outputs(self, ctx: bb.Context, u: dict, y: dict) -> None:
            kept.setdefault("u", u)
            kept.setdefault("y", y)
            assert kept["u"] is u and kept["y"] is y  # made once per run
            y["force"][0] = -100.0 * u["phi"][0]

    plant = bb.CartPole(phi0=0.05)
    sim = bb.Simulation(plant)
    sim.close_loop(Keep())
    result = sim.run(0.01)
    assert kept["u"]["phi"].base is not None  # a view, not a copy
    np.testing.assert_array_equal(result["force"], -100.0 * result["phi"])


def test_algebraic_loop_names_the_python_blocks() -> None:
    journal: list = []
    sim = bb.Simulation(dt=0.1)
    a = sim.add(Recorder("a", journal))
    b = sim.add(Recorder("b", journal))
    sim.connect(a.output("y"), b.input("u"))
    sim.connect(b.output("y"), a.input("u"))
    with pytest.raises(bb.DiagramError, match=r"algebraic loop.*'a' -> 'b' -> 'a'"):
        sim.run(0.1)
    # Declaring a's input as not direct feedthrough breaks the loop.
    sim2 = bb.Simulation(dt=0.1)
    a2 = sim2.add(Recorder("a", journal, feedthrough=False))
    b2 = sim2.add(Recorder("b", journal))
    sim2.connect(a2.output("y"), b2.input("u"))
    sim2.connect(b2.output("y"), a2.input("u"))
    assert sim2.run(0.1).completed
    assert sim2.execution_order() == ["a", "b"]


def test_default_names_are_snake_case_and_unique() -> None:
    class MyController(bb.Block):
        def __init__(self) -> None:
            super().__init__(outputs={"y": 1})

    sim = bb.Simulation(dt=0.1)
    first, second = sim.add(MyController()), sim.add(MyController())
    assert (first.name, second.name) == ("my_controller", "my_controller_2")
