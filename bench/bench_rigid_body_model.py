"""The nonlinear model of a URDF plant (Pinocchio, RK4) against the ODE plant of the same URDF:
cost per step and angle error, as ratios to the bare ODE step.

The cart-pole's own URDF (``bb.CartPole().urdf``: the CTMS cart-pole, M=0.5, m=0.2, b=0.1,
l=0.3, I=0.006, g=9.8), 1 ms, the cart-pole's default 4 sub-steps, held from phi0 = 0.1 rad by
the tutorials' 4-state LQR (u = -K x) computed inline in each loop:

    floor  the bare ODE step: bb.CartPole.step in a C++ loop, LQR inline (bench/floors.py)
    (a)    bb.UrdfPlant of the URDF (ODE, 4 world steps per plant step), stepped from Python
    (b)    RigidBodyModel of that plant (Pinocchio's ABA, RK4 at 1 ms / 4), stepped from Python
    (c)    the cart-pole's hand-derived nonlinear model (bb.CartPoleNonlinearModel, C++ RK4 at
           1 ms / 4), stepped from Python: what RK4 costs without Pinocchio and Python in it

Angle error: max |phi - phi_ref| over the first CHECK_STEPS steps, phi_ref the same
equations (blockbridge.models.nonlinear_rhs) under the same sampled law, each 1 ms step
integrated by scipy's solve_ivp to 1e-10: no plant's code in the reference. Cost: CPU time of
the loop's thread per step, median of 5 interleaved runs of `episodes` episodes of 10 s.

    python bench/bench_rigid_body_model.py [episodes]
"""

from __future__ import annotations

import statistics
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from floors import floors  # blockbridge_bench: the C++ floors (bench/floors.py)
from scipy.integrate import solve_ivp

import blockbridge as bb
from blockbridge import models
from blockbridge.plants.rigid_body_model import RigidBodyModel

K = np.array([-70.7107, -37.8345, 105.5298, 20.9238])  # the tutorials' LQR gain, u = -K x
PHI0 = 0.1
DT = 1e-3
SUBSTEPS = 4  # the cart-pole's default
EPISODE_S = 10.0
STEPS = round(EPISODE_S / DT)
CHECK_STEPS = 1000
clock = time.thread_time
# The URDF plant's state (x.q, phi.q, x.qd, phi.qd) in the LQR's order (x, x_dot, phi, phi_dot).
URDF_ORDER = [0, 2, 1, 3]


def urdf_plant() -> bb.UrdfPlant:
    return bb.UrdfPlant(bb.CartPole().urdf, dt=DT, substeps=SUBSTEPS, q0={"phi": PHI0}, gravity=9.8)


def rigid_body_model() -> RigidBodyModel:
    return RigidBodyModel(urdf_plant())


def cartpole_model() -> Any:
    return models.nonlinear_plant(dt=DT, substeps=SUBSTEPS, phi0=PHI0)


# Each plant kind: (make it, its state in the LQR's order).
Kind = tuple[Callable[[], Any], Callable[[Any], np.ndarray]]
KINDS: dict[str, Kind] = {
    "(a) ODE: UrdfPlant.step from Python": (urdf_plant, lambda p: np.asarray(p.state())[URDF_ORDER]),
    "(b) Pinocchio + RK4: RigidBodyModel.step": (
        rigid_body_model,
        lambda p: np.asarray(p.state())[URDF_ORDER],
    ),
    "(c) C++ RK4: CartPoleNonlinearModel.step": (cartpole_model, lambda p: np.asarray(p.state())),
}


def trajectory(kind: Kind, steps: int) -> np.ndarray:
    """phi at each step of the LQR loop on a fresh plant of `kind`."""
    make, state_of = kind
    plant = make()
    phis = []
    for _ in range(steps):
        s = state_of(plant)
        phis.append(s[2])
        plant.step(float(-K @ s))
    return np.array(phis)


def reference(steps: int) -> np.ndarray:
    rhs = models.nonlinear_rhs()
    s, phis = np.array([0.0, 0.0, PHI0, 0.0]), []
    for _ in range(steps):
        phis.append(s[2])
        force = float(-K @ s)
        s = solve_ivp(rhs, (0.0, DT), s, args=(force,), rtol=1e-10, atol=1e-12).y[:, -1]
    return np.array(phis)


def python_loop(kind: Kind) -> Callable[[int], float]:
    make, state_of = kind

    def run(episodes: int) -> float:
        seconds = 0.0
        for _ in range(episodes):
            plant = make()
            start = clock()
            for _ in range(STEPS):
                plant.step(float(-K @ state_of(plant)))
            seconds += clock() - start
        return seconds

    return run


def floor(episodes: int) -> float:
    seconds = 0.0
    for _ in range(episodes):
        plant = bb.CartPole(phi0=PHI0, substeps=SUBSTEPS)
        start = clock()
        floors.bare_ode_steps(plant, STEPS)
        seconds += clock() - start
    return seconds


def floor_trajectory(steps: int) -> np.ndarray:
    phis = []
    plant = bb.CartPole(phi0=PHI0, substeps=SUBSTEPS)
    for _ in range(steps):
        phis.append(plant.state()[2])
        floors.bare_ode_steps(plant, 1)
    return np.array(phis)


def main() -> None:
    episodes = int(sys.argv[1]) if len(sys.argv) > 1 else 1
    floor_name = "floor: bare ODE step, C++ loop"
    ref = reference(CHECK_STEPS)
    errors = {floor_name: float(np.abs(floor_trajectory(CHECK_STEPS) - ref).max())}
    errors |= {name: float(np.abs(trajectory(kind, CHECK_STEPS) - ref).max()) for name, kind in KINDS.items()}
    loops: dict[str, Callable[[int], float]] = {floor_name: floor}
    loops |= {name: python_loop(kind) for name, kind in KINDS.items()}
    ns: dict[str, list[float]] = {name: [] for name in loops}
    for _ in range(5):
        for name, loop in loops.items():  # interleaved: a change in load hits every loop alike
            ns[name].append(loop(episodes) / (episodes * STEPS) * 1e9)
    med = {name: statistics.median(v) for name, v in ns.items()}
    ode, pinocchio = "(a) ODE: UrdfPlant.step from Python", "(b) Pinocchio + RK4: RigidBodyModel.step"
    print(
        f"cart-pole URDF + 4-state LQR, {DT * 1e3:g} ms, {SUBSTEPS} sub-steps, {episodes} episode(s) of "
        f"{EPISODE_S:g} s per run, median of 5; angle error: max |phi - phi_ref| over {CHECK_STEPS} steps "
        f"(ref: scipy's solve_ivp of the same equations and law, peak |phi| {np.abs(ref).max():.3f} rad)"
    )
    print(f"  {'loop':<44} {'ns/step':>9} {'/floor':>8}  {'angle error (rad)':>17}")
    for name, value in med.items():
        print(f"  {name:<44} {value:9.0f} {value / med[floor_name]:7.2f}x  {errors[name]:17.2e}")
    print(
        f"  ODE / Pinocchio + RK4: {med[ode] / med[pinocchio]:.2f}x the cost per step, "
        f"{errors[ode] / errors[pinocchio]:.1e}x the angle error"
    )


if __name__ == "__main__":
    main()
