"""The same closed loop in MuJoCo's Python loop and in blockbridge, as ratios to each floor.

The cart-pole of the case study (M=0.5, m=0.2, l=0.3, I=0.006, b=0.1, 1 ms),
balanced from 0.1 rad by examples/python_pid.py's PythonPID. MuJoCo's way is
a Python loop: read the state, call the controller, set ctrl, mj_step.
blockbridge's way is the C++ engine calling the same block every step.
Needs `pip install mujoco` (not a dependency of blockbridge); 2e5 steps a run,
median of 5, interleaved.

    python bench/bench_vs_mujoco.py [steps]
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

import blockbridge as bb
from blockbridge import _core
from blockbridge._ports import PortMap

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
from python_pid import PythonPID

GAINS = {"kp": 100.0, "ki": 20.0, "kd": 20.0}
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


class _Ctx:
    """What the block reads of ctx outside the engine."""

    sample_period = 1e-3
    dt = 1e-3
    t = 0.0
    step = 0


def mujoco_loop(mujoco: Any, steps: int, with_controller: bool) -> tuple[float, float]:
    model = mujoco.MjModel.from_xml_string(CARTPOLE_MJCF)
    data = mujoco.MjData(model)
    data.qpos[1] = 0.1
    pid, ctx = PythonPID(**GAINS), _Ctx()
    phi, force = np.zeros(1), np.zeros(1)
    u, y = PortMap({"phi": phi}), PortMap({"force": force})
    pid.initialize(ctx)
    step, qpos, ctrl = mujoco.mj_step, data.qpos, data.ctrl
    start = time.perf_counter()
    for _ in range(steps):
        if with_controller:
            phi[0] = qpos[1]
            pid.outputs(ctx, u, y)
            pid.update(ctx, u)
            ctrl[0] = force[0]
        step(model, data)
    return (time.perf_counter() - start) / steps * 1e9, float(qpos[1])


def blockbridge_loop(steps: int) -> tuple[float, float]:
    plant = bb.CartPole(phi0=0.1, substeps=1)
    sim = bb.Simulation(plant)
    sim.close_loop(PythonPID(**GAINS))
    start = time.perf_counter()
    result = sim.run((steps - 1) * sim.dt, log=[])
    assert result.completed
    return (time.perf_counter() - start) / steps * 1e9, plant.state()[2]


def main() -> None:
    try:
        import mujoco
    except ImportError:
        print("bench_vs_mujoco: MuJoCo is not installed (pip install mujoco); nothing measured")
        return
    steps = int(sys.argv[1]) if len(sys.argv) > 1 else 200_000
    runs: dict[str, list[float]] = {k: [] for k in ("ode", "mj", "mj_pid", "bb_pid")}
    finals: dict[str, float] = {}
    for _ in range(5):
        runs["ode"].append(
            _core._bench_bare_ode_steps(bb.CartPole(phi0=0.1, substeps=1), steps) / steps * 1e9
        )
        runs["mj"].append(mujoco_loop(mujoco, steps, False)[0])
        ns, finals["mj_pid"] = mujoco_loop(mujoco, steps, True)
        runs["mj_pid"].append(ns)
        ns, finals["bb_pid"] = blockbridge_loop(steps)
        runs["bb_pid"].append(ns)
    med = {k: statistics.median(v) for k, v in runs.items()}
    print(f"closed loop with the Python PID block, {steps} steps, median of 5 (MuJoCo {mujoco.__version__})")
    print(f"  floor: bare ODE step, C++ loop                {med['ode']:8.0f} ns/step")
    print(f"  floor: bare mj_step, Python loop              {med['mj']:8.0f} ns/step")
    print(
        f"  MuJoCo Python loop + Python PID               {med['mj_pid']:8.0f} ns/step  "
        f"{med['mj_pid'] / med['mj']:5.2f}x its floor   final phi {finals['mj_pid']:+.1e}"
    )
    print(
        f"  blockbridge engine + Python PID block         {med['bb_pid']:8.0f} ns/step  "
        f"{med['bb_pid'] / med['ode']:5.2f}x its floor   final phi {finals['bb_pid']:+.1e}"
    )
    print(f"  blockbridge / MuJoCo, same closed loop: {med['bb_pid'] / med['mj_pid']:.2f}x the time per step")


if __name__ == "__main__":
    main()
