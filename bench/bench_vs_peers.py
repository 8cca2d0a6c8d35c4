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

import blockbridge as bb
from blockbridge import _core

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
from python_pid import PythonPID

K = (-70.7107, -37.8345, 105.5298, 20.9238)  # the tutorials' LQR gain, u = -K x
STATES = ("x", "x_dot", "phi", "phi_dot")
EPISODE_S = 10.0
DT = 1e-3
STEPS = round(EPISODE_S / DT)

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
        _core._bench_bare_ode_steps(plant, STEPS)
        seconds += clock() - start
        phi = abs(plant.state()[2])
    return seconds, STEPS * episodes, phi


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


def pybullet_loop(pybullet: Any) -> Loop:
    client = pybullet.connect(pybullet.DIRECT)
    with tempfile.NamedTemporaryFile("w", suffix=".urdf", delete=False) as f:
        f.write(CARTPOLE_URDF)
    body = pybullet.loadURDF(f.name, useFixedBase=True, physicsClientId=client)
    pybullet.setGravity(0, 0, -9.8, physicsClientId=client)
    pybullet.setTimeStep(DT, physicsClientId=client)
    for joint in (0, 1):  # PyBullet's default velocity motors would hold the joints
        pybullet.setJointMotorControl2(
            body, joint, pybullet.VELOCITY_CONTROL, force=0, physicsClientId=client
        )
        pybullet.changeDynamics(body, joint, linearDamping=0, angularDamping=0, physicsClientId=client)

    def run(episodes: int) -> tuple[float, int, float]:
        k0, k1, k2, k3 = K
        b = 0.1  # the cart's viscous friction, applied with the force
        states, motor, step = pybullet.getJointStates, pybullet.setJointMotorControl2, pybullet.stepSimulation
        torque = pybullet.TORQUE_CONTROL
        seconds, phi = 0.0, 0.0
        for _ in range(episodes):
            pybullet.resetJointState(body, 0, 0.0, 0.0, physicsClientId=client)
            pybullet.resetJointState(body, 1, 0.1, 0.0, physicsClientId=client)
            start = clock()
            for _ in range(STEPS):
                (x, x_dot, _, _), (phi, phi_dot, _, _) = states(body, (0, 1), physicsClientId=client)
                force = -(k0 * x + k1 * x_dot + k2 * phi + k3 * phi_dot) - b * x_dot
                motor(body, 0, torque, force=force, physicsClientId=client)
                step(physicsClientId=client)
            seconds += clock() - start
        return seconds, STEPS * episodes, abs(phi)

    return run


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
    loops: dict[str, Loop] = {"bare ODE step, C++ loop, LQR inline (floor)": bare_ode}
    notes = []
    mujoco, pybullet, numba = optional("mujoco"), optional("pybullet"), optional("numba")
    if mujoco is not None:
        loops["(a) MuJoCo inline Python loop"] = mujoco_loop(mujoco)
    else:
        notes.append("MuJoCo is not installed (pip install mujoco): (a) skipped")
    if pybullet is not None:
        loops["(b) PyBullet Python loop"] = pybullet_loop(pybullet)
    else:
        notes.append("PyBullet is not installed (pip install pybullet): (b) skipped")
    loops["(c) blockbridge, numpy-style Python block"] = blockbridge_loop(NumpyStyleLQR)
    loops["(d) blockbridge, fast-style Python block"] = blockbridge_loop(FastStyleLQR)
    if numba is not None:
        loops["(e) blockbridge, compiled block (numba)"] = blockbridge_loop(CompiledLQR)
        blockbridge_loop(CompiledLQR)(1)  # compile outside the timing
    else:
        notes.append("numba is not installed (pip install 'blockbridge-ode[jit]'): (e) skipped")
    loops["(f) blockbridge, C++ StateFeedback block"] = blockbridge_loop(lambda: bb.blocks.StateFeedback(K))
    loops["blockbridge, examples/python_pid.py (fast style)"] = blockbridge_loop(
        lambda: PythonPID(kp=100.0, ki=20.0, kd=20.0)
    )

    ns: dict[str, list[float]] = {name: [] for name in loops}
    final: dict[str, float] = {}
    for _ in range(5):
        for name, loop in loops.items():
            seconds, steps, final[name] = loop(episodes)
            ns[name].append(seconds / steps * 1e9)
    med = {name: statistics.median(v) for name, v in ns.items()}
    floor = med["bare ODE step, C++ loop, LQR inline (floor)"]
    mj = med.get("(a) MuJoCo inline Python loop")
    print(
        f"cart-pole + 4-state LQR, 1 ms, {episodes} episodes of {EPISODE_S:g} s per run, median of 5"
        + (f" (MuJoCo {mujoco.__version__})" if mujoco is not None else "")
    )
    print(f"  {'loop':<50} {'ns/step':>8} {'/floor':>7} {'/MuJoCo':>8}  final |phi|")
    for name, value in med.items():
        vs_mj = f"{value / mj:7.2f}x" if mj else "      -"
        print(f"  {name:<50} {value:8.0f} {value / floor:6.2f}x {vs_mj}  {final[name]:.1e}")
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
