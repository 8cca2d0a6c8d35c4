"""The rotary inverted pendulum (Quanser QUBE-Servo 2): LQR on its linear model, balancing the ODE plant.

The linear model is the workbook's (``rotary_pendulum.linear_model``: A[2][1]
= 149.28, A[3][1] = 261.61, B = [0, 0, 49.73, 49.15] at the defaults); the
plant is the generated URDF on ODE with the DC motor on the arm (voltage in,
clamped to +-10 V). The pendulum starts 0.1 rad from the upright.

    python examples/rotary_pendulum.py        # writes rotary_pendulum.png
"""

from __future__ import annotations

import control
import matplotlib
import numpy as np

import blockbridge as bb
from blockbridge.plants import rotary_pendulum

matplotlib.use("Agg")
import matplotlib.pyplot as plt

STATE = ["theta", "alpha", "theta_dot", "alpha_dot"]


def main() -> None:
    plant = bb.RotaryPendulum(alpha0=0.1)
    sys = rotary_pendulum.linear_model(plant)
    # The workbook's weights: the arm angle 5, the rest 1; R = 1 per V^2.
    k, _, poles = control.lqr(sys, np.diag([5.0, 1.0, 1.0, 1.0]), 1.0)
    k = np.asarray(k).ravel()
    print(f"LQR on the linear model: K = {np.array2string(k, precision=4)} (V = -K x)")
    print(f"closed-loop poles: {np.array2string(np.sort_complex(poles), precision=2)}")

    sim = bb.Simulation(plant, dt=1e-3)
    lqr = sim.add(bb.blocks.StateFeedback(k=k.tolist(), states=STATE, output="voltage", name="lqr"))
    for name in STATE:
        sim.connect(plant.output(name), lqr.input(name))
    sim.connect(lqr.output("voltage"), plant.input("voltage"))
    result = sim.run(3.0, log=["theta", "alpha", "plant.voltage_applied"])

    t, alpha = result.t, result["alpha"]
    print(
        f"ODE plant from alpha = 0.1 rad: |alpha| after 2 s <= {np.abs(alpha[t >= 2.0]).max():.1e} rad, "
        f"peak |V| = {np.abs(result['plant.voltage_applied']).max():.2f} V "
        f"(limit {plant.params['voltage_limit']:g} V), "
        f"{result.stop}"
    )

    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 6), layout="constrained")
    axes[0].plot(t, alpha)
    axes[0].set_ylabel("alpha, rad")
    axes[1].plot(t, result["theta"])
    axes[1].set_ylabel("theta, rad")
    axes[2].plot(t, result["plant.voltage_applied"])
    axes[2].set_ylabel("voltage, V")
    axes[2].set_xlabel("time, s")
    axes[0].set_title("QUBE-Servo 2 on ODE, LQR on the workbook's linear model")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.savefig("rotary_pendulum.png", dpi=100)
    print("plot: rotary_pendulum.png")


if __name__ == "__main__":
    main()
