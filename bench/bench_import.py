"""How long ``import blockbridge`` takes, against ``import numpy`` (its floor) in the same run.

Each import runs in a fresh interpreter (``python -X importtime -c "import X"``); the time is
the top-level module's cumulative import time that -X importtime reports, so interpreter
start-up is left out. Median of RUNS runs each, interleaved; the ratio is blockbridge's median
over numpy's (blockbridge needs numpy, so 1.0 is the least it can be). Also the same for
``import blockbridge; blockbridge.design`` (python-control on first use), for scale.

    python bench/bench_import.py [RUNS]
"""

from __future__ import annotations

import re
import statistics
import subprocess
import sys

RUNS = int(sys.argv[1]) if len(sys.argv) > 1 else 7
CASES = {
    "import numpy (floor)": ("import numpy", "numpy"),
    "import blockbridge": ("import blockbridge", "blockbridge"),
    "import blockbridge; blockbridge.design": ("import blockbridge; blockbridge.design", None),
}


def import_us(code: str, top: str | None) -> float:
    """Microseconds: `top`'s cumulative import time, or (None) the sum over top-level imports."""
    err = subprocess.run(
        [sys.executable, "-X", "importtime", "-c", code], capture_output=True, text=True, check=True
    ).stderr
    total = 0.0
    for line in err.splitlines():
        match = re.match(r"import time:\s+\d+ \|\s+(\d+) \|( *)(\S+)", line)
        if match is None:
            continue
        cumulative, indent, name = int(match[1]), len(match[2]), match[3]
        if top is not None and name == top and indent == 1:
            return float(cumulative)
        if top is None and indent == 1:
            total += cumulative
    if top is not None:
        raise RuntimeError(f"-X importtime reported no top-level import of {top}")
    return total


def main() -> None:
    times: dict[str, list[float]] = {name: [] for name in CASES}
    for _ in range(RUNS):
        for name, (code, top) in CASES.items():
            times[name].append(import_us(code, top))
    floor = statistics.median(times["import numpy (floor)"])
    print(f"{RUNS} fresh processes each, median; ratio to import numpy")
    print(f"{'import':42s} {'ms':>8s} {'ratio':>7s}")
    for name, values in times.items():
        median = statistics.median(values)
        print(f"{name:42s} {median / 1000:8.1f} {median / floor:7.2f}")


if __name__ == "__main__":
    main()
