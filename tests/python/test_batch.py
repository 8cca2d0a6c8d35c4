"""bb.Batch: N copies in lockstep, each the bytes of its single run; masking; errors per copy."""

from __future__ import annotations

import numpy as np
import pytest

import blockbridge as bb
from blockbridge.batch import COPY_BYTES, MAX_BATCH_BYTES

STATES = ("x", "x_dot", "phi", "phi_dot")
K = np.array([-70.71, -37.83, 105.53, 20.92])


class VecLQR(bb.Block):
    """u = -K x for every copy at once."""

    def __init__(self) -> None:
        super().__init__(inputs=dict.fromkeys(STATES, 1), outputs={"force": 1}, vectorized=True)

    def outputs(self, ctx, u, y):
        y.force = -(K[0] * u.x + K[1] * u.x_dot + K[2] * u.phi + K[3] * u.phi_dot)


class LQR(bb.Block):
    """The same law for one copy: the single-run reference."""

    def __init__(self) -> None:
        super().__init__(inputs=dict.fromkeys(STATES, 1), outputs={"force": 1})

    def outputs(self, ctx, u, y):
        y.force = -(K[0] * u.x + K[1] * u.x_dot + K[2] * u.phi + K[3] * u.phi_dot)


def plant(i: int, **extra) -> bb.CartPole:
    """Copy i: its own masses, initial angle and sensor-noise seed."""
    return bb.CartPole(
        M=0.5 + 0.05 * i,
        phi0=0.02 + 0.01 * i,
        sensors={"phi": bb.Sensor(noise_std=1e-3)},
        seed=100 + i,
        disturbances=[bb.impulse(0.3, 0.05 * (i % 3))],
        **extra,
    )


def single(i: int, duration: float, **kwargs) -> bb.Result:
    sim = bb.Simulation(plant(i, **kwargs.pop("plant", {})))
    sim.close_loop(LQR())
    return sim.run(duration, **kwargs)


def batch(n: int, threads: int = 1, **plant_kw) -> bb.Batch:
    b = bb.Batch(lambda i: bb.Simulation(plant(i, **plant_kw)), n=n, threads=threads)
    b.close_loop(VecLQR())
    return b


def test_a_batch_is_its_single_runs_bit_for_bit_whatever_the_threads() -> None:
    n = 6
    results = [batch(n, threads).run(1.0) for threads in (1, 2, 4)]
    for i in range(n):
        ref = single(i, 1.0)
        for r in results:
            for name in ref.names:
                assert r[name][i].tobytes() == ref[name].tobytes(), (name, i)
    assert np.array_equal(results[0].t, ref.t)
    assert results[0].stop == ["completed"] * n
    # the copies differ (parameters, seeds): a batch of one copy repeated would not pass
    assert len({results[0]["phi"][i, -1] for i in range(n)}) == n


def test_cpp_blocks_per_copy_and_decimated_logs_match_single_runs() -> None:
    def make(i: int) -> bb.Simulation:
        sim = bb.Simulation(plant(i))
        sim.close_loop(bb.blocks.StateFeedback(k=list(K)))
        return sim

    one, two = (bb.Batch(make, n=5, threads=t).run(1.0, log_every=7) for t in (1, 2))
    for i in range(5):
        ref = make(i).run(1.0, log_every=7)
        assert one["phi"][i].tobytes() == ref["phi"].tobytes()
        assert two["force"][i].tobytes() == ref["force"].tobytes()
    assert one.t.tobytes() == ref.t.tobytes()


def test_copies_that_stop_are_masked_and_the_others_go_on() -> None:
    # copies 1 and 3 start far enough over to leave a 5 cm track
    def make(i: int) -> bb.Simulation:
        return bb.Simulation(bb.CartPole(phi0=0.3 if i in (1, 3) else 0.01, track_limit=0.05))

    b = bb.Batch(make, n=4, threads=2)
    b.close_loop(VecLQR())
    r = b.run(2.0)
    assert r.stop == ["completed", "stop condition", "completed", "stop condition"]
    assert "track" in r.reason[1] and r.block[1] == "plant"
    for i in (1, 3):
        s = bb.Simulation(bb.CartPole(phi0=0.3, track_limit=0.05))
        s.close_loop(LQR())
        ref = s.run(2.0)
        rows = ref.t.size
        assert r.steps[i] == ref.steps and rows < r.t.size
        assert r["x"][i, :rows].tobytes() == ref["x"].tobytes()
        assert np.isnan(r["x"][i, rows:]).all()
        assert r.reason[i] == ref.reason


class Stopper(VecLQR):
    """Stops the copies whose |phi| falls under 1e-3, each after that step."""

    def outputs(self, ctx, u, y):
        super().outputs(ctx, u, y)
        self.active_seen.append(ctx.active.copy())
        settled = (np.abs(u.phi) < 1e-3) & ctx.active
        if settled.any():
            ctx.request_stop("settled", settled)

    def initialize(self, ctx):
        self.active_seen = []


def test_a_vectorized_block_stops_copies_it_chooses() -> None:
    b = bb.Batch(lambda i: bb.Simulation(bb.CartPole(phi0=0.01 * (i + 1))), n=3)
    stopper = Stopper()
    b.close_loop(stopper)
    r = b.run(5.0)
    assert r.stop == ["stop condition"] * 3 and r.reason == ["settled"] * 3
    assert r.steps[0] < r.steps[1] < r.steps[2]  # the smaller the start, the sooner it settles
    # a copy stopped after step k is no longer active at step k + 1
    assert not stopper.active_seen[r.steps[0]][0] and stopper.active_seen[r.steps[0] - 1][0]
    assert abs(r["phi"][0, r.steps[0] - 1]) < 1e-3


class Raises(VecLQR):
    def outputs(self, ctx, u, y):
        super().outputs(ctx, u, y)
        if ctx.step == 10:
            raise ZeroDivisionError("no")


def test_an_exception_in_a_vectorized_block_keeps_its_type_with_the_log_so_far() -> None:
    b2 = bb.Batch(lambda i: bb.Simulation(plant(i)), n=3)
    b2.close_loop(Raises())
    with pytest.raises(ZeroDivisionError) as info:
        b2.run(1.0)
    note = "\n".join(info.value.__notes__)
    assert "vectorized block 'raises'" in note and "outputs()" in note and "t = 0.01 s" in note
    partial = info.value.partial_result
    assert partial.stop == ["error"] * 3 and partial.block == ["raises"] * 3
    assert partial.reason == ["ZeroDivisionError: no"] * 3
    assert list(partial.steps) == [10, 10, 10]  # steps 0 .. 9 completed
    assert np.isfinite(partial["phi"][:, :10]).all()


class NaNInRow(VecLQR):
    def outputs(self, ctx, u, y):
        super().outputs(ctx, u, y)
        if ctx.step >= 5:
            y.force[2] = np.nan


def test_a_non_finite_row_fails_that_copy_alone_and_names_it() -> None:
    b = bb.Batch(lambda i: bb.Simulation(plant(i)), n=4, threads=2)
    b.close_loop(NaNInRow())
    r = b.run(0.5)
    assert r.stop == ["completed", "completed", "error", "completed"]
    err = r.errors[2]
    assert isinstance(err, bb.NonFiniteSignalError)
    assert "copy 2" in str(err) and "'force'" in str(err) and "t = 0.005 s" in str(err)
    assert set(r.errors) == {2} and r.steps[2] == 5
    for i in (0, 1, 3):
        assert r["phi"][i].tobytes() == single(i, 0.5)["phi"].tobytes()


def test_a_cpp_block_error_fails_its_copy_with_the_single_runs_exception() -> None:
    # copy 1's gain overflows the force to -inf at t = 0: the plant refuses it (an error, not a stop)
    def make(i: int) -> bb.Simulation:
        sim = bb.Simulation(bb.CartPole(phi0=30.0 if i == 1 else 0.05, phi_limit=np.inf))
        sim.close_loop(bb.blocks.StateFeedback(k=[0, 0, 1e308, 1e308] if i == 1 else list(K)))
        return sim

    r = bb.Batch(make, n=3, threads=2).run(0.2)
    with pytest.raises(bb.NonFiniteSignalError) as single_error:
        make(1).run(0.2)
    assert r.stop == ["completed", "error", "completed"] and set(r.errors) == {1}
    assert type(r.errors[1]) is type(single_error.value)
    assert str(r.errors[1]) == str(single_error.value) and r.steps[1] == 0
    assert r["phi"][0].tobytes() == make(0).run(0.2)["phi"].tobytes()


def test_python_blocks_in_a_copy_and_vectorized_blocks_in_a_simulation_are_refused() -> None:
    def make(i: int) -> bb.Simulation:
        sim = bb.Simulation(bb.CartPole())
        sim.close_loop(LQR())
        return sim

    with pytest.raises(bb.DiagramError, match=r"copy 0 holds plain Python block\(s\) 'lqr'.*vectorized=True"):
        bb.Batch(make, n=2)  # refused when the batch is made, before any run
    later = bb.Batch(lambda i: bb.Simulation(bb.CartPole()), n=2)
    later.copies[1].close_loop(LQR())  # added to a copy afterwards: refused at the run
    with pytest.raises(bb.DiagramError, match=r"copy 1 holds plain Python block\(s\) 'lqr'.*close_loop"):
        later.run(0.1)
    with pytest.raises(bb.DiagramError, match=r"is vectorized.*bb\.Batch"):
        bb.Simulation(bb.CartPole()).add(VecLQR())
    with pytest.raises(bb.DiagramError, match=r"takes a vectorized bb\.Block"):
        bb.Batch(lambda i: bb.Simulation(bb.CartPole()), n=2).close_loop(LQR())
    with pytest.raises(bb.ParameterError, match="n = 0"):
        bb.Batch(lambda i: bb.Simulation(bb.CartPole()), n=0)
    with pytest.raises(bb.ParameterError, match=r"make\(1\) returned int"):
        bb.Batch(lambda i: bb.Simulation(bb.CartPole()) if i == 0 else 3, n=2)  # type: ignore[arg-type,return-value]


class SlowLQR(VecLQR):
    """At 100 Hz in a 1 kHz loop: outputs hold between hits, as a single run's do."""

    def __init__(self) -> None:
        bb.Block.__init__(
            self, inputs=dict.fromkeys(STATES, 1), outputs={"force": 1}, sample_time=0.01, vectorized=True
        )
        self.calls = 0

    def outputs(self, ctx, u, y):
        self.calls += 1
        super().outputs(ctx, u, y)


class SlowLQR1(LQR):
    def __init__(self) -> None:
        bb.Block.__init__(self, inputs=dict.fromkeys(STATES, 1), outputs={"force": 1}, sample_time=0.01)


def test_a_vectorized_block_keeps_its_sample_time() -> None:
    b = bb.Batch(lambda i: bb.Simulation(plant(i)), n=3, threads=2)
    slow = b.close_loop(SlowLQR())
    r = b.run(0.5)
    assert slow.calls == 51  # t = 0, 0.01, ..., 0.5
    for i in range(3):
        sim = bb.Simulation(plant(i))
        sim.close_loop(SlowLQR1())
        assert r["force"][i].tobytes() == sim.run(0.5)["force"].tobytes()


@pytest.mark.parametrize("vectorized", [False, True])
def test_ctrl_c_stops_a_batch_after_a_step_with_the_log_so_far(vectorized: bool) -> None:
    """A batch of C++ blocks only (no Python call to see the signal), and one with a vectorized block."""
    import os
    import signal
    import threading

    def make(i: int) -> bb.Simulation:
        sim = bb.Simulation(plant(i))
        sim.close_loop(LQR() if vectorized else bb.blocks.StateFeedback(k=list(K)))
        return sim

    def copy(i: int) -> bb.Simulation:
        return bb.Simulation(plant(i)) if vectorized else make(i)

    n, seconds = 4, 600.0  # 600 001 steps a copy: long past the Ctrl-C at 0.3 s, however fast the machine
    batch = bb.Batch(copy, n=n, threads=2)
    if vectorized:
        batch.close_loop(VecLQR())
    timer = threading.Timer(0.3, os.kill, args=(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt) as info:
            batch.run(seconds, log=["phi"], log_every=100)
    finally:
        timer.cancel()
    partial = info.value.partial_result
    assert partial.stop == ["interrupted"] * n and partial.reason == ["interrupted"] * n
    steps = int(partial.steps[0])
    assert 0 < steps < 600_001 and (partial.steps == steps).all()  # every copy after the same step
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # handler restored
    rows = partial.t.size
    assert rows == (steps + 99) // 100
    for i in range(n):  # the log so far is the single run's
        ref = make(i).run((steps - 1) * 1e-3, log=["phi"], log_every=100)
        assert partial["phi"][i].tobytes() == ref["phi"].tobytes()


SCALES = np.array([0.9, 1.0, 1.1])


class VecPI(bb.Block):
    """u = -k x - 5 * integral(phi), per copy: ctx.state (N, 1), ctx.params["k"] (N, 4) set per copy."""

    def __init__(self) -> None:
        super().__init__(
            inputs=dict.fromkeys(STATES, 1),
            outputs={"force": 1},
            state=[0.01],
            params={"k": list(K)},
            vectorized=True,
        )

    def initialize(self, ctx):
        self.seen = (ctx.state.copy(), ctx.params["k"].copy())
        ctx.params["k"][:] = ctx.params["k"] * SCALES[:, None]

    def outputs(self, ctx, u, y):
        k = ctx.params["k"]
        y.force = (
            -(k[:, 0] * u.x + k[:, 1] * u.x_dot + k[:, 2] * u.phi + k[:, 3] * u.phi_dot)
            - 5.0 * ctx.state[:, 0]
        )

    def update(self, ctx, u):
        ctx.state[:, 0] += ctx.dt * u.phi


class PI(bb.Block):
    def __init__(self, scale: float) -> None:
        super().__init__(
            inputs=dict.fromkeys(STATES, 1), outputs={"force": 1}, state=[0.01], params={"k": list(K * scale)}
        )

    def outputs(self, ctx, u, y):
        k = ctx.params["k"]
        y.force = -(k[0] * u.x + k[1] * u.x_dot + k[2] * u.phi + k[3] * u.phi_dot) - 5.0 * ctx.state[0]

    def update(self, ctx, u):
        ctx.state[0] += ctx.dt * u.phi


def test_a_vectorized_blocks_state_and_params_are_per_copy_and_reset_each_run() -> None:
    b = bb.Batch(lambda i: bb.Simulation(plant(i)), n=3, threads=2)
    pi = b.close_loop(VecPI())
    first, second = b.run(0.5), b.run(0.5)
    for seen in (pi.seen,):  # each run starts from the declared state and params, every row
        assert seen[0].shape == (3, 1) and (seen[0] == 0.01).all()
        assert seen[1].shape == (3, 4) and (seen[1] == K).all()
    for i in range(3):
        sim = bb.Simulation(plant(i))
        sim.close_loop(PI(SCALES[i]))
        ref = sim.run(0.5)
        assert first["force"][i].tobytes() == ref["force"].tobytes(), i
        assert second["force"][i].tobytes() == ref["force"].tobytes(), i  # the state was reset
    assert len({first["phi"][i, -1] for i in range(3)}) == 3


def test_stream_to_writes_one_n_by_rows_npy_per_signal_with_the_in_memory_bytes(tmp_path) -> None:
    # copies 1 and 3 leave a 5 cm track early: NaN after their last row, in the files as in memory
    def make(i: int) -> bb.Simulation:
        return bb.Simulation(
            bb.CartPole(
                M=0.5 + 0.05 * i,
                phi0=0.3 if i in (1, 3) else 0.02,
                track_limit=0.05,
                sensors={"phi": bb.Sensor(noise_std=1e-3)},
                seed=100 + i,
            )
        )

    def run(**kw):
        b = bb.Batch(make, n=4, threads=2)
        b.close_loop(VecLQR())
        return b.run(2.0, log_every=3, **kw)

    memory = run()
    streamed = run(stream_to=tmp_path / "log")
    assert memory.stop[1] == memory.stop[3] == "stop condition"  # the NaN tails are tested
    assert streamed.stop == memory.stop and list(streamed.steps) == list(memory.steps)
    assert streamed.t.tobytes() == memory.t.tobytes()
    for name in memory.names:
        on_disk = np.load(tmp_path / "log" / f"{name}.npy")
        assert on_disk.shape[:2] == (4, 667), name  # 2001 steps every 3rd: sized for the whole run
        assert on_disk[:, : memory.t.size].tobytes() == memory[name].tobytes(), name
        assert streamed[name].tobytes() == memory[name].tobytes(), name
    assert np.load(tmp_path / "log" / "t.npy").tobytes() == (np.arange(0, 2001, 3) * 1e-3).tobytes()
    # copy 0's file row is its single run's log
    ref = make(0)
    ref.close_loop(LQR())
    assert np.load(tmp_path / "log" / "phi.npy")[0].tobytes() == ref.run(2.0, log_every=3)["phi"].tobytes()


def test_stream_to_a_folder_that_cannot_be_written_says_which_file(tmp_path) -> None:
    (tmp_path / "log").mkdir()
    (tmp_path / "log" / "phi.npy").mkdir()  # a folder where the file should go
    b = bb.Batch(lambda i: bb.Simulation(plant(i)), n=2)
    b.close_loop(VecLQR())
    with pytest.raises(OSError, match=r"log file '.*log/phi\.npy': cannot open it for writing"):
        b.run(0.1, stream_to=tmp_path / "log")


SIMULATIONS_ACROSS_THREADS = """
import concurrent.futures, sys
import blockbridge as bb
from blockbridge.batch import COPY_BYTES, MAX_BATCH_BYTES

def loop():
    sim = bb.Simulation(bb.CartPole(phi0=0.1, substeps=1))
    sim.close_loop(bb.blocks.StateFeedback(k=[-70.71, -37.83, 105.53, 20.92]))
    return sim

reference = loop().run(0.2).columns()[1].tobytes()
with concurrent.futures.ThreadPoolExecutor(1) as first, concurrent.futures.ThreadPoolExecutor(1) as second:
    moved = loop()
    first.submit(moved.run, 0.05).result()   # the first plant stepped on that thread
    second.submit(moved.run, 0.05).result()  # the same plant, run again on another
    del moved                                # destroyed there
    after = first.submit(lambda: loop().run(0.2)).result()  # the first thread steps another plant
print(after.columns()[1].tobytes() == reference)
"""


def test_a_plant_run_on_two_threads_then_dropped_leaves_both_threads_sound() -> None:
    """ODE's shared step memory kept a pointer to the first plant stepped in it; that plant, run again on
    another thread and destroyed, left the first thread's next plant stepping through freed memory (a
    segfault). Run in a child process so that a crash fails this test instead of ending the session."""
    import subprocess
    import sys

    script = [sys.executable, "-c", SIMULATIONS_ACROSS_THREADS]
    done = subprocess.run(script, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() == "True"


def test_a_vectorized_blocks_ctx_kept_past_its_run_is_expired() -> None:
    kept: list = []

    class Keeper(VecLQR):
        def initialize(self, ctx):
            kept.append(ctx)

    b = bb.Batch(lambda i: bb.Simulation(plant(i)), n=3)
    b.close_loop(Keeper())
    b.run(0.05)
    b.run(0.05)  # the first run's ctx expired when it ended, the second's too
    assert len(kept) == 2
    expired = "vectorized block 'keeper' was used after its batch run ended"
    for ctx in kept:
        for name in ("t", "step", "dt", "n", "active", "state", "params"):
            with pytest.raises(bb.ContextExpiredError, match=expired):
                getattr(ctx, name)
        with pytest.raises(bb.ContextExpiredError, match=expired):
            ctx.request_stop("late")


def test_a_batch_past_its_memory_limit_is_refused_before_any_copy_is_made() -> None:
    made: list[int] = []

    def make(i: int) -> bb.Simulation:
        made.append(i)
        return bb.Simulation(plant(i))

    limit = MAX_BATCH_BYTES // COPY_BYTES
    with pytest.raises(bb.ParameterError, match=rf"n = {limit + 1} copies need about 4.0 GiB .*n <= {limit}"):
        bb.Batch(make, n=limit + 1)
    with pytest.raises(bb.ParameterError, match="copies need about"):
        bb.Batch(make, n=np.int64(2**62))  # no wrap-around of a numpy product
    assert made == []


def test_a_copy_returned_twice_is_refused_by_identity() -> None:
    first = bb.Simulation(plant(0))
    sims = [first, bb.Simulation(plant(1)), first]
    with pytest.raises(bb.ParameterError, match=r"make\(2\) returned the simulation of an earlier copy"):
        bb.Batch(lambda i: sims[i], n=3)
