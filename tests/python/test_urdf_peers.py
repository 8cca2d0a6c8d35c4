"""Every URDF blockbridge writes or ships reads the same in other simulators.

The URDFs: the cart-pole's and the rotary pendulum's generated ones (what
``plant.urdf`` returns), the files in python/blockbridge/plants (an FMU
carries them as resources) and the example's arm. Each is read by the
project's own plant (bb.UrdfPlant on ODE) and by a peer, and compared:
what the file states (joint types, axes, limits, damping, masses,
inertias), which joints the peer drives and their effort limits, and the
passive motion the two integrate from the same start. MuJoCo (a test
dependency) always runs; Drake and PyBullet run where installed.
"""

from __future__ import annotations

import importlib.util
import math
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import blockbridge as bb
from blockbridge import plants

ROOT = Path(__file__).resolve().parents[2]
G = 9.81


def _example_arm() -> str:
    spec = importlib.util.spec_from_file_location("urdf_mechanism", ROOT / "examples" / "urdf_mechanism.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return str(module.ARM)


# name -> (the URDF text, the start: joint -> q0, rad or m, away from any stop)
URDFS: dict[str, tuple[Callable[[], str], dict[str, float]]] = {
    "cartpole": (lambda: bb.CartPole().urdf, {"phi": 0.3}),
    "cartpole_force_limit": (lambda: bb.CartPole(force_limit=10.0).urdf, {"phi": -0.2}),
    "rotary_pendulum": (lambda: bb.RotaryPendulum().urdf, {"alpha": 0.3}),
    "double_pendulum_cart": (lambda: plants.urdf_path("double_pendulum_cart").read_text(), {"hinge1": 0.2}),
    "qube_servo2": (lambda: plants.urdf_path("qube_servo2").read_text(), {"alpha": -0.3}),
    "example_arm": (_example_arm, {"shoulder": 0.0}),
}


@dataclass
class Joint:
    name: str
    type: str
    axis: np.ndarray
    lower: float
    upper: float
    effort: float | None  # None: no <limit>
    velocity: float | None
    damping: float


@dataclass
class Stated:
    """What a URDF file states, read with the standard library (the reference every reader is held to)."""

    joints: list[Joint]  # the moving ones, in document order
    masses: dict[str, float]  # link -> kg
    inertias: dict[str, np.ndarray]  # link -> 3x3 about the centre of mass
    transmissions: list[str]  # the joints driven


def _number(element: ET.Element | None, key: str, default: float) -> float:
    return default if element is None or element.get(key) is None else float(element.get(key, ""))


def _optional(element: ET.Element | None, key: str) -> float | None:
    return None if element is None or element.get(key) is None else float(element.get(key, ""))


def stated(text: str) -> Stated:
    robot = ET.fromstring(text)
    joints = []
    for j in robot.findall("joint"):
        if j.get("type") == "fixed":
            continue
        axis, limit = j.find("axis"), j.find("limit")
        joints.append(
            Joint(
                name=j.get("name", ""),
                type=j.get("type", ""),
                axis=np.array(
                    [float(v) for v in (axis.get("xyz", "1 0 0") if axis is not None else "1 0 0").split()]
                ),
                lower=_number(limit, "lower", -math.inf),
                upper=_number(limit, "upper", math.inf),
                effort=_optional(limit, "effort"),
                velocity=_optional(limit, "velocity"),
                damping=_number(j.find("dynamics"), "damping", 0.0),
            )
        )
    masses, inertias = {}, {}
    for link in robot.findall("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        mass, i = inertial.find("mass"), inertial.find("inertia")
        assert mass is not None and i is not None
        masses[link.get("name", "")] = float(mass.get("value", "0"))
        v = {k: float(i.get(k, "0")) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        inertias[link.get("name", "")] = np.array(
            [[v["ixx"], v["ixy"], v["ixz"]], [v["ixy"], v["iyy"], v["iyz"]], [v["ixz"], v["iyz"], v["izz"]]]
        )
    driven = [j.get("name", "") for t in robot.findall("transmission") for j in t.findall("joint")]
    return Stated(joints, masses, inertias, driven)


@pytest.fixture(params=list(URDFS), scope="module")
def case(request: pytest.FixtureRequest) -> tuple[str, str, dict[str, float]]:
    make, q0 = URDFS[request.param]
    return request.param, make(), q0


def test_the_driven_joints_state_an_effort_and_a_speed_other_readers_take_as_limits(case):
    # Drake makes no actuator of a joint whose effort limit is 0 and reads a
    # velocity limit of 0 as one; URDF requires both on revolute and
    # prismatic joints. A driven joint states both > 0, or no <limit> at all
    # (a continuous joint: no bound).
    name, text, _ = case
    facts = stated(text)
    project = bb.UrdfPlant(text)
    assert list(project.joints) == [j.name for j in facts.joints]
    assert list(project.input_names) == [f"{j}.effort" for j in facts.transmissions]
    for j in facts.joints:
        if j.effort is not None:
            assert j.effort > 0.0, f"{name}: joint {j.name!r} states effort={j.effort}"
        if j.velocity is not None:
            assert j.velocity > 0.0, f"{name}: joint {j.name!r} states velocity={j.velocity}"


def test_each_transmission_is_one_drake_makes_an_actuator_of(case):
    # Drake's parser needs a SimpleTransmission with a named <actuator> (it
    # refuses one without); blockbridge itself reads only the <joint>.
    name, text, _ = case
    for t in ET.fromstring(text).findall("transmission"):
        kind = t.get("type") or t.findtext("type", "")
        assert kind.endswith("SimpleTransmission"), f"{name}: transmission {t.get('name')!r} type {kind!r}"
        actuator = t.find("actuator")
        assert actuator is not None and actuator.get("name"), f"{name}: transmission {t.get('name')!r}"


def test_the_cartpole_slider_states_the_plants_own_force_bounds():
    # The effort is the force the plant applies at most: its clamp, else the
    # largest it takes before a run ends as "diverged" (far above any use).
    clamped = stated(bb.CartPole(force_limit=10.0).urdf).joints[0]
    assert (clamped.name, clamped.effort, clamped.velocity) == ("x", 10.0, 1e6)
    free = stated(bb.CartPole().urdf).joints[0]
    assert free.effort is not None and 1e6 < free.effort < math.inf


# -- MuJoCo ---------------------------------------------------------------
@pytest.fixture(scope="module")
def mujoco():
    return pytest.importorskip(
        "mujoco", reason="MuJoCo (the mujoco package, a test dependency) is not installed"
    )


def _mujoco_model(mujoco, text: str):
    model = mujoco.MjModel.from_xml_string(text)
    model.opt.gravity[:] = (0.0, 0.0, -G)
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
    model.opt.timestep = 1e-4
    return model


def test_mujoco_reads_the_joints_masses_and_inertias_the_file_states(case, mujoco):
    name, text, _ = case
    facts = stated(text)
    m = _mujoco_model(mujoco, text)
    kinds = {"prismatic": mujoco.mjtJoint.mjJNT_SLIDE, "revolute": mujoco.mjtJoint.mjJNT_HINGE}
    assert [m.joint(i).name for i in range(m.njnt)] == [j.name for j in facts.joints]
    for i, j in enumerate(facts.joints):
        assert m.jnt_type[i] == kinds.get(j.type, mujoco.mjtJoint.mjJNT_HINGE), f"{name}: {j.name}"
        np.testing.assert_allclose(m.jnt_axis[i], j.axis / np.linalg.norm(j.axis), atol=1e-12)
        assert m.dof_damping[m.jnt_dofadr[i]] == pytest.approx(j.damping, rel=1e-12)
        bounded = j.type in ("revolute", "prismatic") and math.isfinite(j.lower) and math.isfinite(j.upper)
        assert bool(m.jnt_limited[i]) == bounded, f"{name}: {j.name}"
        if bounded:
            np.testing.assert_allclose(m.jnt_range[i], [j.lower, j.upper], rtol=1e-12)
    for link, mass in facts.masses.items():
        body = m.body(link)
        assert m.body_mass[body.id] == pytest.approx(mass, rel=1e-12), f"{name}: {link}"
        # MuJoCo keeps the principal moments: the eigenvalues of the stated tensor.
        np.testing.assert_allclose(
            np.sort(m.body_inertia[body.id]), np.linalg.eigvalsh(facts.inertias[link]), rtol=1e-6, atol=1e-15
        )


def test_mujoco_and_the_project_integrate_the_same_passive_motion(case, mujoco):
    # The same start, no input: every mass, inertia, frame, axis and damping
    # enters the motion; ODE (first order, 10 sub-steps) and MuJoCo's RK4
    # agree to integration error, a misread parameter moves it by far more.
    name, text, q0 = case
    dt, steps = 1e-3, 200  # 0.2 s: every start stays clear of its stops
    plant = bb.UrdfPlant(text, dt=dt, substeps=10, q0=q0, gravity=G, actuated=[])
    m = _mujoco_model(mujoco, text)
    data = mujoco.MjData(m)
    joints = [m.joint(i).name for i in range(m.njnt)]
    for i, j in enumerate(joints):
        data.qpos[m.jnt_qposadr[i]] = q0.get(j, 0.0)
    names = list(plant.state_names)
    ours, theirs = [], []
    for _ in range(steps):
        plant.step([])
        mujoco.mj_step(m, data, nstep=round(dt / m.opt.timestep))
        state = plant.state()
        ours.append([state[names.index(f"{j}.q")] for j in joints])
        theirs.append([data.qpos[m.jnt_qposadr[i]] for i in range(len(joints))])
    ours_a, theirs_a = np.array(ours), np.array(theirs)
    moved = np.abs(theirs_a - theirs_a[0]).max()
    assert moved > 1e-3, f"{name}: the start is a rest point, nothing is compared"
    assert np.abs(ours_a - theirs_a).max() < 1e-2 * moved, f"{name}: {np.abs(ours_a - theirs_a).max(axis=0)}"


# -- Drake and PyBullet (large; where installed) -----------------------------
def test_drake_makes_an_actuator_of_each_driven_joint_with_its_effort_limit(case):
    pydrake = pytest.importorskip(
        "pydrake", reason="Drake (pydrake) is not installed: the Drake reading of the URDFs is not checked"
    )
    del pydrake
    from pydrake.multibody.parsing import Parser
    from pydrake.multibody.plant import MultibodyPlant
    from pydrake.multibody.tree import JointActuatorIndex

    name, text, _ = case
    facts = stated(text)
    drake = MultibodyPlant(0.0)
    Parser(drake).AddModelsFromString(text, "urdf")
    drake.Finalize()
    driven = {}
    for i in range(drake.num_actuators()):
        actuator = drake.get_joint_actuator(JointActuatorIndex(i))
        driven[actuator.joint().name()] = actuator.effort_limit()
    by_name = {j.name: j for j in facts.joints}
    assert sorted(driven) == sorted(facts.transmissions), name
    for joint, effort in driven.items():
        assert effort == (by_name[joint].effort or math.inf), f"{name}: {joint}"
    for j in facts.joints:
        limit = drake.GetJointByName(j.name).velocity_upper_limits()[0]
        assert limit == (j.velocity if j.velocity is not None else math.inf), f"{name}: {j.name}"


def test_pybullet_reads_the_joint_types_axes_and_limits(case, tmp_path):
    pybullet = pytest.importorskip(
        "pybullet", reason="PyBullet is not installed: the PyBullet reading of the URDFs is not checked"
    )
    name, text, _ = case
    facts = stated(text)
    path = tmp_path / f"{name}.urdf"
    path.write_text(text)
    client = pybullet.connect(pybullet.DIRECT)
    try:
        body = pybullet.loadURDF(str(path), useFixedBase=True, physicsClientId=client)
        infos = [
            pybullet.getJointInfo(body, i, physicsClientId=client) for i in range(pybullet.getNumJoints(body))
        ]
    finally:
        pybullet.disconnect(client)
    moving = [info for info in infos if info[2] != pybullet.JOINT_FIXED]
    assert [info[1].decode() for info in moving] == [j.name for j in facts.joints]
    for info, j in zip(moving, facts.joints, strict=True):
        kind = pybullet.JOINT_PRISMATIC if j.type == "prismatic" else pybullet.JOINT_REVOLUTE
        assert info[2] == kind, f"{name}: {j.name}"
        np.testing.assert_allclose(info[13], j.axis / np.linalg.norm(j.axis), atol=1e-9)
        assert info[10] == (j.effort or 0.0) and info[11] == (j.velocity or 0.0), f"{name}: {j.name}"
