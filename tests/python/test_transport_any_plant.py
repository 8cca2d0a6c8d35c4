"""External controllers for any plant: links of other counts than the
cart-pole's 4 sensor values and 1 force, named ports on both ends, and the
errors when the two ends disagree on the counts.

The plants: two masses on springs written as a Python bb.Block, as a user
would (2 values each way), and the rotary (Furuta) pendulum on ODE,
bb.RotaryPendulum (4 values out, the voltage back).
"""

from __future__ import annotations

import os
import subprocess
from collections.abc import Callable, Sequence
from typing import Any

import control
import numpy as np
import pytest
from test_transport import PEERS, controller_process, load_peers, shm_name, unlink_segment

import blockbridge as bb
from blockbridge import _shm, _wire, transport

peers = load_peers()
DT = 1e-3


# -- plants written as Python blocks ---------------------------------------------
class TwoMasses(bb.Block):
    """Two unit masses, each on a spring to its wall and one between them; a
    force on each. Outputs the positions p1, p2; semi-implicit Euler at DT."""

    def __init__(self, p0: tuple[float, float] = (0.1, -0.05)) -> None:
        super().__init__(
            inputs={"f1": 1, "f2": 1},
            outputs={"p1": 1, "p2": 1},
            direct_feedthrough=False,
            state=[p0[0], p0[1], 0.0, 0.0],
        )
        self.dt = DT

    def outputs(self, ctx: bb.Context, u: dict, y: dict) -> None:
        y["p1"][0], y["p2"][0] = ctx.state[0], ctx.state[1]

    def update(self, ctx: bb.Context, u: dict) -> None:
        p1, p2, v1, v2 = ctx.state
        a1 = -20.0 * p1 + 5.0 * (p2 - p1) + u["f1"][0]
        a2 = -20.0 * p2 - 5.0 * (p2 - p1) + u["f2"][0]
        v1, v2 = v1 + DT * a1, v2 + DT * a2
        ctx.state[:] = (p1 + DT * v1, p2 + DT * v2, v1, v2)


# The Quanser QUBE-Servo 2 rotary pendulum's linear model (its workbook):
# state (theta, alpha, theta_dot, alpha_dot), alpha = 0 upright, input voltage.
FURUTA_SENSORS = ("theta", "alpha", "theta_dot", "alpha_dot")
FURUTA_ACTUATORS = ("voltage",)


def furuta_plant() -> Any:
    """The plant the Furuta transport test drives: the QUBE-Servo 2 on ODE,
    leaning 0.1 rad from upright."""
    return bb.RotaryPendulum(alpha0=0.1)


def balancing_gain(make_plant: Callable[[], Any]) -> list[float]:
    """A discrete LQR on the plant's own numerical linearization (one step of
    the plants protocol per column), so it fits any sign convention."""
    plant = make_plant()
    n, h = len(plant.state_names), 1e-6
    x0 = np.zeros(n)

    def step_from(x: np.ndarray, u: float) -> np.ndarray:
        plant.set_state(x)
        plant.step(u)
        return np.array(plant.state())

    base = step_from(x0, 0.0)
    ad = np.column_stack([(step_from(x0 + h * e, 0.0) - base) / h for e in np.eye(n)])
    bd = (step_from(x0, h) - base) / h
    k, _, _ = control.dlqr(ad, bd[:, None], np.diag([5.0, 1.0, 1.0, 1.0]), np.array([[1.0]]))
    return [float(v) for v in np.asarray(k).ravel()]


def closed_loop(
    plant: Any, controller: Any, sensors: Sequence[str], actuators: Sequence[str], duration: float
) -> bb.Result:
    """Plant and controller wired by port names; logs every sensor and actuator under its name."""
    sim = bb.Simulation(dt=DT)
    sim.add(plant)
    sim.add(controller)
    for name in sensors:
        sim.connect(plant.output(name), controller.input(name))
        sim.log(plant.output(name), name)
    for name in actuators:
        sim.connect(controller.output(name), plant.input(name))
        sim.log(controller.output(name), name)
    return sim.run(duration)


def assert_bit_identical(a: bb.Result, b: bb.Result) -> None:
    assert a.names == b.names
    for name in a.names:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)


def served(sensors: Sequence[str], actuators: Sequence[str]) -> list[str]:
    """The server's command-line names of the values (a plant written in Python
    holds the GIL through its run, so its controller serves from a second process)."""
    return ["--sensors", ",".join(sensors), "--actuators", ",".join(actuators)]


def stop_and_read(proc: subprocess.Popen[str]) -> str:
    """Ends a controller process that waits on (SIGTERM) and returns what it wrote to stderr."""
    proc.terminate()
    _, err = proc.communicate(timeout=10)
    return err


# -- 2 sensors, 2 actuators -------------------------------------------------------
TWO = {"sensors": ("p1", "p2"), "actuators": ("f1", "f2")}


@pytest.fixture(scope="module")
def two_by_two_reference() -> bb.Result:
    result = closed_loop(TwoMasses(), peers.TwoPD(), TWO["sensors"], TWO["actuators"], 1.0)
    assert result.completed and result.steps == 1001
    assert np.ptp(result["f2"]) > 0.5 and abs(result["p1"][-1]) < abs(result["p1"][0])  # it acts
    return result


@pytest.mark.parametrize("mode", ["framed", "raw", "shm"])
def test_two_sensors_two_actuators_are_bit_identical_to_in_process(
    two_by_two_reference: bb.Result, mode: str
) -> None:
    segment = shm_name("two")
    where = {
        "framed": ["--udp-local", "0", "--framed"],
        "raw": ["--udp-local", "0"],
        "shm": ["--shm", segment],
    }
    try:
        with controller_process(where[mode], f"{PEERS}:TwoPD", {}, *served(**TWO)) as (proc, at):
            if mode == "shm":
                ctrl = bb.blocks.ShmController(segment, timeout_ms=5000, **TWO)
            else:
                ctrl = bb.blocks.UdpController(at, framed=mode == "framed", timeout_ms=5000, **TWO)
            assert ctrl.sensors == TWO["sensors"] and ctrl.actuators == TWO["actuators"]
            assert [name for name, *_ in ctrl.inputs] == ["p1", "p2"]
            assert [name for name, _ in ctrl.outputs] == ["f1", "f2"]
            result = closed_loop(TwoMasses(), ctrl, TWO["sensors"], TWO["actuators"], 1.0)
            out = proc.communicate(timeout=20)[0] if mode != "raw" else ""  # raw UDP has no bye
        assert_bit_identical(result, two_by_two_reference)
        assert ctrl.counters["replies"] == 1001
        if mode != "raw":
            assert "runs=1 requests=1001" in out and "end=bye" in out, out
    finally:
        unlink_segment(segment)


# -- the Furuta plant: 4 values out, 1 back ------------------------------------------
@pytest.mark.parametrize("mode", ["udp", "shm"])
def test_a_udp_and_a_shm_controller_drive_the_furuta_plant_bit_identical_to_in_process(mode: str) -> None:
    """The issue's test: a second process balances the rotary pendulum over
    framed UDP and over shared memory, with the same trajectory, bit for bit,
    as the same controller in-process."""
    k = balancing_gain(furuta_plant)
    assert tuple(furuta_plant().state_names) == FURUTA_SENSORS  # K is in this order
    args = {"k": k, "sensors": list(FURUTA_SENSORS), "actuator": "voltage", "limit": 10.0}
    reference = closed_loop(
        furuta_plant(), peers.StateFeedback(**args), FURUTA_SENSORS, FURUTA_ACTUATORS, 2.0
    )
    assert reference.completed and reference["alpha"][0] == pytest.approx(0.1, abs=0.005)
    assert np.abs(reference["alpha"][-500:]).max() < 0.01, "the in-process LQR balances it"
    names = ["--sensors", ",".join(FURUTA_SENSORS), "--actuators", "voltage"]
    segment = shm_name("furuta")
    where = ["--shm", segment] if mode == "shm" else ["--udp-local", "0", "--framed"]
    try:
        with controller_process(where, f"{PEERS}:StateFeedback", args, *names) as (proc, at):
            names_kw = {"sensors": FURUTA_SENSORS, "actuators": FURUTA_ACTUATORS}
            ctrl = (
                bb.blocks.ShmController(segment, timeout_ms=5000, **names_kw)
                if mode == "shm"
                else bb.blocks.UdpController(at, timeout_ms=5000, **names_kw)
            )
            result = closed_loop(furuta_plant(), ctrl, FURUTA_SENSORS, FURUTA_ACTUATORS, 2.0)
            out, _ = proc.communicate(timeout=20)
        assert_bit_identical(result, reference)
        assert "runs=1 requests=2001" in out and "end=bye" in out, out
    finally:
        unlink_segment(segment)


# -- the two ends disagree -------------------------------------------------------------
def run_error(ctrl: Any, sensors: Sequence[str], actuators: Sequence[str]) -> str:
    """The message of the error that ends a closed loop around `ctrl` (the plant with its ports)."""
    plant = TwoMasses() if tuple(sensors) == TWO["sensors"] else furuta_plant()
    with pytest.raises(bb.TransportError) as err:
        closed_loop(plant, ctrl, sensors, actuators, 0.1)
    return str(err.value)


def test_a_framed_server_of_other_counts_fails_the_plant_at_once_naming_both() -> None:
    with controller_process(["--udp-local", "0", "--framed"], f"{PEERS}:TwoPD", {}, *served(**TWO)) as (
        proc,
        at,
    ):
        ctrl = bb.blocks.UdpController(
            at, timeout_ms=5000, sensors=FURUTA_SENSORS, actuators=FURUTA_ACTUATORS
        )
        message = run_error(ctrl, FURUTA_SENSORS, FURUTA_ACTUATORS)
        stderr = stop_and_read(proc)
    # At once, on the server's answer: not at the timeout.
    assert ctrl.counters["bad_counts"] == 1 and ctrl.counters["timeouts"] == 0, ctrl.counters
    assert (
        "the controller exchanges 2 sensor values and 2 actuator values; this block sends and expects "
        "4 sensor values and 1 actuator value (give both ends the same sensors and actuators)"
    ) in message, message
    assert at in message
    assert (
        "exchanges 4 sensor values and 1 actuator value; this server is set up for 2 sensor values and "
        "2 actuator values (sensors=['p1', 'p2'], actuators=['f1', 'f2'])"
    ) in stderr, stderr


def test_a_shm_segment_of_other_counts_is_refused_naming_both() -> None:
    name = shm_name("counts")
    try:
        with transport.Server(shm=name):  # the cart-pole's counts
            ctrl = bb.blocks.ShmController(name, startup_timeout_ms=500, **TWO)
            message = run_error(ctrl, TWO["sensors"], TWO["actuators"])
        assert (
            "the controller made the segment for 4 sensor values and 1 actuator value; this block sends and "
            "expects 2 sensor values and 2 actuator values"
        ) in message, message
    finally:
        unlink_segment(name)


def test_raw_udp_of_other_counts_says_what_size_came_back() -> None:
    args = {"k": [1.0, 1.0], "sensors": ["p1", "p2"], "actuator": "f1", "limit": 5.0}
    with controller_process(
        ["--udp-local", "0"], f"{PEERS}:StateFeedback", args, *served(["p1", "p2"], ["f1"])
    ) as (
        _,
        at,
    ):
        ctrl = bb.blocks.UdpController(at, framed=False, timeout_ms=300, startup_timeout_ms=300, **TWO)
        message = run_error(ctrl, TWO["sensors"], TWO["actuators"])
    assert (
        "no reply within 300 ms (its replies were 8 bytes; raw replies carry 8 bytes per actuator value "
        "and this block expects 2 (16 bytes): give both ends the same actuators)"
    ) in message, message


def test_a_shm_segment_of_another_version_is_named_with_both_versions() -> None:
    name = shm_name("v2")
    try:
        fd = os.open(_shm.segment_path(name), os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o600)
        # A version-2 controller's segment: 256 bytes, ready, this process as its controller.
        words = (_shm.SHM_MAGIC, 2, 256, _shm.STATE_READY, os.getpid())
        os.write(fd, b"".join(w.to_bytes(4, "little") for w in words) + bytes(236))
        os.close(fd)
        ctrl = bb.blocks.ShmController(name, startup_timeout_ms=200, **TWO)
        message = run_error(ctrl, TWO["sensors"], TWO["actuators"])
        assert (
            f"shared memory '/{name}' is a blockbridge segment of version 2; this end speaks version "
            f"{_shm.SHM_VERSION}: update blockbridge at both ends"
        ) in message, message
    finally:
        unlink_segment(name)


def test_port_names_are_checked_on_both_ends() -> None:
    with pytest.raises(bb.ParameterError, match=r"sensors.*'p1' is given twice"):
        bb.blocks.UdpController("127.0.0.1:9", sensors=("p1", "p1"))
    with pytest.raises(bb.ParameterError, match=r"actuators.*got the string 'u'"):
        bb.blocks.ShmController("seg", actuators="u")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"sensors: 65 names given, expected 1 to 64"):
        transport.Server(udp_local_port=0, sensors=[f"s{i}" for i in range(65)])
    one_output = peers.StateFeedback(k=[1.0, 1.0], sensors=["p1", "p2"], actuator="f1", limit=1.0)
    with (
        transport.Server(udp_local_port=0, **TWO) as server,
        pytest.raises(ValueError, match=r"needs outputs \['f1', 'f2'\]"),
    ):
        server.serve(one_output, idle_timeout=0.01)
    with (
        transport.Server(udp_local_port=0) as server,
        pytest.raises(ValueError, match=r"inputs \['p1', 'p2'\] are not among"),
    ):
        server.serve(peers.TwoPD(), idle_timeout=0.01)
    with pytest.raises(SystemExit):  # argparse: "give port names separated by commas"
        transport.main(["--udp-local", "0", "--controller", f"{PEERS}:TwoPD", "--sensors", "p1,,p2"])


def test_the_wire_layout_is_the_cpp_one() -> None:
    """Python's formats are built from the C++ table; the documented sizes hold."""
    assert _wire.HEADER.format == "<IHBBQHHI" and _wire.HEADER_SIZE == 24
    assert _wire.request_size((4, 1), True) == 88 and _wire.reply_size((4, 1), True) == 40
    assert _wire.request_size((2, 3), False) == 16 and _wire.reply_size((2, 3), False) == 24
    assert _wire.VERSION == 3 and _shm.SHM_VERSION == 3 and _shm.SIZE == 1216
    assert transport.PLANT_SIGNALS == ("x", "x_dot", "phi", "phi_dot") and transport.ACTUATORS == ("force",)
