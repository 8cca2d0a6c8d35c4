"""A double inverted pendulum on a cart from a URDF alone: linearize the ODE plant, design an LQR, balance it.

No code describes this mechanism: python/blockbridge/plants/double_pendulum_cart.urdf
(a cart on a slider, two uniform poles on hinges, the slider actuated through
its <transmission>) is all there is. The linear model is the plant's own,
by finite differences of its steps.

    python examples/double_pendulum.py        # writes double_pendulum.png
"""

from __future__ import annotations

import control
import matplotlib
import numpy as np

import blockbridge as bb
from blockbridge import models, plants

matplotlib.use("Agg")
import matplotlib.pyplot as plt

URDF = plants.urdf_path("double_pendulum_cart")


def main() -> None:
    plant = bb.UrdfPlant(URDF, dt=1e-3, substeps=4, q0={"hinge1": 0.05, "hinge2": -0.05})
    states = list(plant.state_names)  # slider.q, hinge1.q, hinge2.q, then their rates
    sys = models.linearize_plant(plant, x0=[0.0] * len(states), u0=[0.0])
    print(f"open-loop poles: {np.array2string(np.sort(np.linalg.eigvals(sys.A).real), precision=2)} rad/s")
    k, _, _ = control.lqr(sys.A, sys.B, np.diag([10.0, 100.0, 100.0, 1.0, 1.0, 1.0]), 1.0)
    k = np.asarray(k).ravel()
    print(f"LQR: K = {np.array2string(k, precision=3)}")

    sim = bb.Simulation(plant, dt=1e-3)
    lqr = sim.add(bb.blocks.StateFeedback(k=k.tolist(), states=states, output="force", name="lqr"))
    for name in states:
        sim.connect(plant.output(name), lqr.input(name))
    sim.connect(lqr.output("force"), plant.input("slider.effort"))
    result = sim.run(5.0, log=[plant.output(n) for n in states[:3]] + [lqr.output("force")])

    t = result.t
    late = t >= 4.0
    print(
        f"from hinge1 = 0.05, hinge2 = -0.05 rad: after 4 s |hinge1| <= "
        f"{np.abs(result['plant.hinge1.q'][late]).max():.1e}, |hinge2| <= "
        f"{np.abs(result['plant.hinge2.q'][late]).max():.1e} rad; peak |force| = "
        f"{np.abs(result['lqr.force']).max():.2f} N; {result.stop}"
    )

    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(8.5, 6), layout="constrained")
    axes[0].plot(t, result["plant.hinge1.q"], label="hinge1 (lower pole)")
    axes[0].plot(t, result["plant.hinge2.q"], label="hinge2 (upper, relative)")
    axes[0].set_ylabel("angle, rad")
    axes[0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0))
    axes[1].plot(t, result["plant.slider.q"])
    axes[1].set_ylabel("cart, m")
    axes[2].plot(t, result["lqr.force"])
    axes[2].set_ylabel("force, N")
    axes[2].set_xlabel("time, s")
    axes[0].set_title("Double inverted pendulum on a cart (URDF on ODE), LQR")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    fig.savefig("double_pendulum.png", dpi=100)
    print("plot: double_pendulum.png")


if __name__ == "__main__":
    main()
