"""Compiled Python blocks (bb.CompiledBlock, numba): the C++ blocks' trajectories, errors, threads."""

from __future__ import annotations

import math
import os
import sys
import threading
import time
from typing import Any

import numpy as np
import pytest

import blockbridge as bb
from conftest import load_example

pytest.importorskip("numba")

compiled = load_example("compiled_controllers")
PID_GAINS = {"kp": 100.0, "ki": 20.0, "kd": 20.0, "n": 80.0, "u_min": -30.0, "u_max": 30.0}
STATES = ("x", "x_dot", "phi", "phi_dot")


def pid_loop(controller: Any, sample_time_lpf: float | None = 20.0) -> bb.Result:
    plant = bb.CartPole(
        phi0=0.1, force_limit=40.0, disturbances=[bb.impulse(1.0, 0.3), bb.impulse(3.0, -0.3, at="cart")]
    )
    sim = bb.Simulation(plant)
    sim.add(controller)
    sim.connect(plant.output("phi"), controller.input("phi"))
    lpf = sim.add(bb.blocks.LowPass(sample_time_lpf))
    sim.connect(controller.output("force"), lpf.input("u"))
    sim.connect(lpf.output("y"), plant.input("force"))
    return sim.run(5.0)


def lqr_loop(controller: Any) -> bb.Result:
    sim = bb.Simulation(bb.CartPole(phi0=0.05, disturbances=[bb.impulse(3.0, 0.2, at="cart")]))
    sim.close_loop(controller)
    return sim.run(6.0)


def assert_bit_identical(got: bb.Result, want: bb.Result) -> None:
    assert got.completed and want.completed
    for name in ("x", "x_dot", "phi", "phi_dot", "force"):
        np.testing.assert_array_equal(got[name], want[name], err_msg=name)


@pytest.mark.parametrize("sample_time", [None, 0.005])
def test_compiled_pid_is_bit_identical_to_the_cpp_pid(sample_time: float | None) -> None:
    cpp = pid_loop(bb.blocks.PID(**PID_GAINS, sample_time=sample_time or 0.0))
    jit = pid_loop(compiled.CompiledPID(**PID_GAINS, sample_time=sample_time))
    # the limits and anti-windup were exercised (the low-pass after the PID comes within 1e-3 of them)
    assert np.abs(cpp["force"]).max() == pytest.approx(30.0, abs=1e-3)
    assert_bit_identical(jit, cpp)


def test_compiled_lqr_is_bit_identical_to_the_cpp_state_feedback() -> None:
    cpp = lqr_loop(bb.blocks.StateFeedback(compiled.TUTORIAL_K, nbar=-70.7107, reference=0.2))
    jit = lqr_loop(compiled.CompiledLQR(compiled.TUTORIAL_K, nbar=-70.7107, reference=0.2))
    assert_bit_identical(jit, cpp)
    assert cpp["x"][-1] == pytest.approx(0.2, abs=5e-3)


class Recorder(bb.CompiledBlock):
    """Writes ctx and its inputs into its outputs and state, to see what the compiled body was given."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(
            inputs={"phi": 1, "q": 3}, outputs={"force": 1, "seen": 4, "echo": 3}, state=[5.0, 0.0],
            params={"gain": 2.0, "offsets": [1.0, 2.0, 3.0]}, **kwargs,
        )  # fmt: skip

    @staticmethod
    def initialize(ctx: Any) -> None:
        ctx.state[1] = 100.0 * ctx.dt  # initialize runs, before any outputs, with dt known

    @staticmethod
    def outputs(ctx: Any, u: Any, y: Any) -> None:
        y.force = ctx.params.gain * u.phi
        y.seen[0] = ctx.t
        y.seen[1] = ctx.step
        y.seen[2] = ctx.state[0]
        y.seen[3] = ctx.state[1]
        for i in range(3):
            y.echo[i] = u.q[i] + ctx.params.offsets[i]

    @staticmethod
    def update(ctx: Any, u: Any) -> None:
        ctx.state[0] += u.phi


def test_callbacks_see_ports_state_params_and_time() -> None:
    plant = bb.CartPole(phi0=0.1)
    sim = bb.Simulation(plant)
    zero = sim.add(bb.blocks.Constant([0.0], name="zero"))
    sim.connect(zero.output("y"), plant.input("force"))
    rec = sim.add(Recorder(sample_time=0.002))
    q = sim.add(bb.blocks.Constant([0.5, -1.5, 2.5], name="q"))
    sim.connect(plant.output("phi"), rec.input("phi"))
    sim.connect(q.output("y"), rec.input("q"))
    r = sim.run(0.01, log=["phi", "recorder.force", "recorder.seen", "recorder.echo"])
    phi, seen = r["phi"], r["recorder.seen"]
    hits = np.arange(0, 11, 2)
    np.testing.assert_array_equal(r["recorder.force"][hits], 2.0 * phi[hits])
    np.testing.assert_array_equal(seen[hits, 0], r.t[hits])
    np.testing.assert_array_equal(seen[hits, 1], hits)
    np.testing.assert_allclose(
        seen[hits, 2], 5.0 + np.concatenate([[0.0], np.cumsum(phi[hits])[:-1]]), rtol=1e-15
    )
    assert np.all(seen[:, 3] == pytest.approx(0.1))
    np.testing.assert_array_equal(seen[1:6:2], seen[0:5:2])  # held between hits
    np.testing.assert_array_equal(r["recorder.echo"][-1], [1.5, 0.5, 5.5])
    # The state is reset each run: a second run sees the declared initial state.
    again = sim.run(0.01, log=["recorder.seen"])
    np.testing.assert_array_equal(again["recorder.seen"], seen)


class Failing(bb.CompiledBlock):
    """force = phi; raises in callback number `fail_in` (CALLBACK order) at step `fail_at`."""

    CALLBACKS = ("initialize", "outputs", "update", "terminate")

    def __init__(self, fail_in: str, fail_at: int) -> None:
        super().__init__(
            inputs={"phi": 1}, outputs={"force": 1},
            params={"fail_in": self.CALLBACKS.index(fail_in), "fail_at": fail_at}, name="ctrl",
        )  # fmt: skip

    @staticmethod
    def initialize(ctx: Any) -> None:
        if ctx.params.fail_in == 0:
            raise ValueError("planted failure in initialize")

    @staticmethod
    def outputs(ctx: Any, u: Any, y: Any) -> None:
        if ctx.params.fail_in == 1 and ctx.step == ctx.params.fail_at:
            raise ValueError("planted failure in outputs")
        y.force = 0.0 * u.phi

    @staticmethod
    def update(ctx: Any, u: Any) -> None:
        if ctx.params.fail_in == 2 and ctx.step == ctx.params.fail_at:
            raise ValueError("planted failure in update")

    @staticmethod
    def terminate(ctx: Any) -> None:
        if ctx.params.fail_in == 3:
            raise ValueError("planted failure in terminate")


@pytest.mark.parametrize("with_python_block", [False, True], ids=["gil-released", "gil-held"])
@pytest.mark.parametrize("callback", Failing.CALLBACKS)
def test_an_exception_in_a_compiled_callback_keeps_its_type_message_and_names_where(
    callback: str, with_python_block: bool
) -> None:
    from recording import Recorder, calls

    journal: list = []
    sim = bb.Simulation(bb.CartPole(phi0=0.05))
    if with_python_block:
        sim.add(Recorder("watcher", journal, has_input=False))
    sim.close_loop(Failing(callback, 3))
    with pytest.raises(ValueError, match=f"^planted failure in {callback}") as info:
        sim.run(0.005)
    assert f"block 'ctrl', callback {callback}()" in "\n".join(info.value.__notes__)
    partial = info.value.partial_result
    assert partial.steps == {"initialize": 0, "outputs": 3, "update": 3, "terminate": 6}[callback]
    assert partial.stop == "error" and partial.block == "ctrl"
    if with_python_block:
        assert sum(c.startswith("terminate") for c in calls(journal, "watcher")) == 1


def test_a_non_finite_compiled_output_names_the_block_port_and_time() -> None:
    class Bad(bb.CompiledBlock):
        def __init__(self) -> None:
            super().__init__(inputs={"phi": 1}, outputs={"force": 1})

        @staticmethod
        def outputs(ctx: Any, u: Any, y: Any) -> None:
            y.force = math.nan if ctx.step == 4 else 1.0

    sim = bb.Simulation(bb.CartPole())
    sim.close_loop(Bad())
    expected = "block 'bad' wrote nan to output 'force' at t = 0.004"
    with pytest.raises(bb.NonFiniteSignalError, match=expected) as info:
        sim.run(1.0)
    assert info.value.block == "bad" and info.value.callback == "outputs"
    assert info.value.partial_result.steps == 4
    np.testing.assert_array_equal(info.value.partial_result["force"], [1.0] * 4)


def test_a_failure_whose_rerun_does_not_raise_is_still_reported() -> None:
    class Once(bb.CompiledBlock):
        """Raises the first time only: the rerun that reads numba's message sees the state it left."""

        def __init__(self) -> None:
            super().__init__(inputs={"phi": 1}, outputs={"force": 1}, state=1)

        @staticmethod
        def outputs(ctx: Any, u: Any, y: Any) -> None:
            if ctx.step == 2 and ctx.state[0] == 0.0:
                ctx.state[0] = 1.0
                raise ValueError("first time only")
            y.force = 0.0

    sim = bb.Simulation(bb.CartPole())
    sim.close_loop(Once())
    with pytest.raises(bb.BlockError, match=r"block 'once': the compiled outputs\(\) raised at t = 0.002 s"):
        sim.run(0.01)


def test_a_body_numba_cannot_compile_names_the_block_and_callback() -> None:
    class Typo(bb.CompiledBlock):
        def __init__(self) -> None:
            super().__init__(inputs={"phi": 1}, outputs={"force": 1})

        @staticmethod
        def outputs(ctx: Any, u: Any, y: Any) -> None:
            y.force = u.phii  # no such port

    sim = bb.Simulation(bb.CartPole())
    with pytest.raises(bb.CompileError, match=r"block 'typo': numba cannot compile outputs\(\)") as info:
        sim.close_loop(Typo())
    assert "phii" in str(info.value)  # numba's own message is kept
    assert isinstance(info.value.__cause__, Exception)


def test_port_names_must_be_identifiers() -> None:
    class Odd(bb.CompiledBlock):
        def __init__(self) -> None:
            super().__init__(inputs={"phi-dot": 1}, outputs={"force": 1})

    with pytest.raises(bb.DiagramError, match="input 'phi-dot' must be a Python identifier"):
        Odd()


def test_without_numba_construction_says_how_to_install_it(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "numba", None)  # `import numba` now raises ImportError
    hint = r"needs numba \(not installed\): pip install 'blockbridge-ode\[jit\]'"
    with pytest.raises(ImportError, match=hint):
        compiled.CompiledLQR(compiled.TUTORIAL_K)


def test_ctrl_c_stops_a_compiled_run() -> None:
    import signal

    sim = bb.Simulation(bb.CartPole(phi0=0.05))
    sim.close_loop(compiled.CompiledLQR(compiled.TUTORIAL_K))
    timer = threading.Timer(0.3, os.kill, args=(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt) as info:
            sim.run(1e6, log=[])
    finally:
        timer.cancel()
    assert info.value.partial_result.stop == "interrupted"


def lqr_run(phi0: float, seconds: float) -> tuple[np.ndarray, float]:
    sim = bb.Simulation(bb.CartPole(phi0=phi0))
    sim.close_loop(compiled.CompiledLQR(compiled.TUTORIAL_K))
    started = time.perf_counter()
    phi = sim.run(seconds, log=["phi"])["phi"]
    return phi, time.perf_counter() - started


def test_compiled_runs_release_the_gil_so_threads_run_concurrently() -> None:
    """The main thread runs Python while two compiled runs go on in two threads; where the machine
    has two idle cores, the two runs also take < 1.5x one run (a loose sanity check, not a target)."""
    lqr_run(0.1, 0.01)  # compile outside the timing
    expected = {phi0: lqr_run(phi0, 50.0)[0] for phi0 in (0.05, -0.1)}
    one = min(lqr_run(0.05, 50.0)[1] for _ in range(2))
    results: dict[float, np.ndarray] = {}
    threads = [
        threading.Thread(target=lambda p=p: results.__setitem__(p, lqr_run(p, 50.0)[0])) for p in expected
    ]
    ticks = 0
    started = time.perf_counter()
    for t in threads:
        t.start()
    while any(t.is_alive() for t in threads):
        ticks += 1  # only possible while neither run holds the GIL
    for t in threads:
        t.join()
    both = time.perf_counter() - started
    for phi0, phi in expected.items():
        np.testing.assert_array_equal(results[phi0], phi)
    assert ticks > 1000
    idle_cores = (os.cpu_count() or 1) - os.getloadavg()[0]
    if idle_cores >= 2.5:  # the main thread's ticking takes a core too
        assert both < 1.5 * one, f"two threads took {both:.3f} s, one run {one:.3f} s"


def test_transport_serve_refuses_a_compiled_block_clearly() -> None:
    from blockbridge import transport

    block = compiled.CompiledLQR(compiled.TUTORIAL_K)
    with (
        transport.Server(udp_local_port=0) as server,
        pytest.raises(
            TypeError, match=r"'compiled_lqr' is a bb\.CompiledBlock, which runs inside a Simulation only"
        ),
    ):
        server.serve(block, idle_timeout=0.01)


class CompiledStopper(bb.CompiledBlock):
    """force = -phi; asks to stop in callback `stop_in` once |phi| < `below`, with code 3 + step % 2."""

    stop_reason = "phi settled"

    def __init__(self, stop_in: str, below: float, **kwargs: Any) -> None:
        super().__init__(
            inputs={"phi": 1}, outputs={"force": 1}, name="stopper",
            params={"stop_in": Failing.CALLBACKS.index(stop_in), "below": below}, **kwargs,
        )  # fmt: skip

    @staticmethod
    def initialize(ctx: Any) -> None:
        if ctx.params.stop_in == 0:
            ctx.request_stop()

    @staticmethod
    def outputs(ctx: Any, u: Any, y: Any) -> None:
        y.force = -10.0 * u.phi
        if ctx.params.stop_in == 1 and abs(u.phi) < ctx.params.below:
            ctx.request_stop(3 + ctx.step % 2)

    @staticmethod
    def update(ctx: Any, u: Any) -> None:
        if ctx.params.stop_in == 2 and abs(u.phi) < ctx.params.below:
            ctx.request_stop(3 + ctx.step % 2)


class PythonStopper(bb.Block):
    """CompiledStopper as a Python block, with the reason a compiled block's request_stop gives."""

    def __init__(self, stop_in: str, below: float) -> None:
        super().__init__(inputs={"phi": 1}, outputs={"force": 1}, name="stopper")
        self.stop_in, self.below = stop_in, below

    def stop(self, ctx: bb.Context, code: float) -> None:
        ctx.request_stop(f"block 'stopper': phi settled (code {code:g} at t = {ctx.t:.6g} s)")

    def initialize(self, ctx: bb.Context) -> None:
        if self.stop_in == "initialize":
            self.stop(ctx, 0)

    def outputs(self, ctx: bb.Context, u: bb.Ports, y: bb.Ports) -> None:
        y.force = -10.0 * u.phi
        if self.stop_in == "outputs" and abs(u.phi) < self.below:
            self.stop(ctx, 3 + ctx.step % 2)

    def update(self, ctx: bb.Context, u: bb.Ports) -> None:
        if self.stop_in == "update" and abs(u.phi) < self.below:
            self.stop(ctx, 3 + ctx.step % 2)


def stopper_run(controller: Any) -> tuple[bb.Result, list]:
    from recording import Recorder, calls

    journal: list = []
    sim = bb.Simulation(bb.CartPole(phi0=-0.1, phi_dot0=2.0))
    sim.add(Recorder("watcher", journal, has_input=False))
    sim.close_loop(controller)
    result = sim.run(1.0)
    return result, calls(journal, "watcher")


@pytest.mark.parametrize("callback", ["initialize", "outputs", "update"])
def test_request_stop_in_a_compiled_body_ends_the_run_as_a_python_blocks_does(callback: str) -> None:
    """The pendulum swings through |phi| < 0.02 at some step: both stop after it, with the same rows."""
    jit, jit_calls = stopper_run(CompiledStopper(callback, 0.02))
    py, py_calls = stopper_run(PythonStopper(callback, 0.02))
    assert jit.stop == py.stop == "stop condition" and jit.block == py.block == "stopper"
    assert jit.reason == py.reason
    assert jit.steps == py.steps and (jit.steps == 1 if callback == "initialize" else 1 < jit.steps < 1001)
    np.testing.assert_array_equal(jit.table, py.table)  # the log holds every step up to the stop, whole
    assert len(jit.t) == jit.steps
    # terminate ran, after the last step
    assert jit_calls == py_calls and jit_calls[-1].startswith("terminate")
    code = 0 if callback == "initialize" else 3 + (jit.steps - 1) % 2
    t = jit.t[-1]
    assert jit.reason == f"block 'stopper': phi settled (code {code} at t = {t:.6g} s)"


def test_the_first_stop_request_is_kept_and_each_run_starts_without_one() -> None:
    class Twice(bb.CompiledBlock):
        def __init__(self) -> None:
            super().__init__(inputs={"phi": 1}, outputs={"force": 1}, stop_reason="enough")

        @staticmethod
        def outputs(ctx: Any, u: Any, y: Any) -> None:
            y.force = 0.0
            if ctx.step == 4:
                ctx.request_stop(1)

        @staticmethod
        def update(ctx: Any, u: Any) -> None:
            if ctx.step >= 4:
                ctx.request_stop(2.5)

    sim = bb.Simulation(bb.CartPole())
    sim.close_loop(Twice())
    for _ in range(2):
        result = sim.run(1.0)
        assert result.steps == 5 and result.reason == "block 'twice': enough (code 1 at t = 0.004 s)"


def test_request_stop_takes_a_number_not_a_reason() -> None:
    class Worded(bb.CompiledBlock):
        def __init__(self) -> None:
            super().__init__(inputs={"phi": 1}, outputs={"force": 1})

        @staticmethod
        def outputs(ctx: Any, u: Any, y: Any) -> None:
            y.force = 0.0
            ctx.request_stop("done")

    with pytest.raises(
        bb.CompileError,
        match=r"(?s)block 'worded': numba cannot compile outputs\(\).*"
        r"ctx.request_stop takes a number \(a code\)",
    ):
        bb.Simulation(bb.CartPole()).close_loop(Worded())
    with pytest.raises(bb.ParameterError, match="stop_reason = 3 is not valid: expected a string"):
        CompiledStopper("outputs", 0.1, stop_reason=3)
