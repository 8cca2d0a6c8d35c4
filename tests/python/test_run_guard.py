"""A running simulation refuses a second run; a ctx kept past its run expires."""

from __future__ import annotations

import importlib.util
import threading
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np
import pytest

import blockbridge as bb
from blockbridge import _core, transport

PEERS = Path(__file__).with_name("transport_peers.py")


class Proportional(bb.Block):
    """force = -kp * phi, calling `hook(ctx)` at step `at` (once per run)."""

    def __init__(self, at: int = -1, hook: Any = None) -> None:
        super().__init__(inputs={"phi": 1}, outputs={"force": 1}, state=[0.0, 1.0], params={"kp": 40.0})
        self.at, self.hook = at, hook

    def outputs(self, ctx: bb.Context, u: Any, y: Any) -> None:
        y["force"][0] = ctx.params["kp"][0] * u["phi"][0]
        if ctx.step == self.at and self.hook is not None:
            self.hook(ctx)


def python_loop(at: int = -1, hook: Any = None) -> bb.Simulation:
    sim = bb.Simulation(bb.CartPole(phi0=0.1))
    sim.close_loop(Proportional(at, hook))
    return sim


def same_log(a: bb.Result, b: bb.Result) -> None:
    assert a.stop == b.stop == "completed" and a.steps == b.steps
    np.testing.assert_array_equal(a.t, b.t)
    for name in ("x", "x_dot", "phi", "phi_dot", "force"):
        np.testing.assert_array_equal(a[name], b[name])  # bit-identical


# -- re-entrant and threaded runs ----------------------------------------------------
def test_a_run_started_from_inside_a_callback_is_refused_and_the_run_goes_on() -> None:
    refused: list[BaseException] = []
    holder: dict[str, bb.Simulation] = {}

    def run_again(ctx: bb.Context) -> None:
        try:
            holder["sim"].run(0.05)
        except bb.SimulationBusyError as err:
            refused.append(err)

    sim = holder["sim"] = python_loop(at=20, hook=run_again)
    result = sim.run(0.2)
    assert len(refused) == 1 and isinstance(refused[0], bb.SimulationError)
    assert isinstance(refused[0], RuntimeError)
    assert "already running on this thread" in str(refused[0]) and "callbacks" in str(refused[0])
    same_log(result, python_loop().run(0.2))
    same_log(sim.run(0.2), result)  # the simulation runs again once the run returned


def test_a_refusal_a_callback_does_not_catch_ends_its_run_with_the_log_kept() -> None:
    holder: dict[str, bb.Simulation] = {}
    sim = holder["sim"] = python_loop(at=20, hook=lambda ctx: holder["sim"].run(0.05))
    with pytest.raises(bb.SimulationBusyError, match="already running on this thread") as info:
        sim.run(0.2)
    assert "raised in block 'proportional', callback outputs(), at t = 0.02 s" in info.value.__notes__
    partial = info.value.partial_result
    assert partial.stop == "error" and partial.steps == 20  # steps 0..19 completed
    np.testing.assert_array_equal(partial["phi"], python_loop().run(0.019)["phi"])


def test_a_block_shared_with_another_diagram_cannot_run_there_meanwhile() -> None:
    """bb.Simulation keeps a block in one simulation; the raw _core API does
    not, so the claim is also per block."""
    refused: list[str] = []
    holder: dict[str, Any] = {}

    def run_the_plant_elsewhere(ctx: bb.Context) -> None:
        diagram = _core.Diagram()
        push = _core.Constant([1.0])
        diagram.add(holder["plant"])
        diagram.add(push)
        diagram.connect(push, "y", holder["plant"], "force")
        try:
            _core.Engine(diagram, 1e-3).run(0.01)
        except bb.SimulationBusyError as err:
            refused.append(str(err))

    sim = python_loop(at=10, hook=run_the_plant_elsewhere)
    holder["plant"] = sim.plant
    result = sim.run(0.1)
    assert len(refused) == 1, refused
    assert refused[0].startswith("block 'plant' is already running on this thread")
    same_log(result, python_loop().run(0.1))


def test_the_diagram_cannot_change_while_it_runs() -> None:
    errors: list[str] = []
    holder: dict[str, bb.Simulation] = {}

    def edit(ctx: bb.Context) -> None:
        sim = holder["sim"]
        for change in (
            lambda: sim.add(bb.blocks.Constant([1.0])),
            lambda: sim.connect(
                sim.plant.output("x"), next(b for b in sim.blocks if b.name == "proportional").input("phi")
            ),
        ):
            try:
                change()
            except bb.SimulationBusyError as err:
                errors.append(str(err))

    sim = holder["sim"] = python_loop(at=5, hook=edit)
    result = sim.run(0.1)
    assert len(errors) == 2 and "cannot add a block while the simulation is running" in errors[0]
    assert "cannot connect blocks while" in errors[1]
    assert len(sim.blocks) == 2
    same_log(result, python_loop().run(0.1))


def test_a_run_from_another_thread_is_refused_while_python_blocks_run() -> None:
    in_run, tried = threading.Event(), threading.Event()
    outcome: dict[str, Any] = {}

    def wait_for_the_other_thread(ctx: bb.Context) -> None:
        in_run.set()
        assert tried.wait(10)  # releases the GIL: the main thread runs meanwhile

    sim = python_loop(at=30, hook=wait_for_the_other_thread)
    worker = threading.Thread(target=lambda: outcome.update(result=sim.run(0.2)))
    worker.start()
    try:
        assert in_run.wait(10)
        with pytest.raises(bb.SimulationBusyError, match="already running in another thread") as info:
            sim.run(0.05)
    finally:
        tried.set()
        worker.join(10)
    assert not hasattr(info.value, "partial_result")  # refused before it started
    same_log(outcome["result"], python_loop().run(0.2))


def load_peers() -> ModuleType:
    spec = importlib.util.spec_from_file_location("transport_peers_guard", PEERS)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def udp_loop_result(intrude_at: int | None) -> tuple[bb.Result, list[str]]:
    """A C++-only diagram (plant + UdpController, the run releases the GIL)
    served by a PID in a thread of this process; at request `intrude_at` the
    peer tries to run the same simulation."""
    refused: list[str] = []
    holder: dict[str, bb.Simulation] = {}
    pid_class = load_peers().PythonPID

    class Intruder(pid_class):  # type: ignore[misc, valid-type]
        def outputs(self, ctx: bb.Context, u: Any, y: Any) -> None:
            super().outputs(ctx, u, y)
            if ctx.step == intrude_at:
                try:
                    holder["sim"].run(0.01)
                except bb.SimulationBusyError as err:
                    refused.append(str(err))

    with transport.Server(udp_local_port=0) as server:
        served: dict[str, Any] = {}
        peer = threading.Thread(
            target=lambda: served.update(
                stats=server.serve(Intruder(kp=100.0, ki=1.0, kd=20.0), idle_timeout=10)
            )
        )
        peer.start()
        sim = holder["sim"] = bb.Simulation(bb.CartPole(phi0=0.1))
        sim.close_loop(bb.blocks.UdpController(("127.0.0.1", server.port)))
        result = sim.run(0.3)
        peer.join(10)
    return result, refused


def test_a_run_from_another_thread_is_refused_while_a_native_diagram_runs() -> None:
    result, refused = udp_loop_result(intrude_at=40)
    assert len(refused) == 1 and "already running in another thread" in refused[0], refused
    reference, none = udp_loop_result(intrude_at=None)
    assert none == []
    same_log(result, reference)


def test_separate_simulations_still_run_side_by_side_in_threads() -> None:
    results: dict[int, bb.Result] = {}
    threads = [
        threading.Thread(target=lambda i=i: results.__setitem__(i, python_loop().run(0.2))) for i in range(3)
    ]
    for t in threads:
        t.start()
    for t in threads:
        t.join(20)
    for i in (1, 2):
        same_log(results[i], results[0])


# -- ctx lifetime -----------------------------------------------------------------------
class Keeper(bb.Block):
    """Keeps every ctx it is given."""

    def __init__(self, fail_in_initialize: bool = False) -> None:
        super().__init__(outputs={"y": 1}, state=2, params={"gain": [1.0, 2.0]})
        self.kept: list[bb.Context] = []
        self.fail = fail_in_initialize

    def initialize(self, ctx: bb.Context) -> None:
        self.kept.append(ctx)
        if self.fail:
            raise RuntimeError("initialize failed on purpose")


EXPIRED_USES = {
    "t": lambda c: c.t,
    "step": lambda c: c.step,
    "dt": lambda c: c.dt,
    "sample_period": lambda c: c.sample_period,
    "state": lambda c: c.state,
    "params": lambda c: c.params,
    "request_stop": lambda c: c.request_stop("too late"),
}


@pytest.mark.parametrize("use", EXPIRED_USES, ids=list(EXPIRED_USES))
def test_a_ctx_kept_past_its_run_raises_on_any_use(use: str) -> None:
    sim = bb.Simulation(dt=1e-3)
    keeper = sim.add(Keeper())
    sim.run(0.01)
    (ctx,) = keeper.kept
    with pytest.raises(bb.ContextExpiredError, match="ctx of block 'keeper' was used after its run ended"):
        EXPIRED_USES[use](ctx)
    # Another simulation's engine now sits where this ctx's engine was; it is not touched.
    other = bb.Simulation(dt=1e-3)
    other.add(
        Keeper(),
    )
    with pytest.raises(bb.ContextExpiredError):
        EXPIRED_USES[use](ctx)
    assert other.run(0.01).stop == "completed"


def test_a_ctx_from_an_earlier_run_is_expired_during_the_next() -> None:
    seen: list[str] = []

    class Prober(Keeper):
        def outputs(self, ctx: bb.Context, u: Any, y: Any) -> None:
            if len(self.kept) == 2 and ctx.step == 3:
                try:
                    self.kept[0].request_stop("from the first run's ctx")
                except bb.ContextExpiredError:
                    seen.append("expired")
                seen.append(f"live t={ctx.t:.3f}")

    sim = bb.Simulation(dt=1e-3)
    sim.add(Prober())
    sim.run(0.01)
    result = sim.run(0.01)
    assert seen == ["expired", "live t=0.003"]
    assert result.stop == "completed" and result.steps == 11  # the old ctx's stop did not reach this run


def test_a_ctx_expires_when_its_blocks_initialize_fails() -> None:
    sim = bb.Simulation(dt=1e-3)
    keeper = sim.add(Keeper(fail_in_initialize=True))
    with pytest.raises(RuntimeError, match="on purpose"):
        sim.run(0.01)
    with pytest.raises(bb.ContextExpiredError):
        _ = keeper.kept[0].t
