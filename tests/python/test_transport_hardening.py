"""The transports against hostile or unlucky conditions: a forged first hit,
Ctrl-C while waiting on a peer, a shared-memory segment another user could
write, a controller with a sample time of its own, and parameters at the
edges. Each test failed before its fix.
"""

from __future__ import annotations

import contextlib
import os
import select
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path

import numpy as np
import pytest
from test_transport import (
    GAINS,
    PEERS,
    SIGNALS,
    assert_bit_identical,
    case_study_plant,
    controller_process,
    run_loop,
    served_pid,
    shm_name,
    unlink_segment,
)

import blockbridge as bb
from blockbridge import _shm, _wire, transport
from conftest import load_example

pid_example = load_example("python_pid")
HANG_AT = 50  # the controller stops answering at this step


@contextmanager
def hanging_controller(mode: str) -> Iterator[str]:
    """A second process whose PID answers steps 0..HANG_AT-1, then sleeps;
    yields what the plant connects to (HOST:PORT, or the segment name)."""
    name = shm_name("hang")
    where = ["--shm", name] if mode == "shm" else ["--udp-local", "0", "--framed"]
    try:
        with controller_process(where, f"{PEERS}:HangsAt", {"step": HANG_AT, **GAINS}) as (_, at):
            yield name if mode == "shm" else at
    finally:
        unlink_segment(name)


def external(mode: str, at: str, **options: float) -> bb.blocks.UdpController | bb.blocks.ShmController:
    if mode == "shm":
        return bb.blocks.ShmController(at, **options)  # type: ignore[arg-type]
    return bb.blocks.UdpController(at, **options)  # type: ignore[arg-type]


class PhiSink(bb.Block):
    """A Python block reading phi: the diagram then runs holding the GIL."""

    def __init__(self) -> None:
        super().__init__(inputs={"phi": 1}, outputs={}, name="phi_sink")


class Forger(bb.Block):
    """A sink in the plant's diagram that, at steps 100..104, sends the
    controller a framed first hit from another socket: a local process
    trying to take the run over."""

    def __init__(self, at: str) -> None:
        super().__init__(inputs={"phi": 1}, outputs={}, name="forger")
        host, port = at.split(":")
        self.target = (host, int(port))
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)
        self.sent = 0

    def outputs(self, ctx: bb.Context, u: dict, y: dict) -> None:
        if 100 <= ctx.step < 105:
            forged = _wire.Request(
                _wire.KIND_STEP, _wire.FLAG_FIRST_HIT, 1, 0, 0.0, 1e-3, 1e-3, (0.0, 0.0, 0.5, 0.0)
            )
            self.sock.sendto(_wire.encode_request(forged, True), self.target)
            self.sent += 1


# -- 9.4: a forged first hit does not take the run over ------------------------------
def test_a_forged_first_hit_is_refused_and_the_real_plant_completes_bit_identical() -> None:
    reference = run_loop(pid_example.PythonPID(**GAINS), duration=1.0)
    with controller_process(["--udp-local", "0", "--framed"], served_pid(), GAINS) as (proc, at):
        ctrl = bb.blocks.UdpController(at, timeout_ms=5000)
        plant = case_study_plant()
        sim = bb.Simulation(plant)
        sim.close_loop(ctrl)
        forger = Forger(at)
        sink = sim.add(forger)
        sim.connect(plant.output("phi"), sink.input("phi"))
        result = sim.run(1.0)
        out, err = proc.communicate(timeout=20)
    assert result.completed
    for name in SIGNALS:
        np.testing.assert_array_equal(result[name], reference[name], err_msg=name)
    assert forger.sent == 5
    with pytest.raises(BlockingIOError):
        forger.sock.recvfrom(64)  # the forger got no answer
    forger.sock.close()
    assert "runs=1 requests=1001" in out and "foreign=5" in out, out
    assert "refused a new run from 127.0.0.1:" in err and "counted as foreign" in err, err
    assert ctrl.counters["foreign"] == 0 and ctrl.counters["replies"] == 1001


# -- 9.5: Ctrl-C while waiting on a peer -----------------------------------------------
def signal_from_a_timer_thread(delay: float, pid: int, sent: list[float]) -> threading.Timer:
    def fire() -> None:
        sent.append(time.monotonic())
        os.kill(pid, signal.SIGINT)

    timer = threading.Timer(delay, fire)
    timer.start()
    return timer


@pytest.mark.parametrize("mode", ["udp", "shm"])
@pytest.mark.parametrize("python_block", [False, True], ids=["cpp-only", "with-python-block"])
def test_ctrl_c_during_a_wait_on_the_peer_stops_the_run_at_once(mode: str, python_block: bool) -> None:
    with hanging_controller(mode) as at:
        ctrl = external(mode, at, timeout_ms=20000)
        plant = case_study_plant()
        sim = bb.Simulation(plant)
        sim.close_loop(ctrl)
        if python_block:
            sink = sim.add(PhiSink())
            sim.connect(plant.output("phi"), sink.input("phi"))
        sent: list[float] = []
        if python_block:
            # The run holds the GIL, so no Python thread here could fire: a
            # second process sends the signal and says when.
            timer = subprocess.Popen(
                [
                    sys.executable,
                    "-c",
                    "import os, signal, time; time.sleep(0.5); print(time.monotonic(), flush=True); "
                    f"os.kill({os.getpid()}, signal.SIGINT)",
                ],
                stdout=subprocess.PIPE,
                text=True,
            )
        else:
            thread = signal_from_a_timer_thread(0.5, os.getpid(), sent)
        with pytest.raises(KeyboardInterrupt) as err:
            sim.run(5.0)
        caught = time.monotonic()
        if python_block:
            sent.append(float(timer.communicate(timeout=10)[0]))
        else:
            thread.join()
    assert caught - sent[0] < 0.5, f"the run went on {caught - sent[0]:.3f} s after Ctrl-C"
    partial = err.value.partial_result  # type: ignore[attr-defined]
    assert partial.stop == "interrupted" and partial.steps == HANG_AT
    assert np.isfinite(partial["phi"]).all() and len(partial["phi"]) == HANG_AT


@pytest.mark.parametrize("mode", ["framed", "shm"])
def test_ctrl_c_stops_cartpole_sim_waiting_on_its_peer(cartpole_sim: Path, tmp_path: Path, mode: str) -> None:
    with hanging_controller("shm" if mode == "shm" else "udp") as at:
        link = ["--shm", at] if mode == "shm" else ["--udp-remote", at, "--framed"]
        csv = tmp_path / "log.csv"
        proc = subprocess.Popen(
            [str(cartpole_sim), *link, "--timeout-ms", "20000", "--csv", str(csv)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        sent: list[float] = []
        thread = threading.Timer(
            1.0, lambda: (sent.append(time.monotonic()), proc.send_signal(signal.SIGINT))
        )
        thread.start()
        try:
            _, err = proc.communicate(timeout=15)
        finally:
            if proc.poll() is None:
                proc.kill()
        exited = time.monotonic()
        thread.join()
    assert proc.returncode == 130, err
    assert exited - sent[0] < 0.5, f"cartpole_sim went on {exited - sent[0]:.3f} s after Ctrl-C"
    assert f"interrupted at t = {(HANG_AT - 1) * 1e-3:g} s" in err, err
    rows = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert rows.shape == (HANG_AT, 6) and rows[-1, 0] == pytest.approx((HANG_AT - 1) * 1e-3)


@pytest.mark.parametrize("mode", ["udp", "shm"])
def test_ctrl_c_stops_a_served_controller_waiting_for_its_plant(mode: str) -> None:
    name = shm_name("serve")
    where = ["--shm", name] if mode == "shm" else ["--udp-local", "0", "--framed"]
    try:
        with controller_process(where, served_pid(), GAINS) as (proc, _):
            time.sleep(0.2)  # inside its wait for a request
            sent = time.monotonic()
            proc.send_signal(signal.SIGINT)
            assert proc.stderr is not None
            readable, _, _ = select.select([proc.stderr], [], [], 10.0)
            said = time.monotonic()  # the interpreter's teardown after it is not timed
            line = proc.stderr.readline() if readable else ""
            _, err = proc.communicate(timeout=10)
        assert proc.returncode == 130 and line == "served: interrupted\n", (proc.returncode, line, err)
        assert said - sent < 0.5, f"the controller went on waiting {said - sent:.3f} s after Ctrl-C"
        assert not os.path.exists(_shm.segment_path(name)), "the segment is unlinked"
    finally:
        unlink_segment(name)


# -- 9.8: a segment another user could write is refused ----------------------------
@pytest.mark.parametrize("how", ["other-owner", "world-writable"])
def test_the_shm_plant_refuses_a_segment_that_is_not_private(how: str) -> None:
    if how == "other-owner" and os.geteuid() != 0:
        pytest.skip("giving a file to another uid needs root")
    name = shm_name("owner")
    endpoint = _shm.ShmEndpoint(name)  # a live controller's segment ...
    try:
        if how == "other-owner":
            os.chown(endpoint.path, 54321, -1)  # ... that another user made
        else:
            os.chmod(endpoint.path, 0o666)  # ... that anyone may write
        ctrl = bb.blocks.ShmController(name, timeout_ms=200, startup_timeout_ms=200)
        sim = bb.Simulation(bb.CartPole(phi0=0.01))
        sim.close_loop(ctrl)
        with pytest.raises(bb.TransportError) as err:
            sim.run(0.01)
    finally:
        endpoint.close()
        unlink_segment(name)
    message = str(err.value)
    assert err.value.callback == "initialize", message
    expected = (
        f"it belongs to uid 54321, not to this process's uid {os.geteuid()}"
        if how == "other-owner"
        else ("its mode is 0666, so other users may open it")
    )
    assert f"shared memory '/{name}' is refused: {expected}" in message, message


# -- 10.5: the controller's sample time -------------------------------------------
@pytest.mark.parametrize("mode", ["udp", "shm"])
def test_the_plant_adopts_a_served_controllers_sample_time(mode: str) -> None:
    def run_gently(controller: bb.Block | bb.NativeBlock) -> bb.Result:
        # At 100 Hz this PID loses the pendulum after the usual 0.5 N*s kick: a smaller one.
        sim = bb.Simulation(bb.CartPole(phi0=0.1, force_limit=40.0, disturbances=[bb.impulse(1.0, 0.2)]))
        sim.close_loop(controller)
        return sim.run(2.0)

    reference = run_gently(pid_example.PythonPID(**GAINS, sample_time=0.01))
    assert reference.completed
    name = shm_name("rate")
    where = ["--shm", name] if mode == "shm" else ["--udp-local", "0", "--framed"]
    try:
        with controller_process(where, served_pid(), {**GAINS, "sample_time": 0.01}) as (_, at):
            ctrl = external(mode, name if mode == "shm" else at, timeout_ms=5000)
            result = run_gently(ctrl)
    finally:
        unlink_segment(name)
    assert_bit_identical(result, reference)
    assert ctrl.sample_period == 0.01
    assert ctrl.counters["requests"] == ctrl.counters["replies"] == 201  # hits at 0, 10 ms, ..., 2 s


def test_a_sample_time_that_differs_from_the_controllers_is_refused() -> None:
    with controller_process(
        ["--udp-local", "0", "--framed"], served_pid(), {**GAINS, "sample_time": 0.01}
    ) as (
        _,
        at,
    ):
        ctrl = bb.blocks.UdpController(at, sample_time=0.002, timeout_ms=5000)
        sim = bb.Simulation(case_study_plant())
        sim.close_loop(ctrl)
        with pytest.raises(bb.TransportError) as err:
            sim.run(1.0)
    message = str(err.value)
    assert "the controller runs at sample time 0.01 s, this block at 0.002 s" in message, message
    assert "sample_time=0.01, or none to adopt" in message, message
    assert err.value.partial_result.steps == 0  # type: ignore[attr-defined]


# -- 9.9: parameters at the edges ---------------------------------------------------
@pytest.mark.parametrize("mode", ["udp", "shm"])
def test_timeouts_too_long_for_the_clock_mean_wait(mode: str) -> None:
    """1e13 ms overflowed the clock's int64 nanoseconds into a past deadline:
    a plant whose controller was not up yet gave up at once. The controller
    here starts 0.3 s after the plant."""
    name = shm_name("long")
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]  # free, and nothing listens there until the controller starts
    where = ["--shm", name] if mode == "shm" else ["--udp-local", str(port), "--framed"]
    ctrl = external(
        mode, name if mode == "shm" else f"127.0.0.1:{port}", timeout_ms=1e13, startup_timeout_ms=1e13
    )
    sim = bb.Simulation(case_study_plant())
    sim.close_loop(ctrl)
    with ExitStack() as later:
        timer = threading.Timer(
            0.3, lambda: later.enter_context(controller_process(where, served_pid(), GAINS))
        )
        timer.start()
        try:
            result = sim.run(0.05)
        finally:
            timer.join()
            unlink_segment(name)
    assert result.completed and ctrl.counters["replies"] == 51 and ctrl.counters["timeouts"] == 0


@pytest.mark.parametrize("remote", [("h", "x"), ("127.0.0.1", 9000.5), ("127.0.0.1",), 9000])
def test_a_remote_of_the_wrong_type_names_the_parameter(remote: object) -> None:
    with pytest.raises(bb.ParameterError) as err:
        bb.blocks.UdpController(remote)  # type: ignore[arg-type]
    message = str(err.value)
    assert "UdpController 'udp_controller': parameter 'remote'" in message, message
    assert repr(remote) in message and "(host: str, port: int)" in message, message


@pytest.mark.parametrize("flag", ["--udp-remote", "--shm"])
def test_cartpole_sim_refuses_an_empty_peer(cartpole_sim: Path, flag: str) -> None:
    proc = subprocess.run([str(cartpole_sim), flag, ""], capture_output=True, text=True, timeout=30)
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    assert f"{flag}: must not be empty" in proc.stderr, proc.stderr
    assert "summary:" not in proc.stdout  # the built-in PID did not run instead


def test_cartpole_sim_with_its_udp_port_taken_is_a_usage_error(cartpole_sim: Path) -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as taken:
        taken.bind(("127.0.0.1", 0))
        port = taken.getsockname()[1]
        proc = subprocess.run(
            [str(cartpole_sim), "--udp-remote", "127.0.0.1:9", "--udp-local", str(port)],
            capture_output=True,
            text=True,
            timeout=30,
        )
    assert proc.returncode == 2, proc.stderr
    assert f"--udp-local: udp bind 127.0.0.1:{port}: Address already in use" in proc.stderr, proc.stderr


def test_a_peer_of_another_protocol_version_is_named_in_the_timeout() -> None:
    """Version 1 replies (no sample period) are dropped, and the error says why none was taken."""
    peer = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    peer.bind(("127.0.0.1", 0))
    peer.settimeout(5.0)

    def answer_in_version_1() -> None:
        with contextlib.suppress(OSError):
            data, sender = peer.recvfrom(256)
            _, request = _wire.decode_request(data, True)
            assert request is not None
            v1 = struct.pack("<IHBBQd", _wire.MAGIC, 1, _wire.KIND_REPLY, 0, request.seq, 1.0)
            peer.sendto(v1, sender)

    thread = threading.Thread(target=answer_in_version_1)
    thread.start()
    try:
        ctrl = bb.blocks.UdpController(peer.getsockname(), timeout_ms=300, startup_timeout_ms=300)
        sim = bb.Simulation(bb.CartPole(phi0=0.01))
        sim.close_loop(ctrl)
        with pytest.raises(bb.TransportError) as err:
            sim.run(0.01)
    finally:
        thread.join(10)
        peer.close()
    assert (
        "no reply within 300 ms (the peer answers in protocol version 1, this block speaks version 3: "
        "update blockbridge at both ends)"
    ) in str(err.value), err.value
    assert ctrl.counters["bad_version"] == 1


def test_serve_refuses_a_block_with_a_sample_offset() -> None:
    """Only the period travels: a block with an offset would be called at the wrong steps."""
    block = pid_example.PythonPID(kp=1.0, sample_time=(0.01, 0.005))
    with pytest.raises(ValueError, match=r"sample_time offset 0.005 cannot be served"):
        transport.serve(block, udp_local_port=0, idle_timeout=0.1)
