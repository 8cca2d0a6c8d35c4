"""Many plants in one call: per plant-step cost of bb.Batch against its floor and its peers.

The CTMS cart-pole at 1 ms (one physics step per plant period, as
bench_vs_peers.py), an LQR vectorized over the batch in numpy, at
N = 1, 64, 1024 copies and threads = 1, 2:

- blockbridge batch, a vectorized numpy LQR block (one Python call per step for all N);
- blockbridge batch, the C++ StateFeedback in every copy (no Python per step);
- the bare ODE floor: N independent worlds stepped in lockstep in a C++ loop (one
  step of each in turn, as a batch steps them; LQR inline): the targets' floor;
  and, as context, the other order (each world run to its end before the next);
- MuJoCo's rollout, nstep = 1 per call, the LQR in numpy between calls, the same
  MJCF as bench_vs_peers.py; and MuJoCo's per-env Python loop (mj_step per copy);
- as context, not peers: Gymnasium's SyncVectorEnv of CartPole-v1 and its numpy
  CartPoleVectorEnv (analytic equations, no physics engine, one Euler step per
  "plant-step"); EnvPool's CartPole-v1 when it is installed.

The last line is the 2-thread speed-up at N = 1024 as the median of paired runs (1 and 2
threads back to back), steadier on a shared machine than a ratio of the table's bests.

Run: .venv/bin/python bench/bench_batch.py  (mujoco: pip install 'blockbridge-ode[bench]').
Timings on a loaded machine are provisional: read the ratios of one run. On a
shared machine, ``OPENBLAS_NUM_THREADS=1 ... bench_batch.py --cpu-time`` times
the 1-thread cells by the process's CPU time instead (best of 5).
"""

from __future__ import annotations

import importlib
import os
import sys
import time
from collections.abc import Callable
from time import perf_counter as clock
from typing import Any

import numpy as np
from floors import floors  # blockbridge_bench: the C++ floors (bench/floors.py)

import blockbridge as bb

sys.path.insert(0, os.path.dirname(__file__))
from bench_vs_peers import CARTPOLE_MJCF, ONE_PHYSICS_STEP  # the same rig and MJCF

K = np.array([-70.71, -37.83, 105.53, 20.92])  # design.lqr(params, Q=[5000, 0, 100, 0], R=1)
SIZES = (1, 64, 1024)
THREADS = (1, 2)
PLANT_STEPS = 200_000  # per measurement, split over the copies
REPEATS = 3  # each cell is the best of this many measurements
FLOOR = "bare ODE floor (N worlds in lockstep, C++)"


class VecLQR(bb.Block):
    def __init__(self) -> None:
        super().__init__(
            inputs=dict.fromkeys(("x", "x_dot", "phi", "phi_dot"), 1), outputs={"force": 1}, vectorized=True
        )

    def outputs(self, ctx: Any, u: Any, y: Any) -> None:
        y.force = -(K[0] * u.x + K[1] * u.x_dot + K[2] * u.phi + K[3] * u.phi_dot)


def plant(i: int) -> bb.CartPole:
    return bb.CartPole(phi0=0.05 + 1e-4 * i, substeps=ONE_PHYSICS_STEP)


def steps_for(n: int) -> int:
    return max(50, PLANT_STEPS // n)


def batch_vectorized(n: int, threads: int) -> float:
    batch = bb.Batch(lambda i: bb.Simulation(plant(i)), n=n, threads=threads)
    batch.close_loop(VecLQR())
    steps = steps_for(n)
    start = clock()
    batch.run((steps - 1) * 1e-3, log=[])
    return (clock() - start) / (n * steps)


def batch_state_feedback(n: int, threads: int) -> float:
    def make(i: int) -> bb.Simulation:
        sim = bb.Simulation(plant(i))
        sim.close_loop(bb.blocks.StateFeedback(k=list(K)))
        return sim

    batch = bb.Batch(make, n=n, threads=threads)
    steps = steps_for(n)
    start = clock()
    batch.run((steps - 1) * 1e-3, log=[])
    return (clock() - start) / (n * steps)


def bare_ode_floor(n: int, threads: int = 1) -> float:
    """The floor the targets use: N worlds in lockstep (one step of each in turn, as a batch steps).

    On 2 threads each takes half the worlds with no synchronisation at all: what the machine's second
    core can give, against which the batch's 2-thread speed-up is read."""
    plants = [plant(i) for i in range(n)]
    steps = steps_for(n)
    start = clock()
    floors.bare_ode_lockstep(plants, steps, threads)
    return (clock() - start) / (n * steps)


def bare_ode_each_to_end(n: int) -> float:
    """The other order, as context: each world run to its end before the next (its memory stays in cache)."""
    plants = [plant(i) for i in range(n)]
    steps = steps_for(n)
    start = clock()
    for p in plants:
        floors.bare_ode_steps(p, steps)
    return (clock() - start) / (n * steps)


def mujoco_rollout(mujoco: Any, n: int, threads: int) -> float:
    from mujoco import rollout

    model = mujoco.MjModel.from_xml_string(CARTPOLE_MJCF)
    datas = [mujoco.MjData(model) for _ in range(threads)]
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    size = mujoco.mj_stateSize(model, spec)
    state = np.zeros((n, size))
    data = mujoco.MjData(model)
    data.qpos[1] = 0.05
    mujoco.mj_getState(model, data, state[0], spec)
    state[:] = state[0]
    steps = steps_for(n)
    qpos = 1  # FULLPHYSICS: time, qpos (x, hinge), qvel (x_dot, hinge rate), ...
    control = np.zeros((n, 1, 1))
    with rollout.Rollout(nthread=threads) as pool:
        start = clock()
        for _ in range(steps):
            s = state
            # the hinge turns about -y, as the ODE plant's phi: the same K
            control[:, 0, 0] = -(
                K[0] * s[:, qpos] + K[1] * s[:, qpos + 2] + K[2] * s[:, qpos + 1] + K[3] * s[:, qpos + 3]
            )
            out, _ = pool.rollout([model], datas, state, control, nstep=1)
            state = out[:, -1, :]
        seconds = clock() - start
    return seconds / (n * steps)


def mujoco_loop(mujoco: Any, n: int) -> float:
    model = mujoco.MjModel.from_xml_string(CARTPOLE_MJCF)
    datas = [mujoco.MjData(model) for _ in range(n)]
    for d in datas:
        d.qpos[1] = 0.05
    steps = steps_for(n)
    mj_step = mujoco.mj_step
    start = clock()
    for _ in range(steps):
        for d in datas:
            q, v = d.qpos, d.qvel
            d.ctrl[0] = -(K[0] * q[0] + K[1] * v[0] + K[2] * q[1] + K[3] * v[1])
            mj_step(model, d)
    return (clock() - start) / (n * steps)


def gym_sync(gym: Any, n: int) -> float:
    envs = gym.vector.SyncVectorEnv([lambda: gym.make("CartPole-v1") for _ in range(n)])
    envs.reset(seed=0)
    actions = np.ones(n, dtype=np.int64)
    steps = max(20, steps_for(n) // 10)
    start = clock()
    for _ in range(steps):
        envs.step(actions)
    return (clock() - start) / (n * steps)


def gym_cartpole_vector(gym: Any, n: int) -> float:
    from gymnasium.envs.classic_control.cartpole import CartPoleVectorEnv

    envs = CartPoleVectorEnv(num_envs=n)
    envs.reset(seed=0)
    actions = np.ones(n, dtype=np.int64)
    steps = steps_for(n)
    start = clock()
    for _ in range(steps):
        envs.step(actions)
    return (clock() - start) / (n * steps)


def envpool_cartpole(envpool: Any, n: int) -> float:
    envs = envpool.make_gymnasium("CartPole-v1", num_envs=n)
    envs.reset()
    actions = np.ones(n, dtype=np.int32)
    steps = steps_for(n)
    start = clock()
    for _ in range(steps):
        envs.step(actions)
    return (clock() - start) / (n * steps)


def optional(module: str) -> Any:
    try:
        return importlib.import_module(module)
    except ImportError:
        return None


def measure(fn: Callable[..., float], *args: Any) -> str:
    """The best of REPEATS runs: on a shared machine the others' load only ever adds time."""
    try:
        return f"{min(fn(*args) for _ in range(REPEATS)) * 1e9:9.0f}"
    except Exception as err:  # a peer whose API differs here: say so, keep the others
        return f"  failed: {type(err).__name__}: {err}"[:60]


def paired_speedups(n: int, rounds: int = 9) -> str:
    """2 threads over 1 as the median of `rounds` ratios of runs made back to back.

    On a shared machine the other tenants' load comes and goes over seconds: a 1-thread and a
    2-thread run made one after the other see the same machine, and the median of their ratios
    is steadier than a ratio of two bests taken minutes apart."""
    cases = {
        "vectorized LQR": batch_vectorized,
        "C++ StateFeedback": batch_state_feedback,
        "bare floor": bare_ode_floor,
    }
    parts = []
    for name, fn in cases.items():
        ratios = sorted(fn(n, 1) / fn(n, 2) for _ in range(rounds))
        parts.append(f"{name} {ratios[rounds // 2]:.2f}x")
    return f"N={n}, 2 threads over 1, median of {rounds} paired runs: " + ", ".join(parts)


def main() -> None:
    global clock, THREADS, REPEATS
    if "--cpu-time" in sys.argv[1:]:
        # On a shared machine: the process's CPU time (all its threads), which others' load barely
        # touches, best of 5; 1 thread only (CPU time cannot show a second thread's speed-up).
        clock, THREADS, REPEATS = time.process_time, (1,), 5
    mujoco, gym, envpool = optional("mujoco"), optional("gymnasium"), optional("envpool")
    print(
        f"ns per plant-step, CTMS cart-pole at 1 ms, {PLANT_STEPS} plant-steps a measurement, "
        f"best of {REPEATS}, {'CPU time' if clock is time.process_time else 'wall time'} (provisional); "
        "the floor steps the worlds in lockstep, as the batch does"
    )
    rows: dict[str, dict[tuple[int, int], str]] = {}

    def row(name: str, n: int, threads: int, fn: Callable[..., float], *args: Any) -> None:
        rows.setdefault(name, {})[(n, threads)] = measure(fn, *args)

    for n in SIZES:
        row("context: bare ODE, each world run to its end", n, 1, bare_ode_each_to_end, n)
        for t in THREADS:
            row(FLOOR, n, t, bare_ode_floor, n, t)
            row("bb.Batch, vectorized numpy LQR", n, t, batch_vectorized, n, t)
            row("bb.Batch, C++ StateFeedback", n, t, batch_state_feedback, n, t)
            if mujoco is not None:
                row("MuJoCo rollout, nstep=1, numpy LQR", n, t, mujoco_rollout, mujoco, n, t)
        if mujoco is not None:
            row("MuJoCo per-env Python loop", n, 1, mujoco_loop, mujoco, n)
        if gym is not None:
            row("context: Gymnasium SyncVectorEnv CartPole-v1", n, 1, gym_sync, gym, n)
            row("context: Gymnasium CartPoleVectorEnv (numpy)", n, 1, gym_cartpole_vector, gym, n)
        if envpool is not None:
            row("context: EnvPool CartPole-v1", n, 1, envpool_cartpole, envpool, n)
    columns = [(n, t) for n in SIZES for t in THREADS]
    print(f"  {'':<46}" + "".join(f"{f'N={n} t={t}':>11}" for n, t in columns))
    for name, cells in rows.items():
        print(f"  {name:<46}" + "".join(f"{cells.get(c, ''):>11}" for c in columns))
    for note in (
        None
        if mujoco is not None
        else "MuJoCo is not installed (pip install 'blockbridge-ode[bench]'): skipped",
        None if envpool is not None else "EnvPool is not installed (pip install envpool): skipped",
    ):
        if note:
            print(note)
    floor = rows[FLOOR]
    vec = rows["bb.Batch, vectorized numpy LQR"]
    rollout = rows.get("MuJoCo rollout, nstep=1, numpy LQR", {})
    for n in SIZES:
        try:
            f1, v1 = float(floor[(n, 1)]), float(vec[(n, 1)])
            line = f"N={n}: vectorized LQR, 1 thread: {v1 / f1:.2f}x the floor"
            if (n, 1) in rollout:
                line += f", {v1 / float(rollout[(n, 1)]):.2f}x MuJoCo rollout's time"
            if (n, 2) in vec:
                line += f"; 2 threads: {v1 / float(vec[(n, 2)]):.2f}x the throughput of 1"
                line += f" (the bare floor's: {f1 / float(floor[(n, 2)]):.2f}x)"
            print(line)
        except (ValueError, KeyError):
            pass
    if 2 in THREADS:
        print(paired_speedups(1024))


if __name__ == "__main__":
    main()
