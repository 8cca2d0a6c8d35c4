"""bb.UrdfPlant: any mechanism from a URDF, and port names with a dot."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import blockbridge as bb
from conftest import interrupt_once_running


class _Counter(bb.Block):
    """Output 'arm.q' = the step number."""

    def __init__(self) -> None:
        super().__init__(inputs={}, outputs={"arm.q": 1}, name="src")

    def outputs(self, ctx: bb.Context, u: Any, y: Any) -> None:
        y["arm.q"][0] = ctx.step


class _Sink(bb.Block):
    def __init__(self) -> None:
        super().__init__(inputs={"arm.q": 1}, outputs={}, name="sink")


def test_a_port_name_with_a_dot_logs_by_block_dot_port() -> None:
    sim = bb.Simulation(dt=0.1)
    src = sim.add(_Counter())
    sink = sim.add(_Sink())
    sim.connect(src.output("arm.q"), sink.input("arm.q"))
    result = sim.run(0.3, log=["src.arm.q"])  # split on the first dot: block 'src', port 'arm.q'
    np.testing.assert_array_equal(result["src.arm.q"], [0, 1, 2, 3])


DATA = Path(__file__).resolve().parent.parent / "data" / "urdf"


class _PD(bb.Block):
    """torque = kp (ref - q) - kd qd on the pendulum's swing joint."""

    def __init__(self, kp: float, kd: float, ref: float) -> None:
        super().__init__(
            inputs={"swing.q": 1, "swing.qd": 1},
            outputs={"swing.effort": 1},
            name="pd",
            direct_feedthrough=True,
        )
        self.kp, self.kd, self.ref = kp, kd, ref

    def outputs(self, ctx: bb.Context, u: Any, y: Any) -> None:
        y["swing.effort"][0] = self.kp * (self.ref - u["swing.q"][0]) - self.kd * u["swing.qd"][0]


def test_a_pendulum_held_by_a_python_pd_block_settles_where_the_torques_balance() -> None:
    # pendulum.urdf: 0.5 kg, 0.4 m below the pivot; its <transmission> actuates "swing".
    plant = bb.UrdfPlant(DATA / "pendulum.urdf", dt=1e-3)
    assert plant.input_names == ("swing.effort",)
    assert plant.state_names == ("swing.q", "swing.qd")
    sim = bb.Simulation(plant, dt=1e-3)
    pd = sim.add(_PD(kp=5.0, kd=0.5, ref=0.8))
    sim.connect(plant.output("swing.q"), pd.input("swing.q"))
    sim.connect(plant.output("swing.qd"), pd.input("swing.qd"))
    sim.connect(pd.output("swing.effort"), plant.input("swing.effort"))
    result = sim.run(6.0, log=["plant.swing.q", "plant.swing.effort_applied"])
    # At rest: kp (ref - q) = m g d sin q.
    expected = brentq(lambda q: 5.0 * (0.8 - q) - 0.5 * 9.81 * 0.4 * np.sin(q), 0.0, 0.8)
    assert abs(result["plant.swing.q"][-1] - expected) < 1e-4
    assert abs(result["plant.swing.effort_applied"][-1] - 5.0 * (0.8 - expected)) < 1e-3


def test_the_urdf_is_a_path_a_pathlike_or_the_text_and_the_plant_says_what_it_has() -> None:
    text = (DATA / "chain.urdf").read_text()
    for urdf in (str(DATA / "chain.urdf"), DATA / "chain.urdf", text):
        plant = bb.UrdfPlant(urdf, actuated=["shoulder"], q0={"shoulder": 0.1}, qd0={"elbow": -0.5})
        assert plant.joints == ("x", "shoulder", "elbow")
        assert plant.links == ("rail", "cart", "arm", "forearm", "tool")
        assert plant.urdf == text
        assert plant.input_names == ("shoulder.effort",)
        assert plant.state_names == ("x.q", "shoulder.q", "elbow.q", "x.qd", "shoulder.qd", "elbow.qd")
        x = plant.state()
        assert x[1] == pytest.approx(0.1, abs=1e-12) and x[5] == pytest.approx(-0.5, abs=1e-9)


def test_loader_errors_surface_as_urdf_errors_with_their_message() -> None:
    with pytest.raises(bb.UrdfError, match=r"/nonexistent\.urdf: cannot open the URDF file"):
        bb.UrdfPlant("/nonexistent.urdf")
    with pytest.raises(bb.UrdfError, match=r"malformed\.urdf: malformed XML at line \d+"):
        bb.UrdfPlant(DATA / "malformed.urdf")
    with pytest.raises(
        bb.UrdfError, match=r"actuated joint 'knee' does not exist; the moving joints are 'x', "
    ):
        bb.UrdfPlant(DATA / "chain.urdf", actuated=["knee"])
    bad_mass = (DATA / "pendulum.urdf").read_text().replace('<mass value="0.5"/>', '<mass value="-1"/>')
    with pytest.raises(bb.UrdfError, match=r"<URDF text>: link 'bob': mass -1 kg"):
        bb.UrdfPlant(bad_mass)
    assert issubclass(bb.UrdfError, ValueError)


def _double_pendulum(t_end: float, q0: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """Its Lagrangian equations in absolute angles p1 = q1, p2 = q1 + q2 (about +y, 0 hanging down)."""
    m1, c1, l1, i1 = 0.4, 0.15, 0.3, 0.003  # double_pendulum.urdf
    m2, c2, i2 = 0.3, 0.12, 0.002
    g = 9.81
    a, b, d = i1 + m1 * c1**2 + m2 * l1**2, m2 * l1 * c2, i2 + m2 * c2**2

    def f(_t: float, s: np.ndarray) -> list[float]:
        p1, p2, w1, w2 = s
        mass = np.array([[a, b * np.cos(p1 - p2)], [b * np.cos(p1 - p2), d]])
        rhs = np.array(
            [
                -b * np.sin(p1 - p2) * w2**2 - (m1 * c1 + m2 * l1) * g * np.sin(p1),
                b * np.sin(p1 - p2) * w1**2 - m2 * c2 * g * np.sin(p2),
            ]
        )
        return [w1, w2, *np.linalg.solve(mass, rhs)]

    t = np.arange(0.0, t_end + 1e-9, 1e-3)
    sol = solve_ivp(
        f, (0.0, t_end), [q0[0], q0[0] + q0[1], 0.0, 0.0], t_eval=t, rtol=1e-11, atol=1e-12, method="DOP853"
    )
    return sol.y[0], sol.y[1] - sol.y[0]


def test_double_pendulum_free_response_follows_its_lagrangian_equations() -> None:
    plant = bb.UrdfPlant(
        DATA / "double_pendulum.urdf", actuated=[], dt=1e-3, substeps=10, q0={"shoulder": 0.5, "elbow": -0.4}
    )
    result = bb.Simulation(plant, dt=1e-3).run(2.0, log=["plant.shoulder.q", "plant.elbow.q"])
    q1, q2 = _double_pendulum(2.0, (0.5, -0.4))
    assert np.abs(result["plant.shoulder.q"] - q1).max() < 1e-3
    assert np.abs(result["plant.elbow.q"] - q2).max() < 1e-3


def test_sensors_stops_and_a_tap_at_a_link_point_by_output_and_link_name() -> None:
    # A tap of 0.01 N s along +x at the bob's centre (0.4 m below the pivot, the
    # bob frame's -y): the swing rate jumps by J d / I_pivot (pendulum.urdf).
    tap = bb.Disturbance("impulse", 0.1, 0.01, at="bob", offset=(0.0, -0.4, 0.0))
    plant = bb.UrdfPlant(
        DATA / "pendulum.urdf",
        actuated=[],
        gravity=0.0,
        disturbances=[tap],
        sensors={"swing.q": bb.Sensor(quantum=0.01)},
        stops={"swing.q": (-1.0, 0.05)},
    )
    result = bb.Simulation(plant, dt=1e-3).run(2.0, log=["plant.swing.q", "plant.swing.qd"])
    rate = 0.01 * 0.4 / (0.004 + 0.5 * 0.4**2)
    assert result["plant.swing.qd"][-1] == pytest.approx(rate, rel=1e-6)
    assert np.allclose(result["plant.swing.q"] / 0.01, np.round(result["plant.swing.q"] / 0.01))
    # It stops once the true angle passes 0.05 rad, about 0.1 + 0.05 / rate s in.
    assert not result.completed
    assert "swing.q" in result.reason and "0.05" in result.reason
    assert result.t[-1] == pytest.approx(0.1 + 0.05 / rate, abs=2e-3)


@pytest.fixture(scope="module")
def urdf_sim() -> Path:
    """The urdf_sim executable: $BB_URDF_SIM, else beside $BB_CARTPOLE_SIM, else the one on PATH."""
    beside = os.environ.get("BB_CARTPOLE_SIM")
    candidates = [os.environ.get("BB_URDF_SIM"), str(Path(beside).with_name("urdf_sim")) if beside else None]
    found = next((c for c in candidates if c and Path(c).exists()), None) or shutil.which("urdf_sim")
    if not found:
        pytest.fail("urdf_sim not found: set BB_URDF_SIM or install the package (make install)")
    return Path(found)


def test_urdf_sim_runs_a_state_feedback_loop_as_the_python_plant_does(urdf_sim: Path, tmp_path: Path) -> None:
    csv = tmp_path / "log.csv"
    args = [
        str(urdf_sim),
        str(DATA / "pendulum.urdf"),
        "--q0",
        "swing=0.5",
        "--gain",
        "5,0.5",
        "--duration",
        "2",
    ]
    run = subprocess.run([*args, "--csv", str(csv)], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    assert "completed after 2001 steps" in run.stdout
    logged = np.genfromtxt(csv, delimiter=",", names=True)
    assert logged.dtype.names == ("t", "swingq", "swingqd", "swingeffort")  # genfromtxt drops the dots
    # The same loop in process: u = -K x with K = (5, 0.5).
    plant = bb.UrdfPlant(DATA / "pendulum.urdf", q0={"swing": 0.5})
    sim = bb.Simulation(plant, dt=1e-3)
    pd = sim.add(_PD(kp=5.0, kd=0.5, ref=0.0))
    sim.connect(plant.output("swing.q"), pd.input("swing.q"))
    sim.connect(plant.output("swing.qd"), pd.input("swing.qd"))
    sim.connect(pd.output("swing.effort"), plant.input("swing.effort"))
    result = sim.run(2.0, log=["plant.swing.q"])
    np.testing.assert_allclose(logged["swingq"], result["plant.swing.q"], rtol=0, atol=1e-12)
    assert logged["swingeffort"][0] == pytest.approx(-2.5)


def test_urdf_sim_names_what_is_wrong(urdf_sim: Path) -> None:
    run = subprocess.run(
        [str(urdf_sim), str(DATA / "chain.urdf"), "--actuated", "knee"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert run.returncode == 2
    assert (
        "chain.urdf: actuated joint 'knee' does not exist; the moving joints are 'x', 'shoulder', 'elbow'"
        in (run.stderr)
    )


def test_urdf_sim_realtime_bounds_and_sigint_during_a_paced_wait(urdf_sim: Path, tmp_path: Path) -> None:
    urdf = str(DATA / "pendulum.urdf")
    bad = subprocess.run(
        [str(urdf_sim), urdf, "--realtime", "1e-9"], capture_output=True, text=True, timeout=60
    )
    assert bad.returncode == 2, bad.stderr
    assert "--realtime: 1e-09 is not a factor between 0.001 and 1000 (simulated s per wall s)" in bad.stderr
    # 0.5 s steps at 1/1000 of real time: every step waits 500 s, unless Ctrl-C ends the wait.
    csv = tmp_path / "log.csv"
    argv = [str(urdf_sim), urdf, "--realtime", "0.001", "--dt", "0.5", "--duration", "100", "--csv", str(csv)]
    code, out, err = interrupt_once_running(argv, csv)
    assert code == 130, (out, err)
    assert "interrupted at t = " in err
    rows = csv.read_text().splitlines()
    assert rows[0].startswith("t,") and len(rows) >= 2  # the header and every completed step


def _chain(n: int, origin: str = "0 0 -0.1", mass: str = "1") -> str:
    """A chain of n continuous joints."""
    links = "".join(
        f"<link name='l{i}'><inertial><mass value='{mass}'/><inertia ixx='1' ixy='0' ixz='0' iyy='1' iyz='0' "
        f"izz='1'/></inertial></link><joint name='j{i}' type='continuous'><parent link='l{i - 1}'/>"
        f"<child link='l{i}'/><origin xyz='{origin}'/><axis xyz='0 1 0'/></joint>"
        for i in range(1, n + 1)
    )
    return f"<robot name='chain'><link name='l0'/>{links}</robot>"


def test_a_device_or_fifo_is_refused_not_read_until_memory_runs_out(tmp_path: Path) -> None:
    with pytest.raises(bb.UrdfError, match="/dev/zero: is not a regular file"):
        bb.UrdfPlant("/dev/zero")
    fifo = tmp_path / "arm.urdf"
    os.mkfifo(fifo)
    with pytest.raises(bb.UrdfError, match="is not a regular file"):  # and does not wait for a writer
        bb.UrdfPlant(fifo)


def test_malformed_xml_and_non_physical_magnitudes_are_urdf_errors_naming_the_element() -> None:
    with pytest.raises(bb.UrdfError, match=r"malformed XML at line 1, column \d+: '<<<>'"):
        bb.UrdfPlant(_chain(1).replace("</robot>", "<<<>>></robot>"))
    with pytest.raises(bb.UrdfError, match=r"joint 'j1' <origin>: xyz = \(1e\+300, 0, 0\) m"):
        bb.UrdfPlant(_chain(1, origin="1e300 0 0"))
    with pytest.raises(bb.UrdfError, match=r"link 'l1': <mass> 1e\+300 kg; expected 1e-09 \.\. 1e\+09 kg"):
        bb.UrdfPlant(_chain(1, mass="1e300"))


def test_a_ten_thousand_link_chain_builds_a_plant() -> None:
    # was quadratic in the joints (minutes); linear, well under a second
    plant = bb.UrdfPlant(_chain(10_000))
    assert len(plant.joints) == 10_000
    assert plant.state_names[-1] == "j10000.qd"
