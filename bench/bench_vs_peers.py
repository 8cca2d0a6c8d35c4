"""The same closed loop in each tool's own Python idiom, as ratios to the bare ODE step and to MuJoCo.

The CTMS cart-pole (M=0.5, m=0.2, b=0.1, l=0.3, I=0.006, 1 ms), held upright
from phi0 = 0.1 rad by the tutorials' 4-state LQR (u = -K x), in 10 s episodes
(so no run decays to subnormals):

    (a) MuJoCo: its inline Python loop (ctrl[0] = -(k0*qpos[0] + ...); mj_step),
        the identical model in MJCF
    (b) PyBullet: its Python loop (getJointStates, setJointMotorControl2, stepSimulation)
    (c) blockbridge, the block in the numpy style (y["force"][0] = -(k0*u["x"][0] + ...))
    (d) blockbridge, the block in the fast style (y.force = -(k0*u.x + ...))
    (e) blockbridge, a compiled block (bb.CompiledBlock, numba)
    (f) blockbridge, the C++ StateFeedback block
    and examples/python_pid.py (fast style), the bare ODE step (the floor: plant.step
    with the LQR inline in a C++ loop), and compiled blocks in one and two threads
    (one Simulation per thread running episodes one after another, as a user would).

Each loop is timed by the CPU time of the thread running it (time.thread_time):
on an idle machine that is its wall time, and on a loaded one it is still what
the loop itself cost, not the time other programs had the core.
Interleaved, median of 5 runs of `episodes` episodes each; every figure also
as a ratio to the floor and to MuJoCo; each loop's final |phi| shows it
balanced. A peer that is not installed (pip install mujoco pybullet numba, or
"blockbridge-ode[bench,jit]") is skipped with a note.

    python bench/bench_vs_peers.py [episodes]
"""

from __future__ import annotations

import importlib
import os
import statistics
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from floors import floors  # blockbridge_bench: the C++ floors (bench/floors.py)
from scipy.integrate import solve_ivp

import blockbridge as bb

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
from python_pid import PythonPID

K = (-70.7107, -37.8345, 105.5298, 20.9238)  # the tutorials' LQR gain, u = -K x
STATES = ("x", "x_dot", "phi", "phi_dot")
EPISODE_S = 10.0
DT = 1e-3
STEPS = round(EPISODE_S / DT)
# The agreement check's horizon: long enough for the state to move well away from phi0.
CHECK_STEPS = 300

CARTPOLE_MJCF = """
<mujoco>
  <option timestep="0.001" gravity="0 0 -9.8" integrator="Euler"/>
  <worldbody>
    <body name="cart">
      <joint name="slide" type="slide" axis="1 0 0" damping="0.1"/>
      <inertial pos="0 0 0" mass="0.5" diaginertia="0.001 0.001 0.001"/>
      <body name="pole">
        <joint name="hinge" type="hinge" axis="0 -1 0"/>
        <inertial pos="0 0 0.3" mass="0.2" diaginertia="0.006 0.006 0.006"/>
      </body>
    </body>
  </worldbody>
  <actuator><motor joint="slide" gear="1"/></actuator>
</mujoco>
"""

# The same cart-pole for PyBullet: a slider and a hinge (axis -y, so phi > 0 leans towards -x).
CARTPOLE_URDF = """<?xml version="1.0"?>
<robot name="cartpole">
  <link name="world"/>
  <link name="cart">
    <inertial><origin xyz="0 0 0"/><mass value="0.5"/>
      <inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="pole">
    <inertial><origin xyz="0 0 0.3"/><mass value="0.2"/>
      <inertia ixx="0.006" iyy="0.006" izz="0.006" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="slide" type="prismatic">
    <parent link="world"/><child link="cart"/><axis xyz="1 0 0"/>
    <limit lower="-1000" upper="1000" effort="1000" velocity="1000"/>
  </joint>
  <joint name="hinge" type="continuous">
    <parent link="cart"/><child link="pole"/><axis xyz="0 -1 0"/>
  </joint>
</robot>
"""


# -- blockbridge's blocks, each in its style --------------------------------------------------
class NumpyStyleLQR(bb.Block):
    """The documented numpy style: ports as numpy views."""

    def __init__(self) -> None:
        super().__init__(inputs=dict.fromkeys(STATES, 1), outputs={"force": 1})
        self.k = K

    def outputs(self, ctx: bb.Context, u: Any, y: Any) -> None:
        k0, k1, k2, k3 = self.k
        y["force"][0] = -(k0 * u["x"][0] + k1 * u["x_dot"][0] + k2 * u["phi"][0] + k3 * u["phi_dot"][0])


class FastStyleLQR(bb.Block):
    """The fast style: width-1 ports as floats, by attribute."""

    def __init__(self) -> None:
        super().__init__(inputs=dict.fromkeys(STATES, 1), outputs={"force": 1})
        self.k = K

    def outputs(self, ctx: bb.Context, u: Any, y: Any) -> None:
        k0, k1, k2, k3 = self.k
        y.force = -(k0 * u.x + k1 * u.x_dot + k2 * u.phi + k3 * u.phi_dot)


class CompiledLQR(bb.CompiledBlock):
    """The fast style's body, compiled by numba: the gains are a parameter."""

    def __init__(self) -> None:
        super().__init__(inputs=dict.fromkeys(STATES, 1), outputs={"force": 1}, params={"k": K})

    @staticmethod
    def outputs(ctx: Any, u: Any, y: Any) -> None:
        k = ctx.params.k
        y.force = -(k[0] * u.x + k[1] * u.x_dot + k[2] * u.phi + k[3] * u.phi_dot)


# One ODE world step per 1 ms plant step, as each peer takes one mj_step /
# stepSimulation per control step: the same work, and the floor is one dWorldStep.
ONE_PHYSICS_STEP = 1


# The clock of every single-thread figure (see the module docstring).
clock = time.thread_time


# -- the loops: each returns (seconds, steps, final |phi|) for `episodes` episodes ------------
Loop = Callable[[int], tuple[float, int, float]]
# Each loop's state (x, x_dot, phi, phi_dot) after `steps` steps from phi0 = 0.1, untimed:
# against the reference it shows the loop simulates the same mechanism under the same law.
StateAfter = Callable[[int], tuple[float, float, float, float]]


def blockbridge_state(make_block: Callable[[], Any]) -> StateAfter:
    def state(steps: int) -> tuple[float, float, float, float]:
        plant = bb.CartPole(phi0=0.1, substeps=ONE_PHYSICS_STEP)
        sim = bb.Simulation(plant)
        sim.close_loop(make_block())
        sim.run((steps - 1) * DT, log=[])  # `steps` major steps, each one plant step
        x, x_dot, phi, phi_dot = plant.state()
        return x, x_dot, phi, phi_dot

    return state


def bare_ode_state(steps: int) -> tuple[float, float, float, float]:
    plant = bb.CartPole(phi0=0.1, substeps=ONE_PHYSICS_STEP)
    floors.bare_ode_steps(plant, steps)
    x, x_dot, phi, phi_dot = plant.state()
    return x, x_dot, phi, phi_dot


def blockbridge_loop(make_block: Callable[[], Any]) -> Loop:
    def run(episodes: int) -> tuple[float, int, float]:
        seconds, steps, phi = 0.0, 0, 0.0
        for _ in range(episodes):
            plant = bb.CartPole(phi0=0.1, substeps=ONE_PHYSICS_STEP)
            sim = bb.Simulation(plant)
            sim.close_loop(make_block())
            start = clock()
            result = sim.run(EPISODE_S, log=[])
            seconds += clock() - start
            steps += result.steps
            phi = abs(plant.state()[2])
        return seconds, steps, phi

    return run


def bare_ode(episodes: int) -> tuple[float, int, float]:
    seconds, phi = 0.0, 0.0
    for _ in range(episodes):
        plant = bb.CartPole(phi0=0.1, substeps=ONE_PHYSICS_STEP)
        start = clock()
        floors.bare_ode_steps(plant, STEPS)
        seconds += clock() - start
        phi = abs(plant.state()[2])
    return seconds, STEPS * episodes, phi


def mujoco_state(mujoco: Any) -> StateAfter:
    model = mujoco.MjModel.from_xml_string(CARTPOLE_MJCF)

    def state(steps: int) -> tuple[float, float, float, float]:
        k0, k1, k2, k3 = K
        data = mujoco.MjData(model)
        data.qpos[1] = 0.1
        for _ in range(steps):
            data.ctrl[0] = -(k0 * data.qpos[0] + k1 * data.qvel[0] + k2 * data.qpos[1] + k3 * data.qvel[1])
            mujoco.mj_step(model, data)
        return float(data.qpos[0]), float(data.qvel[0]), float(data.qpos[1]), float(data.qvel[1])

    return state


def mujoco_loop(mujoco: Any) -> Loop:
    model = mujoco.MjModel.from_xml_string(CARTPOLE_MJCF)

    def run(episodes: int) -> tuple[float, int, float]:
        k0, k1, k2, k3 = K
        seconds = 0.0
        for _ in range(episodes):
            data = mujoco.MjData(model)
            data.qpos[1] = 0.1
            mj_step, qpos, qvel, ctrl = mujoco.mj_step, data.qpos, data.qvel, data.ctrl
            start = clock()
            for _ in range(STEPS):
                ctrl[0] = -(k0 * qpos[0] + k1 * qvel[0] + k2 * qpos[1] + k3 * qvel[1])
                mj_step(model, data)
            seconds += clock() - start
        return seconds, STEPS * episodes, abs(float(qpos[1]))

    return run


def pybullet_peer(pybullet: Any) -> tuple[Loop, StateAfter]:
    client = pybullet.connect(pybullet.DIRECT)
    with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
        f.write(CARTPOLE_URDF)
    # URDF_USE_INERTIA_FROM_FILE: without it PyBullet recomputes each link's inertia
    # from its collision shapes, and simulates another mechanism.
    body = pybullet.loadURDF(
        f.name, useFixedBase=True, flags=pybullet.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client
    )
    pybullet.setGravity(0, 0, -9.8, physicsClientId=client)
    pybullet.setTimeStep(DT, physicsClientId=client)
    for joint in (0, 1):  # PyBullet's default velocity motors would hold the joints
        pybullet.setJointMotorControl2(
            body, joint, pybullet.VELOCITY_CONTROL, force=0, physicsClientId=client
        )
        pybullet.changeDynamics(body, joint, linearDamping=0, angularDamping=0, physicsClientId=client)

    k0, k1, k2, k3 = K
    b = 0.1  # the cart's viscous friction, applied with the force
    states, motor, step = pybullet.getJointStates, pybullet.setJointMotorControl2, pybullet.stepSimulation
    torque = pybullet.TORQUE_CONTROL

    def reset() -> None:
        pybullet.resetJointState(body, 0, 0.0, 0.0, physicsClientId=client)
        pybullet.resetJointState(body, 1, 0.1, 0.0, physicsClientId=client)

    def run(episodes: int) -> tuple[float, int, float]:
        seconds, phi = 0.0, 0.0
        for _ in range(episodes):
            reset()
            start = clock()
            for _ in range(STEPS):
                (x, x_dot, _, _), (phi, phi_dot, _, _) = states(body, (0, 1), physicsClientId=client)
                force = -(k0 * x + k1 * x_dot + k2 * phi + k3 * phi_dot) - b * x_dot
                motor(body, 0, torque, force=force, physicsClientId=client)
                step(physicsClientId=client)
            seconds += clock() - start
        return seconds, STEPS * episodes, abs(phi)

    def state(steps: int) -> tuple[float, float, float, float]:
        reset()
        for _ in range(steps):
            (x, x_dot, _, _), (phi, phi_dot, _, _) = states(body, (0, 1), physicsClientId=client)
            force = -(k0 * x + k1 * x_dot + k2 * phi + k3 * phi_dot) - b * x_dot
            motor(body, 0, torque, force=force, physicsClientId=client)
            step(physicsClientId=client)
        (x, x_dot, _, _), (phi, phi_dot, _, _) = states(body, (0, 1), physicsClientId=client)
        return x, x_dot, phi, phi_dot

    return run, state


def reference_state(steps: int) -> tuple[float, float, float, float]:
    """The CTMS cart-pole's equations under the same sampled LQR, integrated by scipy.

    Lagrange's equations of a cart (M, viscous friction b) and a pole (m, centre of
    mass l from the hinge, inertia I about it) leaning towards -x for phi > 0, the
    force held over each 1 ms step (zero-order hold), each step integrated by
    solve_ivp to 1e-10: the mechanism every peer models, without any peer's code.
    """
    big_m, m, b, length, inertia, g = 0.5, 0.2, 0.1, 0.3, 0.006, 9.8

    def rhs(_t: float, s: np.ndarray, force: float) -> list[float]:
        _, x_dot, phi, phi_dot = s
        # [[M + m, -m l cos], [-m l cos, I + m l^2]] [x'', phi''] = [F - b x' - m l sin phi'^2, m g l sin]
        a11, a12, a22 = big_m + m, -m * length * np.cos(phi), inertia + m * length * length
        r1 = force - b * x_dot - m * length * np.sin(phi) * phi_dot**2
        r2 = m * g * length * np.sin(phi)
        det = a11 * a22 - a12 * a12
        return [x_dot, (a22 * r1 - a12 * r2) / det, phi_dot, (a11 * r2 - a12 * r1) / det]

    s = np.array([0.0, 0.0, 0.1, 0.0])
    for _ in range(steps):
        force = -float(np.dot(K, s))
        s = solve_ivp(rhs, (0.0, DT), s, args=(force,), rtol=1e-10, atol=1e-12).y[:, -1]
    return float(s[0]), float(s[1]), float(s[2]), float(s[3])


def max_abs_difference(state: tuple[float, ...], reference: tuple[float, ...]) -> float:
    return max(abs(a - r) for a, r in zip(state, reference, strict=True))


def compiled_episodes(episodes: int) -> tuple[int, float]:
    """What a user running simulations in threads does: one Simulation, several episodes.

    Returns (steps, this thread's CPU seconds)."""
    sim = bb.Simulation(bb.CartPole(phi0=0.1, substeps=ONE_PHYSICS_STEP))
    sim.close_loop(CompiledLQR())
    steps, cpu = 0, time.thread_time()
    for _ in range(episodes):
        steps += sim.run(EPISODE_S, log=[]).steps
    return steps, time.thread_time() - cpu


def threaded(threads: int, episodes: int) -> tuple[float, float]:
    """`threads` threads running compiled_episodes at once: (steps per wall second, CPU ns per step).

    The CPU time per step is what each thread's work costs while the others run: the
    same as one thread's when nothing is shared (no lock, no GIL, no contended cache
    line), whatever else the machine runs; the wall-clock throughput scales with it
    only on idle cores."""
    done: list[tuple[int, float]] = []

    def work() -> None:
        done.append(compiled_episodes(episodes))

    workers = [threading.Thread(target=work) for _ in range(threads)]
    start = time.perf_counter()
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    wall = time.perf_counter() - start
    steps = sum(n for n, _ in done)
    return steps / wall, sum(cpu for _, cpu in done) / steps * 1e9


def optional(module: str) -> Any:
    try:
        return importlib.import_module(module)
    except ImportError:
        return None


def main() -> None:
    episodes = int(sys.argv[1]) if len(sys.argv) > 1 else 10
    floor_name = "bare ODE step, C++ loop, LQR inline (floor)"
    loops: dict[str, Loop] = {floor_name: bare_ode}
    checks: dict[str, StateAfter] = {floor_name: bare_ode_state}
    notes = []
    mujoco, pybullet, numba = optional("mujoco"), optional("pybullet"), optional("numba")
    if mujoco is not None:
        loops["(a) MuJoCo inline Python loop"] = mujoco_loop(mujoco)
        checks["(a) MuJoCo inline Python loop"] = mujoco_state(mujoco)
    else:
        notes.append("MuJoCo is not installed (pip install mujoco): (a) skipped")
    if pybullet is not None:
        loops["(b) PyBullet Python loop"], checks["(b) PyBullet Python loop"] = pybullet_peer(pybullet)
    else:
        notes.append("PyBullet is not installed (pip install pybullet): (b) skipped")
    blocks: dict[str, Callable[[], Any]] = {
        "(c) blockbridge, numpy-style Python block": NumpyStyleLQR,
        "(d) blockbridge, fast-style Python block": FastStyleLQR,
    }
    if numba is not None:
        blocks["(e) blockbridge, compiled block (numba)"] = CompiledLQR
        blockbridge_loop(CompiledLQR)(1)  # compile outside the timing
    else:
        notes.append("numba is not installed (pip install 'blockbridge-ode[jit]'): (e) skipped")
    blocks["(f) blockbridge, C++ StateFeedback block"] = lambda: bb.blocks.StateFeedback(K)
    for name, make_block in blocks.items():
        loops[name], checks[name] = blockbridge_loop(make_block), blockbridge_state(make_block)
    # Another law (a PID on phi): timed, but not compared with the LQR's reference.
    loops["blockbridge, examples/python_pid.py (fast style)"] = blockbridge_loop(
        lambda: PythonPID(kp=100.0, ki=20.0, kd=20.0)
    )

    # Every LQR loop's state after CHECK_STEPS steps against scipy's, before any timing.
    reference = reference_state(CHECK_STEPS)
    states = {name: check(CHECK_STEPS) for name, check in checks.items()}
    agreement = {name: max_abs_difference(state, reference) for name, state in states.items()}
    # Against the floor's ODE world: each peer's own integrator, step for step.
    vs_floor = {name: max_abs_difference(state, states[floor_name]) for name, state in states.items()}

    ns: dict[str, list[float]] = {name: [] for name in loops}
    final: dict[str, float] = {}
    for _ in range(5):
        for name, loop in loops.items():
            seconds, steps, final[name] = loop(episodes)
            ns[name].append(seconds / steps * 1e9)
    med = {name: statistics.median(v) for name, v in ns.items()}
    floor = med[floor_name]
    mj = med.get("(a) MuJoCo inline Python loop")
    print(
        f"cart-pole + 4-state LQR, 1 ms, {episodes} episodes of {EPISODE_S:g} s per run, median of 5"
        + (f" (MuJoCo {mujoco.__version__})" if mujoco is not None else "")
    )
    print(
        f"  vs ref, vs floor: max |state - other| over (x, x_dot, phi, phi_dot) after {CHECK_STEPS} steps "
        f"({CHECK_STEPS * DT:g} s); ref: scipy's solve_ivp of the same equations and law "
        f"(|phi| {abs(reference[2]):.1e}, |phi_dot| {abs(reference[3]):.1e}), floor: the bare ODE step's"
    )
    print(f"  {'loop':<50} {'ns/step':>8} {'/floor':>7} {'/MuJoCo':>8}  final |phi|   vs ref  vs floor")
    for name, value in med.items():
        vs_mj = f"{value / mj:7.2f}x" if mj else "      -"
        check = f"{agreement[name]:8.1e}  {vs_floor[name]:8.1e}" if name in agreement else "  (not the LQR)"
        print(f"  {name:<50} {value:8.0f} {value / floor:6.2f}x {vs_mj}  {final[name]:11.1e} {check}")
    if numba is not None:
        runs = {n: [threaded(n, episodes) for _ in range(3)] for n in (1, 2)}
        rate = {n: statistics.median(r for r, _ in runs[n]) for n in runs}
        cpu = {n: statistics.median(c for _, c in runs[n]) for n in runs}
        load = os.getloadavg()[0]
        print(
            f"  compiled blocks in threads (one Simulation per thread, {episodes} episodes each): "
            f"1 thread {rate[1]:,.0f} steps/s, 2 threads {rate[2]:,.0f} steps/s "
            f"({rate[2] / rate[1]:.2f}x the throughput; load average {load:.1f} on {os.cpu_count()} cores);\n"
            f"  CPU time per step {cpu[1]:.0f} ns in 1 thread, {cpu[2]:.0f} ns in each of 2 "
            f"({cpu[2] / cpu[1]:.2f}x: 1.00 is no contention, 2x the throughput on 2 idle cores)"
        )
    for note in notes:
        print(f"  note: {note}")


if __name__ == "__main__":
    main()
