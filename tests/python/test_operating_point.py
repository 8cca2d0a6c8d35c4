"""Operating points: plant.equilibrium finds trim points on the plant's own dynamics, the designs
linearize there and their blocks regulate to them, and a config names one with [controller] at."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from python_plants import dc_motor

import blockbridge as bb
from blockbridge import case_study, cli, config, design, mechanism_run

URDF_DATA = Path(__file__).resolve().parent.parent / "data" / "urdf"
needs_urdf = pytest.mark.skipif(not hasattr(bb, "UrdfPlant"), reason="this build has no bb.UrdfPlant")

# An acrobot as a URDF brought from outside writes it: both joints' zero is hanging straight
# down, so the upright is shoulder.q = pi (and elbow.q = 0), not the zero state. Two 1 kg links
# of 1 m, the upper one's mass at its middle, the lower one's at its end; the elbow is driven.
ACROBOT = """<?xml version="1.0"?>
<robot name="acrobot">
  <link name="base"/>
  <link name="upper">
    <inertial>
      <origin xyz="0 0 -0.5"/>
      <mass value="1.0"/>
      <inertia ixx="0.083" ixy="0" ixz="0" iyy="0.083" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <link name="lower">
    <inertial>
      <origin xyz="0 0 -1.0"/>
      <mass value="1.0"/>
      <inertia ixx="0.33" ixy="0" ixz="0" iyy="0.33" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="shoulder" type="continuous">
    <parent link="base"/>
    <child link="upper"/>
    <axis xyz="0 1 0"/>
  </joint>
  <joint name="elbow" type="continuous">
    <parent link="upper"/>
    <child link="lower"/>
    <origin xyz="0 0 -1"/>
    <axis xyz="0 1 0"/>
  </joint>
  <transmission name="elbow_drive">
    <type>transmission_interface/SimpleTransmission</type>
    <joint name="elbow"><hardwareInterface>EffortJointInterface</hardwareInterface></joint>
    <actuator name="elbow_motor"><mechanicalReduction>1</mechanicalReduction></actuator>
  </transmission>
</robot>
"""
UPRIGHT = '{ "shoulder.q" = 3.141592653589793 }'
# pendulum.urdf: a 0.5 kg bob 0.4 m below its hinge, torque on "swing"
BOB_KG, ARM_M, G = 0.5, 0.4, 9.81


@pytest.fixture
def acrobot(tmp_path: Path) -> Path:
    path = tmp_path / "acrobot.urdf"
    path.write_text(ACROBOT)
    return path


def acrobot_config(tmp_path: Path, controller: str, *, q0: float = math.pi - 0.1) -> Path:
    path = tmp_path / "acrobot.toml"
    path.write_text(
        "[run]\nduration = 3.0\n"
        f'[plant]\ntype = "urdf"\nurdf = "acrobot.urdf"\nq0 = {{ shoulder = {q0!r} }}\n'
        f"[controller]\n{controller}"
    )
    return path


# -- equilibrium ------------------------------------------------------------------------------


@needs_urdf
def test_equilibrium_finds_the_acrobots_upright_and_restores_the_state(acrobot: Path) -> None:
    plant = bb.UrdfPlant(str(acrobot), q0={"shoulder": 0.3, "elbow": 0.2})
    before = plant.state()
    op = plant.equilibrium(fixed={"shoulder.q": math.pi})
    # the analytic upright: the lower link straight above the upper one, held by no torque
    assert op.x["shoulder.q"] == math.pi
    assert op.x["elbow.q"] == pytest.approx(0.0, abs=1e-6)
    assert op.x["shoulder.qd"] == op.x["elbow.qd"] == 0.0  # velocities of an equilibrium
    assert op.u["elbow.effort"] == pytest.approx(0.0, abs=1e-5)
    assert list(op.x) == list(plant.state_names) and list(op.u) == list(plant.input_names)
    np.testing.assert_array_equal(op.state(), [op.x[s] for s in plant.state_names])
    assert plant.state() == before  # the search leaves the plant as it found it


@needs_urdf
def test_a_pendulum_held_at_30_degrees_needs_the_trim_torque_m_g_l_sin() -> None:
    plant = bb.UrdfPlant(str(URDF_DATA / "pendulum.urdf"))
    op = bb.equilibrium(plant, fixed={"swing.q": math.radians(30.0)})
    assert op.u["swing.effort"] == pytest.approx(BOB_KG * G * ARM_M * math.sin(math.radians(30.0)), rel=1e-6)


@needs_urdf
def test_equilibrium_names_unknown_keys_and_an_unreachable_point() -> None:
    plant = bb.UrdfPlant(str(URDF_DATA / "pendulum.urdf"))
    with pytest.raises(bb.ParameterError) as err:
        plant.equilibrium(fixed={"hinge.q": 1.0})
    assert "['hinge.q']" in str(err.value) and "states: ['swing.q', 'swing.qd']" in str(err.value)
    assert "inputs: ['swing.effort']" in str(err.value)
    # held at 1 rad with the torque fixed at zero: nothing can hold it
    with pytest.raises(bb.ParameterError) as err:
        plant.equilibrium(fixed={"swing.q": 1.0, "swing.effort": 0.0})
    text = str(err.value)
    assert "no equilibrium" in text and "could not be held: ['swing.q', 'swing.qd']" in text


def test_a_python_block_plant_has_the_method_too() -> None:
    # theta' = omega, omega' = (K V - omega) / tau: held at any theta by V = 0, with omega free
    motor = dc_motor(x0=[0.3, 1.0])
    op = motor.equilibrium(fixed={"theta": 0.5}, free=["omega", "voltage"])
    assert op.x["theta"] == 0.5
    assert op.x["omega"] == pytest.approx(0.0, abs=1e-9) and op.u["voltage"] == pytest.approx(0.0, abs=1e-9)
    assert motor.state() == (0.3, 1.0)


def test_the_cartpoles_upright_is_an_equilibrium_of_the_ode_plant() -> None:
    op = bb.CartPole(phi0=0.2).equilibrium(fixed={"x": 0.0, "phi": 0.0})
    assert dict(op.x) == {"x": 0.0, "x_dot": 0.0, "phi": 0.0, "phi_dot": 0.0}
    assert op.u["force"] == 0.0


# -- the designs regulate to the point --------------------------------------------------------


@needs_urdf
def test_an_lqr_at_30_degrees_outputs_the_trim_torque_there_and_holds_the_pendulum() -> None:
    plant = bb.UrdfPlant(str(URDF_DATA / "pendulum.urdf"), q0={"swing": math.radians(30.0)})
    op = plant.equilibrium(fixed={"swing.q": math.radians(30.0)})
    lq = design.lqr(plant, [100.0, 1.0], 1.0, at=op)
    sim = bb.Simulation(plant)
    sim.close_loop(lq)
    result = sim.run(1.0)
    assert result["swing.effort"][0] == op.u["swing.effort"]  # x = x*: exactly u*, no K (x - x*) term
    assert np.abs(result["swing.q"] - math.radians(30.0)).max() < 1e-4  # and it stays there


@needs_urdf
def test_a_pid_at_30_degrees_holds_the_pendulum_there_from_the_trim_torque() -> None:
    plant = bb.UrdfPlant(str(URDF_DATA / "pendulum.urdf"), q0={"swing": math.radians(30.0)})
    op = plant.equilibrium(fixed={"swing.q": math.radians(30.0)})
    pid = design.pid_metrics(plant, 5.0, 1.0, 0.5, output="swing.q", at=op)
    assert pid.stable and pid.at is op
    sim = bb.Simulation(plant)
    sim.close_loop(pid)
    result = sim.run(1.0)
    assert result["swing.effort"][0] == op.u["swing.effort"]  # y = y*: the output offset u* alone
    assert np.abs(result["swing.q"] - math.radians(30.0)).max() < 1e-4


def test_the_tuners_disturbance_keyword_is_disturbance_and_at_is_the_operating_point() -> None:
    tip = design.pid_metrics(None, 100.0, 20.0, 20.0, impulse=0.05, disturbance="tip")
    assert tip.disturbance_at == "tip" and tip.disturbance() == "a 0.05 N*s impulse at the pendulum tip"
    with pytest.raises(bb.ParameterError, match=r"at is the operating point.*disturbance='tip'"):
        design.pid_metrics(None, 100.0, 20.0, 20.0, at="tip")  # type: ignore[arg-type]
    # the cart-pole's tuners design about the upright: another point is refused, named
    hanging = bb.OperatingPoint.of(bb.models.STATE_NAMES, ("force",), [0.0, 0.0, math.pi / 2, 0.0], [0.0])
    with pytest.raises(bb.ParameterError, match="designs about the cart-pole's upright"):
        design.tune_pid(at=hanging)


def test_the_old_tune_key_at_names_its_new_name(tmp_path: Path) -> None:
    path = tmp_path / "old.toml"
    path.write_text("[controller]\ntype = 'pid'\ntune = { impulse = 0.05, at = 'tip' }\n")
    with pytest.raises(bb.ConfigError, match=r"\[controller.tune\] at = 'tip': the key is now disturbance"):
        config.load(path)


def test_an_operating_point_at_the_origin_runs_as_the_plain_state_feedback() -> None:
    k = [float(v) for v in design.lqr().K]

    def run(**point: object) -> bb.Result:
        sim = bb.Simulation(bb.CartPole(phi0=0.1))
        sim.close_loop(bb.blocks.StateFeedback(k, **point))  # type: ignore[arg-type]
        return sim.run(0.5)

    plain, at_origin = run(), run(x_op=[0.0] * 4, u_op=0.0)
    np.testing.assert_array_equal(plain["force"], at_origin["force"])
    moved = run(x_op=[0.1, 0.0, 0.0, 0.0], u_op=0.0)  # the cart held 0.1 m further on
    assert moved["force"][0] == pytest.approx(plain["force"][0] + k[0] * 0.1, rel=1e-12)
    with pytest.raises(bb.ParameterError, match="x_op"):
        bb.blocks.StateFeedback(k, x_op=[0.0])


@needs_urdf
def test_design_on_a_plant_without_at_says_to_give_one() -> None:
    plant = bb.UrdfPlant(str(URDF_DATA / "pendulum.urdf"))
    with pytest.raises(bb.ParameterError, match=r"no default operating point.*at=plant\.equilibrium"):
        design.lqr(plant)


@needs_urdf
def test_mpc_at_a_point_works_in_deviation_variables() -> None:
    plant = bb.UrdfPlant(str(URDF_DATA / "pendulum.urdf"))
    op = plant.equilibrium(fixed={"swing.q": math.radians(30.0)})
    block = design.mpc(plant, [100.0, 1.0], 1.0, dt=0.01, horizon=10, at=op, u_min=-5.0, u_max=5.0)
    np.testing.assert_allclose(block.move(op.state()), op.input(), atol=1e-6)  # at x*: u*
    # off the point it pushes back towards it, from u*
    lean = np.array([0.05, 0.0])
    assert block.move(op.state() + lean)[0] < op.u["swing.effort"]
    assert block.move(op.state() - lean)[0] > op.u["swing.effort"]


@needs_urdf
def test_an_observer_at_a_point_holds_the_estimate_there() -> None:
    plant = bb.UrdfPlant(str(URDF_DATA / "pendulum.urdf"))
    op = plant.equilibrium(fixed={"swing.q": math.radians(30.0)})
    obs = design.observer(plant, at=op, poles=[-20.0, -30.0], dt=0.01)
    # fed u* and y* = x*, the estimate x* is a fixed point of the observer's update
    x, u = op.state(), op.input()
    after = obs.A @ x + obs.B @ np.concatenate([u, x]) + obs.offset
    np.testing.assert_allclose(after, x, atol=1e-9)
    assert obs.block() is not None


# -- the config: [controller] at --------------------------------------------------------------


@needs_urdf
def test_the_config_lqr_at_the_upright_balances_the_acrobot_from_a_tenth_of_a_radian(
    tmp_path: Path, acrobot: Path
) -> None:
    path = acrobot_config(tmp_path, f'type = "lqr"\nq = [10.0, 10.0, 1.0, 1.0]\nat = {UPRIGHT}\n')
    case = mechanism_run.run_case(config.load(path))
    r = case.result
    assert r.stop == "completed"
    assert abs(r["shoulder.q"][-1] - math.pi) < 0.01 and abs(r["elbow.q"][-1]) < 0.01
    assert abs(r["shoulder.qd"][-1]) < 0.05


@needs_urdf
def test_the_same_config_without_at_is_a_clear_error(tmp_path: Path, acrobot: Path) -> None:
    path = acrobot_config(tmp_path, 'type = "lqr"\n')
    with pytest.raises(bb.ConfigError) as err:
        mechanism_run.run_case(config.load(path))
    text = str(err.value)
    assert "needs the operating point" in text and 'at = { "shoulder.q" = 3.04159 }' in text
    mpc = acrobot_config(tmp_path, 'type = "mpc"\nsample_time = 0.01\nhorizon = 10\n')
    with pytest.raises(bb.ConfigError, match="needs the operating point"):
        mechanism_run.run_case(config.load(mpc))


@needs_urdf
def test_blockbridge_model_reports_the_linearization_at_the_operating_point(
    tmp_path: Path, acrobot: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = acrobot_config(tmp_path, f'type = "lqr"\nat = {UPRIGHT}\n')
    assert cli.main(["model", str(path)]) == 0
    out = capsys.readouterr().out
    assert "at the operating point (shoulder.q = 3.14159" in out
    # about the upright both links are unstable: a pole in the right half-plane
    sys_ = bb.models.linearize_plant(bb.UrdfPlant(str(acrobot)), [math.pi, 0.0, 0.0, 0.0], [0.0])
    assert np.linalg.eigvals(sys_.A).real.max() > 1.0


def test_an_unreachable_at_is_a_config_error(tmp_path: Path) -> None:
    path = tmp_path / "furuta.toml"
    path.write_text(
        '[plant]\ntype = "furuta"\n[controller]\ntype = "lqr"\nat = { alpha = 0.5, voltage = 0.0 }\n'
    )
    with pytest.raises(bb.ConfigError, match=r"config \[controller\] at = .*no equilibrium"):
        mechanism_run.run_case(config.load(path))


# -- the config: [controller] reference -------------------------------------------------------


def _furuta(tmp_path: Path, reference: str, alpha0: float = 0.05) -> bb.Result:
    path = tmp_path / "furuta.toml"
    path.write_text(
        f"[run]\nduration = 3.0\n[plant]\ntype = 'furuta'\nalpha0 = {alpha0}\n"
        f"[controller]\ntype = 'lqr'\nq = [5.0, 1.0, 1.0, 1.0]\nsample_time = 0.01\nreference = {reference}\n"
    )
    return mechanism_run.run_case(config.load(path)).result


def test_a_setpoint_moves_the_furutas_arm_there_with_the_pendulum_up(tmp_path: Path) -> None:
    r = _furuta(tmp_path, "{ theta = 0.3 }")
    assert r["theta"][-1] == pytest.approx(0.3, abs=0.01) and abs(r["alpha"][-1]) < 0.01


def test_a_step_reference_moves_the_arm_when_it_steps(tmp_path: Path) -> None:
    r = _furuta(tmp_path, "{ theta = { type = 'step', time = 1.0, final = 0.3 } }", alpha0=0.0)
    assert np.abs(r["theta"][r.t < 1.0]).max() < 1e-9  # still at the upright until the step
    assert r["theta"][-1] == pytest.approx(0.3, abs=0.02) and abs(r["alpha"][-1]) < 0.01


def test_a_reference_to_no_state_is_named(tmp_path: Path) -> None:
    with pytest.raises(bb.ConfigError, match=r"reference names \['arm'\], not states"):
        _furuta(tmp_path, "{ arm = 0.3 }")


def _cartpole(tmp_path: Path, controller: str) -> bb.Result:
    path = tmp_path / "cartpole.toml"
    path.write_text(f"[run]\nduration = 5.0\n[controller]\n{controller}\n")
    return case_study.run(config.load(path)).result


def test_the_cartpole_config_holds_the_cart_at_its_setpoint_and_follows_a_step(tmp_path: Path) -> None:
    held = _cartpole(tmp_path, "type = 'lqr'\nreference = { x = 0.1 }")
    assert held.stop == "completed" and held["x"][-1] == pytest.approx(0.1, abs=1e-3)
    stepped = _cartpole(
        tmp_path, "type = 'lqr'\nreference = { x = { type = 'step', time = 1.0, final = 0.1 } }"
    )
    before = stepped.t < 1.0
    assert stepped["x"][-1] == pytest.approx(0.1, abs=1e-3)
    plain = _cartpole(tmp_path, "type = 'lqr'")  # until the step, the run without a reference
    np.testing.assert_allclose(stepped["x"][before], plain["x"][before], rtol=0, atol=1e-12)
    mpc = _cartpole(tmp_path, "type = 'mpc'\nsample_time = 0.02\nhorizon = 20\nat = { x = 0.05, phi = 0.0 }")
    assert mpc.stop == "completed" and mpc["x"][-1] == pytest.approx(0.05, abs=1e-3)


# -- the issue's checks through the command: the summary says whether it worked ---------------


@needs_urdf
def test_blockbridge_run_at_the_upright_says_the_goal_was_reached(
    tmp_path: Path, acrobot: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = acrobot_config(tmp_path, f'type = "lqr"\nq = [10.0, 10.0, 1.0, 1.0]\nat = {UPRIGHT}\n')
    path.write_text(path.read_text().replace("duration = 3.0", "duration = 6.0"))  # settles at 2.9 s
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "--out", str(out), "--no-progress"]) == 0
    judged = json.loads((out / "summary.json").read_text())["goal"]
    assert judged["verdict"] == "goal reached" and judged["source"] == "the controller's operating point"
    assert judged["states"]["shoulder.q"]["target"] == pytest.approx(math.pi)
    assert "goal reached" in capsys.readouterr().out.lower()


@needs_urdf
def test_blockbridge_run_regulating_to_the_wrong_point_says_so_and_exits_non_zero(
    tmp_path: Path, acrobot: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # the LQR is designed at the hanging pose, while the run is for the upright ([goal])
    path = acrobot_config(
        tmp_path,
        'type = "lqr"\nq = [10.0, 10.0, 1.0, 1.0]\nat = { "shoulder.q" = 0.0 }\n'
        '[goal]\nstate = { "shoulder.q" = 3.141592653589793, "elbow.q" = 0.0 }\ntolerance = 0.05\n',
    )
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "--out", str(out), "--no-progress"]) == cli.EXIT_GOAL_NOT_REACHED
    judged = json.loads((out / "summary.json").read_text())["goal"]
    assert judged["verdict"] in ("goal not reached", "diverged")
    assert judged["verdict"].upper() in capsys.readouterr().out
