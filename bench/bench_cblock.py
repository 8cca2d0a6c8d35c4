"""ns/step of the cart-pole LQR loop with the controller as C++ and as a C module (SIL).

One run per loop and repeat, 1e6 steps, median of 5 (interleaved, so a change
in machine load hits every loop alike):

    bare ODE step (C++ loop, the floor) | plant + C++ StateFeedback |
    plant + bb.blocks.CBlock of the same state feedback, in C

The C module follows blockbridge.codegen's contract (written here, as the
generator writes a state feedback: u = nbar r - K x in StateFeedback's order),
sampled every base step like the C++ block. The goal: the CBlock's loop within
1.1x of the C++ block's; the last column is each block's cost above the floor.

    python bench/bench_cblock.py [steps]
"""

from __future__ import annotations

import json
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

from floors import floors  # blockbridge_bench: the C++ floors (bench/floors.py)

import blockbridge as bb

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
from compiled_controllers import TUTORIAL_K

STATES = ("x", "x_dot", "phi", "phi_dot")

HEADER = """\
typedef double lqr_real_t;
#define LQR_NUM_INPUTS 4
#define LQR_NUM_OUTPUTS 1
#define LQR_SAMPLE_TIME 0.001
typedef struct { double k[4], nbar, r; } lqr_params_t;
typedef struct { const lqr_params_t *params; } lqr_state_t;
extern const lqr_params_t lqr_params;
void lqr_init(lqr_state_t *state, const lqr_params_t *params);
void lqr_reset(lqr_state_t *state);
void lqr_step(lqr_state_t *state, const lqr_real_t *inputs, lqr_real_t *outputs);
void lqr_output(const lqr_state_t *state, const lqr_real_t *inputs, lqr_real_t *outputs);
void lqr_update(lqr_state_t *state, const lqr_real_t *inputs);
"""

SOURCE = """\
#include "lqr.h"
const lqr_params_t lqr_params = {{K_VALUES}, 0.0, 0.0};
void lqr_init(lqr_state_t *s, const lqr_params_t *p) { s->params = p; }
void lqr_reset(lqr_state_t *s) { (void)s; }
void lqr_output(const lqr_state_t *s, const lqr_real_t *u, lqr_real_t *y) {
  double out = s->params->nbar * s->params->r;
  int i;
  for (i = 0; i < 4; ++i) out -= s->params->k[i] * u[i];
  y[0] = out;
}
void lqr_update(lqr_state_t *s, const lqr_real_t *u) { (void)s; (void)u; }
void lqr_step(lqr_state_t *s, const lqr_real_t *u, lqr_real_t *y) { lqr_output(s, u, y); lqr_update(s, u); }
"""


def lqr_module(folder: Path) -> Path:
    (folder / "lqr.h").write_text(HEADER)
    (folder / "lqr.c").write_text(SOURCE.replace("K_VALUES", ", ".join(repr(k) for k in TUTORIAL_K)))
    manifest = {
        "name": "lqr", "precision": "double", "sample_time": 0.001,
        "inputs": [{"name": s, "width": 1, "unit": ""} for s in STATES],
        "outputs": [{"name": "force", "width": 1, "unit": "N"}],
        "direct_feedthrough": True, "source": "bench/bench_cblock.py", "generator_version": "0",
    }  # fmt: skip
    (folder / "blockbridge.json").write_text(json.dumps(manifest))
    return folder


def closed_loop(controller: Callable[[], bb.Block | bb.NativeBlock]) -> Callable[[int], float]:
    def run(steps: int) -> float:
        sim = bb.Simulation(bb.CartPole(phi0=0.1, substeps=1))
        sim.close_loop(controller())
        start = time.perf_counter()
        result = sim.run((steps - 1) * sim.dt, log=[])
        elapsed = time.perf_counter() - start
        assert result.completed, result.reason  # every loop does all its steps
        return elapsed / steps * 1e9

    return run


def bare(steps: int) -> float:
    return floors.bare_ode_steps(bb.CartPole(phi0=0.1, substeps=1), steps) / steps * 1e9


def main() -> None:
    steps = int(sys.argv[1]) if len(sys.argv) > 1 else 1_000_000
    with tempfile.TemporaryDirectory() as tmp:
        folder = lqr_module(Path(tmp))
        bb.blocks.CBlock(folder)  # compiled once, outside the timing
        loops: dict[str, Callable[[int], float]] = {
            "bare ODE cart-pole step (floor)": bare,
            "plant + C++ StateFeedback": closed_loop(lambda: bb.blocks.StateFeedback(TUTORIAL_K)),
            "plant + CBlock (C module)": closed_loop(lambda: bb.blocks.CBlock(folder)),
        }
        times: dict[str, list[float]] = {name: [] for name in loops}
        for _ in range(5):
            for name, loop in loops.items():
                times[name].append(loop(steps))
    ns = {name: statistics.median(samples) for name, samples in times.items()}
    floor = ns["bare ODE cart-pole step (floor)"]
    print(f"blockbridge SIL benchmark: {steps} steps per run, median of 5")
    for name, value in ns.items():
        print(
            f"  {name:<34} {value:8.0f} ns/step  {value / floor:5.2f}x floor  {value - floor:6.0f} ns above"
        )
    ratio = ns["plant + CBlock (C module)"] / ns["plant + C++ StateFeedback"]
    print(f"  CBlock loop / C++ block loop: {ratio:.3f}x (goal <= 1.1x)")


if __name__ == "__main__":
    main()
