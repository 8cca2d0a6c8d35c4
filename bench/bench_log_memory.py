"""Peak memory of a long logged run: 1e4 s at 1 ms (1e7 steps), 5 signals.

Each case runs in a fresh interpreter and reports its peak resident set
(``ru_maxrss``) next to the size of the logged data (rows x 6 float64: t and
five signals), so the ratio is what logging costs beyond the data itself.

    python bench/bench_log_memory.py [--duration 10000]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

CHILD = r"""
import json, resource, sys, time
import blockbridge as bb

duration, mode, path = float(sys.argv[1]), sys.argv[2], sys.argv[3]
plant = bb.CartPole(phi0=0.1)
sim = bb.Simulation(plant)
sim.close_loop(bb.blocks.PID(kp=100.0, ki=20.0, kd=20.0))
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
start = time.perf_counter()
kwargs = {"log_every": 10} if mode == "log_every=10" else {"stream_to": path} if mode == "stream" else {}
result = sim.run(duration, **kwargs)
wall = time.perf_counter() - start
run_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
phi = result["phi"]
peak_phi = max(float(phi.max()), -float(phi.min()))  # reads every row, makes no temporary
print(json.dumps({"rows": len(result.t), "baseline_kb": before, "run_kb": run_kb,
    "read_kb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, "wall_s": wall, "peak_phi": peak_phi}))
"""


def measure(duration: float, mode: str, path: Path) -> dict[str, float] | None:
    proc = subprocess.run(
        [sys.executable, "-c", CHILD, str(duration), mode, str(path)], capture_output=True, text=True
    )
    if proc.returncode != 0:
        print(f"  {mode}: failed: {proc.stderr.strip().splitlines()[-1]}")
        return None
    return json.loads(proc.stdout.strip().splitlines()[-1])  # type: ignore[no-any-return]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=1e4, help="simulated seconds (default 1e4)")
    args = parser.parse_args()
    steps = round(args.duration / 1e-3) + 1
    data_mb = steps * 6 * 8 / 1e6
    print(f"{args.duration:g} s at 1 ms = {steps} steps; full log = {data_mb:.0f} MB (6 float64 columns)")
    print("| how the run logs | rows | peak RSS: run | over the interpreter / full log | after reading phi |")
    print("|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for mode in ("in memory", "log_every=10", "stream"):
            r = measure(args.duration, mode, Path(tmp) / "log.npy")
            if r is None:
                continue
            run_mb, read_mb = r["run_kb"] * 1.024e-3, r["read_kb"] * 1.024e-3
            extra = (r["run_kb"] - r["baseline_kb"]) * 1.024e-3
            print(
                f"| {mode} | {r['rows']:.0f} | {run_mb:.0f} MB | {extra:.0f} MB = {extra / data_mb:.2f}x "
                f"| {read_mb:.0f} MB |"
            )


if __name__ == "__main__":
    main()
