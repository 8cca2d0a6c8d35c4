"""6. the same controller on the linear model, the nonlinear model and the ODE plant.

A PID with a low-pass on the actuator, knocked by a pendulum-tip impulse; the
runs agree for a small kick, and the linear model departs as the kick grows.
Writes compare.png.

    python examples/06_compare.py
"""

from __future__ import annotations

import matplotlib

import blockbridge as bb
from blockbridge.comparison import compare

matplotlib.use("Agg")


def main() -> None:
    for kick in (0.1, 0.3, 0.6):
        result = compare(
            lambda: bb.blocks.PID(kp=100.0, ki=20.0, kd=20.0),
            disturbances=[bb.impulse(1.0, kick)],
            duration=5.0,
            lpf_hz=20.0,
            substeps=10,
        )
        peak = abs(result["ode"]["phi"]).max()
        diffs = ", ".join(f"{a} vs {b}: {d:.2e}" for (a, b), d in result.differences("phi").items())
        print(f"tip impulse {kick} N*s (peak |phi| {peak:.3f} rad): max |delta phi| {diffs}")
    result.plot().savefig("compare.png", dpi=100)
    print("wrote compare.png")


if __name__ == "__main__":
    main()
