"""External controllers over UDP and shared memory: a second process runs the
controller, the plant (a Simulation or cartpole_sim) runs here, in lockstep.

Loopback only; free ports (port 0, read back); shared-memory segments are
unlinked even when a test fails.
"""

from __future__ import annotations

import contextlib
import importlib.util
import json
import math
import os
import select
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

import blockbridge as bb
from blockbridge import _core, _shm, _wire, transport
from blockbridge import _serve as transport_serve
from conftest import ROOT, load_example

pid_example = load_example("python_pid")
PEERS = ROOT / "tests" / "python" / "transport_peers.py"
GAINS = {"kp": 100.0, "ki": 20.0, "kd": 20.0, "n": 80.0, "u_min": -30.0, "u_max": 30.0}
SIGNALS = ("x", "x_dot", "phi", "phi_dot", "force")


# -- helpers --------------------------------------------------------------------
def case_study_plant() -> bb.CartPole:
    return bb.CartPole(
        phi0=0.1, force_limit=40.0, disturbances=[bb.impulse(1.0, 0.5), bb.impulse(3.0, -0.3, at="cart")]
    )


def run_loop(controller: bb.Block | bb.NativeBlock, duration: float = 5.0) -> bb.Result:
    plant = case_study_plant()
    sim = bb.Simulation(plant)
    sim.close_loop(controller)
    return sim.run(duration)


def shm_name(tag: str) -> str:
    return f"bb_pytest_{tag}_{os.getpid()}_{time.monotonic_ns() % 10**9}"


def unlink_segment(name: str) -> None:
    with contextlib.suppress(FileNotFoundError):
        os.unlink(_shm.segment_path(name))


def child_env() -> dict[str, str]:
    """The environment for a second process: the same blockbridge as this one."""
    env = dict(os.environ)
    package_root = str(Path(bb.__file__).resolve().parents[1])
    env["PYTHONPATH"] = os.pathsep.join(p for p in (package_root, env.get("PYTHONPATH", "")) if p)
    return env


@contextmanager
def controller_process(
    where: list[str], controller: str, args: dict | None = None, *extra: str
) -> Iterator[tuple[subprocess.Popen[str], str]]:
    """`python -m blockbridge.transport` in a second process; yields it and
    what it listens on ("127.0.0.1:PORT" or "/name") once it is ready."""
    cmd = [sys.executable, "-m", "blockbridge.transport", *where, "--controller", controller]
    cmd += ["--args", json.dumps(args or {}), "--idle-timeout", "20", *extra]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=child_env())
    try:
        ready, _, _ = select.select([proc.stdout], [], [], 30.0)
        line = proc.stdout.readline() if ready and proc.stdout else ""
        if not line.startswith("ready "):
            proc.kill()
            pytest.fail(f"the controller process did not start: {line!r} {proc.communicate(timeout=10)}")
        yield proc, line.split()[2]
    finally:
        if proc.poll() is None:
            proc.terminate()
        try:
            proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()


def served_pid() -> str:
    return f"{PEERS}:PythonPID"


def assert_bit_identical(a: bb.Result, b: bb.Result) -> None:
    for name in SIGNALS:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)


@pytest.fixture(scope="module")
def reference() -> dict[str, bb.Result]:
    cpp = run_loop(bb.blocks.PID(**GAINS))
    py = run_loop(pid_example.PythonPID(**GAINS))
    assert cpp.completed and np.abs(cpp["force"]).max() == pytest.approx(30.0)  # limits exercised
    return {"cpp": cpp, "py": py}


# -- the case study through a second process ------------------------------------
def test_in_process_python_and_cpp_pid_are_bit_identical(reference: dict[str, bb.Result]) -> None:
    assert_bit_identical(reference["py"], reference["cpp"])


@pytest.mark.parametrize("framed", [True, False], ids=["framed", "raw"])
def test_udp_second_process_gives_the_in_process_pid_trajectory(
    reference: dict[str, bb.Result], framed: bool
) -> None:
    with controller_process(["--udp-local", "0", *(["--framed"] if framed else [])], served_pid(), GAINS) as (
        proc,
        at,
    ):
        ctrl = bb.blocks.UdpController(at, framed=framed, timeout_ms=5000)
        result = run_loop(ctrl)
        if not framed:  # no run boundaries in raw mode: a pause starts a new run
            time.sleep(transport_serve.RAW_NEW_RUN_GAP + 0.1)
            again = run_loop(ctrl)
            assert_bit_identical(again, result)
        out, _ = proc.communicate(timeout=20) if framed else ("", "")
    assert result.completed
    if framed:
        assert_bit_identical(result, reference["cpp"])
        assert "runs=1 requests=5001" in out and "end=bye" in out, out
    else:
        for name in SIGNALS:
            np.testing.assert_allclose(result[name], reference["cpp"][name], rtol=0, atol=1e-12, err_msg=name)
    counters = ctrl.counters
    assert counters["requests"] == counters["replies"] == 5001
    assert sum(v for k, v in counters.items() if k not in ("requests", "replies")) == 0, counters


def test_shm_second_process_gives_the_in_process_pid_trajectory(reference: dict[str, bb.Result]) -> None:
    name = shm_name("pid")
    try:
        with controller_process(["--shm", name], served_pid(), GAINS) as (proc, at):
            assert at == "/" + name
            ctrl = bb.blocks.ShmController(name, timeout_ms=5000, record_round_trips=100)
            result = run_loop(ctrl)
            out, _ = proc.communicate(timeout=20)
        assert_bit_identical(result, reference["cpp"])
        assert_bit_identical(result, reference["py"])
        assert ctrl.counters["replies"] == 5001 and ctrl.counters["timeouts"] == 0
        assert len(ctrl.round_trips_ns) == 100 and np.all(ctrl.round_trips_ns > 0)
        assert "end=bye" in out, out
        assert not os.path.exists(_shm.segment_path(name)), "the controller unlinks its segment"
    finally:
        unlink_segment(name)


def test_ctx_and_request_stop_reach_the_served_block() -> None:
    """A served block sees t, step, state; its request_stop ends the plant's run."""
    got: dict[str, object] = {}
    recorder = load_peers().FullStateRecorder()

    with transport.Server(udp_local_port=0) as server:
        thread = threading.Thread(target=lambda: got.update(stats=server.serve(recorder, idle_timeout=10)))
        thread.start()
        ctrl = bb.blocks.UdpController(("127.0.0.1", server.port), sample_time=0.002)
        sim = bb.Simulation(bb.CartPole(phi0=0.05))
        sim.close_loop(ctrl)
        result = sim.run(2.0)
        thread.join(20)
    stats = got["stats"]
    assert isinstance(stats, transport.ServeStats)
    assert result.stop == "stop condition" and "requested a stop" in result.reason
    assert result.steps == 251  # the request at step 250 asked, that step completed
    assert stats.requests == 126 and stats.end == "bye"  # hits at steps 0, 2, ..., 250


def load_peers() -> ModuleType:
    spec = importlib.util.spec_from_file_location("transport_peers_local", PEERS)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


# -- the standalone executable as the plant ----------------------------------------
def read_csv(path: Path) -> np.ndarray:
    return np.loadtxt(path, delimiter=",", skiprows=1)


@pytest.mark.parametrize("mode", ["framed", "shm"])
def test_cartpole_sim_plant_with_a_python_controller_is_bit_identical(
    cartpole_sim: Path, tmp_path: Path, mode: str
) -> None:
    """No Python in the plant's process: the C++ plant, a Python PID elsewhere."""
    case = ["--lpf-hz", "20", "--impulse", "2:1", "--impulse", "6:1", "--duration", "8"]
    own = subprocess.run(
        [str(cartpole_sim), *case, "--csv", str(tmp_path / "own.csv")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert own.returncode == 0, own.stderr
    name = shm_name("sim")
    where = ["--shm", name] if mode == "shm" else ["--udp-local", "0", "--framed"]
    try:
        with controller_process(where, served_pid(), {"kp": 100.0, "ki": 20.0, "kd": 20.0}) as (_, at):
            link = ["--shm", name] if mode == "shm" else ["--udp-remote", at, "--framed"]
            ext = subprocess.run(
                [str(cartpole_sim), *case, *link, "--timeout-ms", "5000", "--csv", str(tmp_path / "ext.csv")],
                capture_output=True,
                text=True,
                timeout=60,
            )
        assert ext.returncode == 0, ext.stderr
        assert (tmp_path / "ext.csv").read_bytes() == (tmp_path / "own.csv").read_bytes()
        transport_line = next(line for line in ext.stdout.splitlines() if line.startswith("transport:"))
        assert "requests=8001 replies=8001 timeouts=0" in transport_line, transport_line
        assert ext.stdout.strip().splitlines()[-1].startswith("summary:")
    finally:
        unlink_segment(name)


def test_a_terminated_controller_process_unlinks_its_segment() -> None:
    name = shm_name("term")
    try:
        with controller_process(["--shm", name], served_pid(), GAINS) as (proc, _):
            assert os.path.exists(_shm.segment_path(name))
            proc.terminate()
            assert proc.wait(timeout=10) == 128 + 15
        assert not os.path.exists(_shm.segment_path(name))
    finally:
        unlink_segment(name)


def test_cartpole_sim_without_its_controller_fails_clearly(cartpole_sim: Path, tmp_path: Path) -> None:
    name = shm_name("none")
    proc = subprocess.run(
        [str(cartpole_sim), "--shm", name, "--startup-timeout-ms", "50", "--csv", str(tmp_path / "x.csv")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 3
    assert "start it first" in proc.stderr, proc.stderr
    assert "transport: shm" in proc.stdout


# -- timeout policies and a controller that dies -----------------------------------
# Answers to steps 100 and 300 come 120 ms late, with an 80 ms timeout: the
# next step's request waits behind them but is answered within its own
# (40 ms to spare either way).
SLOW = {"slow": [100, 300], "delay": 0.12, **GAINS}


@pytest.mark.parametrize("policy", ["hold", "zero", "abort"])
def test_timeout_policies(policy: str) -> None:
    with controller_process(["--udp-local", "0", "--framed"], f"{PEERS}:SlowPID", SLOW) as (_, at):
        ctrl = bb.blocks.UdpController(at, timeout_ms=80, on_timeout=policy)
        plant = case_study_plant()
        sim = bb.Simulation(plant)
        sim.close_loop(ctrl)
        if policy == "abort":
            with pytest.raises(bb.TransportError, match="no reply within 80 ms") as err:
                sim.run(0.5)
            assert at in str(err.value) and "on_timeout = abort" in str(err.value)
            partial = err.value.partial_result  # type: ignore[attr-defined]
            assert partial.steps == 100 and partial.stop == "error"
            return
        result = sim.run(0.5)
    force = result["force"]
    counters = ctrl.counters
    assert result.completed
    assert counters["timeouts"] == 2 and counters["late"] == 2, counters
    for k in (100, 300):
        assert force[k] == (force[k - 1] if policy == "hold" else 0.0), (k, force[k - 1 : k + 2])
        assert force[k + 1] != force[k]  # back to fresh answers


@pytest.mark.parametrize("mode", ["udp", "shm"])
def test_a_controller_that_dies_mid_run_ends_it_with_a_clear_error(mode: str) -> None:
    name = shm_name("dies")
    where = ["--shm", name] if mode == "shm" else ["--udp-local", "0", "--framed"]
    try:
        with controller_process(where, f"{PEERS}:DiesAt", {"step": 500, **GAINS}) as (proc, at):
            ctrl = (
                bb.blocks.ShmController(name, timeout_ms=10000)
                if mode == "shm"
                else bb.blocks.UdpController(at, timeout_ms=10000)
            )
            sim = bb.Simulation(case_study_plant())
            sim.close_loop(ctrl)
            start = time.monotonic()
            with pytest.raises(bb.TransportError) as err:
                sim.run(5.0)
            assert time.monotonic() - start < 5.0, "noticed at once, not at the 10 s timeout"
            assert proc.wait(timeout=10) == 7
        message = str(err.value)
        assert ("connection refused" if mode == "udp" else "the controller is gone") in message, message
        assert err.value.block == ctrl.name and err.value.callback == "outputs"
        partial = err.value.partial_result  # type: ignore[attr-defined]
        assert partial.steps == 500 and partial.stop == "error"
        assert np.isfinite(partial["phi"]).all()
    finally:
        unlink_segment(name)


# -- bad datagrams at the plant ----------------------------------------------------
class HostilePeer:
    """A framed peer in a thread: before each answer it sends what `junk(seq)` returns."""

    def __init__(self, junk: Callable[[int, int], list[tuple[bytes, bool]]], force: float = 1.0) -> None:
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.05)
        self.other = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.other.bind(("127.0.0.1", 0))
        self.junk, self.force = junk, force
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._loop, daemon=True)
        self.thread.start()

    @property
    def at(self) -> str:
        return f"127.0.0.1:{self.sock.getsockname()[1]}"

    def _loop(self) -> None:
        k = 0
        while not self.stop.is_set():
            try:
                data, sender = self.sock.recvfrom(256)
            except TimeoutError:
                continue
            status, req = _wire.decode_request(data, True)
            if status != _wire.OK or req is None or req.kind != _wire.KIND_STEP:
                continue
            for datagram, foreign in self.junk(req.seq, k):
                (self.other if foreign else self.sock).sendto(datagram, sender)
            self.sock.sendto(_wire.encode_reply(0, req.seq, self.force, True), sender)
            k += 1

    def close(self) -> None:
        self.stop.set()
        self.thread.join(5)
        self.sock.close()
        self.other.close()


def good(seq: int) -> bytes:
    return _wire.encode_reply(0, seq, 1.0, True)


JUNK: dict[str, Callable[[int, int], list[tuple[bytes, bool]]]] = {
    "short": lambda seq, k: [(good(seq)[:-1], False)],
    "long": lambda seq, k: [(good(seq) + b"\0", False)],
    "bad_magic": lambda seq, k: [(b"XXXX" + good(seq)[4:], False)],
    "bad_version": lambda seq, k: [(good(seq)[:4] + b"\x01\x00" + good(seq)[6:], False)],  # version 1
    "bad_kind": lambda seq, k: [(good(seq)[:6] + b"\x01" + good(seq)[7:], False)],
    "out_of_order": lambda seq, k: [(good(seq + 7), False)],
    "duplicate": lambda seq, k: [(good(seq - 1), False)] if k > 0 else [],
    "foreign": lambda seq, k: [(good(seq), True)],
    "empty": lambda seq, k: [(b"", False)],
}
EXPECTED = {"empty": "short"}


@pytest.mark.parametrize("kind", sorted(JUNK))
def test_each_bad_datagram_class_is_counted_and_dropped(kind: str) -> None:
    peer = HostilePeer(JUNK[kind])
    try:
        ctrl = bb.blocks.UdpController(peer.at, timeout_ms=5000)
        sim = bb.Simulation(bb.CartPole(phi0=0.01))
        sim.close_loop(ctrl)
        result = sim.run(0.049)  # 50 steps
    finally:
        peer.close()
    counters = ctrl.counters
    name = EXPECTED.get(kind, kind)
    assert result.completed and np.all(result["force"] == 1.0)  # only the real answers were used
    assert counters[name] == (49 if kind == "duplicate" else 50), counters
    assert counters["replies"] == 50 and counters["timeouts"] == 0
    if name in ("short", "long", "bad_magic", "bad_version", "bad_kind"):
        assert counters["malformed"] == counters[name]


def test_a_nan_force_is_the_non_finite_force_error() -> None:
    peer = HostilePeer(lambda seq, k: [], force=math.nan)
    try:
        ctrl = bb.blocks.UdpController(peer.at)
        sim = bb.Simulation(bb.CartPole(phi0=0.01))
        sim.close_loop(ctrl)
        with pytest.raises(bb.NonFiniteSignalError, match="received force nan") as err:
            sim.run(0.1)
    finally:
        peer.close()
    assert ctrl.counters["non_finite"] == 1
    assert err.value.partial_result.steps == 0  # type: ignore[attr-defined]


def test_parameters_are_checked() -> None:
    with pytest.raises(bb.ParameterError, match="remote"):
        bb.blocks.UdpController("nowhere:1")
    with pytest.raises(bb.ParameterError, match="on_timeout"):
        bb.blocks.UdpController("127.0.0.1:9", on_timeout="retry")
    with pytest.raises(bb.ParameterError, match="timeout"):
        bb.blocks.UdpController("127.0.0.1:9", timeout_ms=0)
    with pytest.raises(bb.ParameterError, match="shared-memory name"):
        bb.blocks.ShmController("a/b")
    ctrl = bb.blocks.ShmController(shm_name("missing"), startup_timeout_ms=20)
    sim = bb.Simulation(bb.CartPole())
    sim.close_loop(ctrl)
    with pytest.raises(bb.TransportError, match="start it first"):
        sim.run(0.01)


# -- bad requests at the controller ------------------------------------------------
def test_serve_drops_bad_requests_and_answers_the_good_ones() -> None:
    result: dict[str, transport.ServeStats] = {}
    block = pid_example.PythonPID(kp=2.0)
    version_hint = pytest.warns(RuntimeWarning, match="serve got protocol version 9 requests")
    with version_hint, transport.Server(udp_local_port=0) as server:
        thread = threading.Thread(target=lambda: result.update(stats=server.serve(block, idle_timeout=10)))
        thread.start()
        plant = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        stranger = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        plant.settimeout(5)
        to = ("127.0.0.1", server.port)

        def request(seq: int, phi: float, flags: int = 0, kind: int = _wire.KIND_STEP) -> bytes:
            r = _wire.Request(kind, flags, seq, seq, seq * 1e-3, 1e-3, 1e-3, (0.0, 0.0, phi, 0.0))
            return _wire.encode_request(r, True)

        def ask(data: bytes) -> _wire.Reply:
            plant.sendto(data, to)
            status, reply = _wire.decode_reply(plant.recv(256), True)
            assert status == _wire.OK and reply is not None
            return reply

        assert ask(request(0, 0.5, _wire.FLAG_FIRST_HIT)).force == -1.0
        bad = request(1, 0.25)
        for junk in (bad[:-1], bad + b"\0", b"XXXX" + bad[4:], bad[:4] + b"\x09\x00" + bad[6:]):
            plant.sendto(junk, to)
        plant.sendto(bad[:6] + b"\x03" + bad[7:], to)  # a reply kind
        plant.sendto(request(1, math.nan), to)
        stranger.sendto(request(1, 0.25), to)  # mid-run, from someone else
        assert ask(request(1, 0.25)).force == -0.5
        assert ask(request(1, 0.25)).force == -0.5  # repeated: answered again, not recomputed
        plant.sendto(request(0, 0.9), to)  # stale
        assert ask(request(2, 0.125)).seq == 2
        plant.sendto(request(3, 0.0, kind=_wire.KIND_BYE), to)
        thread.join(10)
        plant.close()
        stranger.close()
    stats = result["stats"]
    assert stats.end == "bye" and stats.requests == 3 and stats.resent == 1
    assert stats.dropped == {
        "short": 1,
        "long": 1,
        "bad magic": 1,
        "bad version": 1,
        "bad kind": 1,
        "non-finite": 1,
        "foreign": 1,
        "stale": 1,
    }


def test_serve_rejects_blocks_it_cannot_drive() -> None:
    class Odd(bb.Block):
        def __init__(self) -> None:
            super().__init__(inputs={"theta": 1}, outputs={"force": 1})

    with transport.Server(udp_local_port=0) as server, pytest.raises(ValueError, match="theta"):
        server.serve(Odd(), idle_timeout=0.01)
    with pytest.raises(ValueError, match="exactly one of"):
        transport.Server()


def test_shared_memory_layout_is_the_documented_one() -> None:
    """_shm takes its offsets from the C++ struct; they are the ones shm_channel.hpp documents."""
    documented = {
        **{"magic": 0, "version": 4, "size": 8, "state": 12, "controller_pid": 16, "plant_pid": 20},
        **{"sensor_count": 24, "actuator_count": 28},
        **{"req_begin": 64, "req_seq": 68, "req_waiting": 72, "req_kind": 76, "req_flags": 80},
        **{"step": 88, "t": 96, "period": 104, "dt": 112},
        **{"rep_seq": 128, "rep_waiting": 132, "rep_flags": 136, "rep_period": 144},
        **{"sensors": 192, "actuators": 704},
    }
    assert documented == _shm.LAYOUT
    assert _shm.SIZE == 1216 and int.from_bytes(b"BBS1", "little") == _shm.SHM_MAGIC and _shm.SHM_VERSION == 3
    cpp = _core._transport_shm_layout()
    assert all(cpp[field] == offset for field, offset in documented.items())


def test_a_leftover_segment_of_a_dead_controller_is_replaced() -> None:
    name = shm_name("leftover")
    try:
        with open(_shm.segment_path(name), "wb") as f:  # as if a controller (pid 0: no process) died
            words = (_shm.SHM_MAGIC, 1, 256, 1, 0)  # magic, version, size, state ready, controller pid 0
            f.write(b"".join(w.to_bytes(4, "little") for w in words) + bytes(236))
        with transport.Server(shm=name) as server:
            assert server.segment == "/" + name
        assert not os.path.exists(_shm.segment_path(name))
        with open(_shm.segment_path(name), "wb") as f:
            f.write(b"not ours" * 10)
        with pytest.raises(FileExistsError, match="not a blockbridge segment"):
            transport.Server(shm=name)
    finally:
        unlink_segment(name)


@pytest.mark.parametrize("mode", ["udp", "shm"])
def test_an_exception_in_the_served_block_fails_the_plant_at_once(mode: str) -> None:
    class Breaks(bb.Block):
        def __init__(self) -> None:
            super().__init__(inputs={"phi": 1}, outputs={"force": 1})
            self.terminated = False

        def outputs(self, ctx: bb.Context, u: dict, y: dict) -> None:
            if ctx.step == 10:
                raise ValueError("controller bug")
            y["force"][0] = -10.0 * u["phi"][0]

        def terminate(self, ctx: bb.Context) -> None:
            self.terminated = True

    name = shm_name("breaks")
    block = Breaks()
    raised: list[BaseException] = []

    def run_server(server: transport.Server) -> None:
        try:
            server.serve(block, idle_timeout=10)
        except ValueError as err:
            raised.append(err)

    try:
        with transport.Server(shm=name) if mode == "shm" else transport.Server(udp_local_port=0) as server:
            thread = threading.Thread(target=run_server, args=(server,))
            thread.start()
            ctrl = (
                bb.blocks.ShmController(name, timeout_ms=10000)
                if mode == "shm"
                else bb.blocks.UdpController(("127.0.0.1", server.port), timeout_ms=10000)
            )
            sim = bb.Simulation(bb.CartPole(phi0=0.05))
            sim.close_loop(ctrl)
            start = time.monotonic()
            with pytest.raises(bb.TransportError, match="the controller failed") as err:
                sim.run(1.0)
            assert time.monotonic() - start < 5.0
            thread.join(10)
        assert err.value.partial_result.steps == 10  # type: ignore[attr-defined]
        assert len(raised) == 1 and str(raised[0]) == "controller bug" and block.terminated
    finally:
        unlink_segment(name)
