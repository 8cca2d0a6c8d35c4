"""The fast path of Python blocks: ports by attribute (u.phi a float, y.force = value), in C."""

from __future__ import annotations

import re
from typing import Any

import numpy as np
import pytest

import blockbridge as bb
from blockbridge._ports import PortMap
from conftest import load_example

pid_example = load_example("python_pid")
lqr_example = load_example("python_lqr")
PID_GAINS = {"kp": 100.0, "ki": 20.0, "kd": 20.0, "n": 80.0, "u_min": -30.0, "u_max": 30.0}


class NumpyStylePID(pid_example.PythonPID):  # type: ignore[name-defined,misc]
    """The same PID in the numpy style: u["phi"][0] and y["force"][0] = ..."""

    def outputs(self, ctx: bb.Context, u: Any, y: Any) -> None:
        setpoint, kp, kd_n, den, ki_ts, lo, hi = self.gains
        e = setpoint - u["phi"][0]
        e_prev = e if self.previous_error is None else self.previous_error
        d = (self.derivative + kd_n * (e - e_prev)) / den
        v = kp * e + self.integral + d
        y["force"][0] = lo if v < lo else (hi if v > hi else v)
        step = ki_ts * e
        if not ((v > hi and step > 0.0) or (v < lo and step < 0.0)):  # clamping anti-windup
            self.integral += step
        self.derivative, self.previous_error = d, e


class NumpyStyleLQR(bb.Block):
    def __init__(self, k: Any, nbar: float, reference: float) -> None:
        super().__init__(inputs=dict.fromkeys(("x", "x_dot", "phi", "phi_dot"), 1), outputs={"force": 1})
        self.k, self.r = list(k), nbar * reference

    def outputs(self, ctx: bb.Context, u: Any, y: Any) -> None:
        k = self.k
        y["force"][0] = (
            self.r - k[0] * u["x"][0] - k[1] * u["x_dot"][0] - k[2] * u["phi"][0] - k[3] * u["phi_dot"][0]
        )


def pid_loop(controller: Any) -> bb.Result:
    plant = bb.CartPole(
        phi0=0.1, force_limit=40.0, disturbances=[bb.impulse(1.0, 0.5), bb.impulse(3.0, -0.3, at="cart")]
    )
    sim = bb.Simulation(plant)
    sim.close_loop(controller)
    return sim.run(5.0)


def lqr_loop(controller: Any) -> bb.Result:
    sim = bb.Simulation(bb.CartPole(phi0=0.05, disturbances=[bb.impulse(3.0, 0.2, at="cart")]))
    sim.close_loop(controller)
    return sim.run(6.0)


def assert_bit_identical(got: bb.Result, want: bb.Result) -> None:
    assert got.completed and want.completed
    for name in ("x", "x_dot", "phi", "phi_dot", "force"):
        np.testing.assert_array_equal(got[name], want[name], err_msg=name)


@pytest.mark.parametrize("style", ["fast", "numpy"])
def test_python_pid_in_either_style_is_bit_identical_to_the_cpp_pid(style: str) -> None:
    cpp = pid_loop(bb.blocks.PID(**PID_GAINS))
    block = pid_example.PythonPID(**PID_GAINS) if style == "fast" else NumpyStylePID(**PID_GAINS)
    assert np.abs(cpp["force"]).max() == pytest.approx(30.0)  # the limits and anti-windup were exercised
    assert_bit_identical(pid_loop(block), cpp)


@pytest.mark.parametrize("style", ["fast", "numpy"])
def test_python_lqr_in_either_style_is_bit_identical_to_the_cpp_state_feedback(style: str) -> None:
    k, nbar, ref = lqr_example.TUTORIAL_K, -70.7107, 0.2
    cpp = lqr_loop(bb.blocks.StateFeedback(k, nbar=nbar, reference=ref))
    block = (
        lqr_example.PythonLQR(k, nbar=nbar, reference=ref) if style == "fast" else NumpyStyleLQR(k, nbar, ref)
    )
    assert_bit_identical(lqr_loop(block), cpp)


def ports() -> tuple[PortMap, PortMap, dict[str, np.ndarray]]:
    phi, q = np.array([0.25]), np.array([1.0, 2.0, 3.0])
    phi.flags.writeable = q.flags.writeable = False
    buffers = {"force": np.zeros(1), "tau": np.zeros(2)}
    return PortMap({"phi": phi, "q": q}), PortMap(buffers), buffers


def test_width_one_ports_are_floats_and_writes_land_in_the_buffer() -> None:
    u, y, buffers = ports()
    assert type(u.phi) is float and u.phi == 0.25
    y.force = 1.5
    assert buffers["force"][0] == 1.5
    y.force = 3  # an int is a number of newtons too
    assert buffers["force"][0] == 3.0 and y.force == 3.0
    y.force = np.float64(-2.0)
    assert buffers["force"][0] == -2.0


def test_wide_ports_are_read_only_views_and_take_sequences() -> None:
    u, y, buffers = ports()
    np.testing.assert_array_equal(u.q, [1.0, 2.0, 3.0])
    y.tau = [4.0, 5]
    np.testing.assert_array_equal(buffers["tau"], [4.0, 5.0])
    y.tau = np.array([6.0, 7.0])
    np.testing.assert_array_equal(buffers["tau"], [6.0, 7.0])
    view = y.tau
    assert not view.flags.writeable and np.shares_memory(view, buffers["tau"])
    y.tau = (8.0, 9.0)
    np.testing.assert_array_equal(view, [8.0, 9.0])


def test_the_mapping_is_unchanged() -> None:
    u, y, buffers = ports()
    assert isinstance(u, dict) and list(u) == ["phi", "q"] and len(y) == 2
    assert y["force"] is buffers["force"]  # u["name"] is still the numpy view
    y["force"][0] = 2.0
    assert y.force == 2.0
    assert "phi" in u and dict(u.items())["q"] is u["q"]


@pytest.mark.parametrize(
    ("statement", "error", "message"),
    [
        (
            "y.force = 'a lot'",
            TypeError,
            "port 'force' takes a float, got str 'a lot' (convert with float(...))",
        ),
        ("y.force = True", TypeError, "port 'force' takes a float, got bool True"),
        ("y.force = [1.0]", TypeError, "port 'force' takes a float, got list [1.0]"),
        ("y.force = np.float32(1.0)", TypeError, "port 'force' takes a float, got numpy.float32"),
        ("y.tau = 1.0", TypeError, "port 'tau' has width 2: assign a sequence of 2 floats, not a scalar"),
        ("y.tau = [1.0, 2.0, 3.0]", ValueError, "port 'tau' has width 2, got 3 values"),
        ("y.tau = [1.0, 'b']", TypeError, "port 'tau' takes a float, got str 'b'"),
        ("y.tau = {1.0, 2.0}", TypeError, "port 'tau' has width 2: assign a sequence of 2 floats, got set"),
        ("u.phi = 1.0", TypeError, "port 'phi' is read-only (an input); blocks write only their outputs"),
        ("y.forse = 1.0", AttributeError, "no port named 'forse' to assign (the ports: force, tau)"),
        ("u.ph", AttributeError, "no port named 'ph' (the ports: phi, q)"),
        ("del y.force", TypeError, "port 'force' cannot be deleted"),
        ("y['force'] = 1.0", TypeError, "port views are fixed: write into the array (y['force'][0] = value"),
        ("y.update(force=np.zeros(1))", TypeError, "port views are fixed"),
        ("PortMap({'a': [1.0]})", TypeError, "port 'a': expected a 1-D contiguous float64 array, got list"),
        (
            "PortMap({'a': np.zeros(2, dtype=np.float32)})",
            TypeError,
            "port 'a': expected a 1-D contiguous float64",
        ),
    ],
)
def test_the_fast_path_rejects_what_it_cannot_store_clearly(
    statement: str, error: type, message: str
) -> None:
    u, y, buffers = ports()
    with pytest.raises(error, match=re.escape(message)):
        exec(statement, {"u": u, "y": y, "np": np, "PortMap": PortMap})
    assert buffers["force"][0] == 0.0 and not buffers["tau"].any()  # nothing half-written


def test_a_bad_write_in_a_run_names_the_block_callback_and_time() -> None:
    class Wrong(bb.Block):
        def __init__(self) -> None:
            super().__init__(inputs={"phi": 1}, outputs={"force": 1})

        def outputs(self, ctx: bb.Context, u: Any, y: Any) -> None:
            y.force = "push" if ctx.step == 7 else 0.0

    sim = bb.Simulation(bb.CartPole())
    sim.close_loop(Wrong())
    with pytest.raises(TypeError, match="port 'force' takes a float, got str 'push'") as info:
        sim.run(1.0)
    assert "block 'wrong', callback outputs(), at t = 0.007 s" in "\n".join(info.value.__notes__)
    assert info.value.partial_result.steps == 7
