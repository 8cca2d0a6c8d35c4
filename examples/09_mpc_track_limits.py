"""MPC keeps the rig within its limits where the LQR of the same weights does not.

Two rigs, each run twice on the ODE plant, once with the discrete LQR and once
with ``design.mpc`` of the same Q and R at the same sample rate:

- the cart-pole on its +-0.4 m track with 15 N of force, tapped at the tip with
  0.06 N*s: the LQR (R = 0.1) asks 60 N, is clamped to 15 N, loses the pendulum
  and runs into the end stop; the MPC (|x| <= 0.35 m, soft; |F| <= 15 N) recovers
  with |x| <= 0.30 m;
- the rotary pendulum (QUBE-Servo 2) released 0.2 rad from the upright: the LQR
  swings the arm to 0.61 rad, the MPC keeps |theta| <= 0.5 rad within 10 V.

    python examples/09_mpc_track_limits.py      # writes mpc_track_limits.png
"""

from __future__ import annotations

import matplotlib
import numpy as np

import blockbridge as bb
from blockbridge import design, models

matplotlib.use("Agg")
import matplotlib.pyplot as plt

# the cart-pole rig (case_study.toml) and the tap
TRACK, FORCE, BOUND, TAP = 0.4, 15.0, 0.35, 0.06
CART_Q, CART_R, CART_DT, CART_HORIZON = np.diag([5000.0, 0.0, 100.0, 0.0]), 0.1, 0.02, 50
# the rotary pendulum: the workbook's weights, the motor's 10 V, the arm bounded
ARM_Q, ARM_R, ARM_DT, ARM_HORIZON, ARM_BOUND, VOLTS, ALPHA0 = (
    np.diag([5.0, 1, 1, 1]),
    1.0,
    0.01,
    40,
    0.5,
    10.0,
    0.2,
)


def cart_pole(controller: bb.Block) -> bb.Result:
    plant = bb.CartPole(track_limit=TRACK, force_limit=FORCE, disturbances=[bb.impulse(1.0, TAP, at="tip")])
    sim = bb.Simulation(plant)
    sim.close_loop(controller)
    sim.log(controller.output("force"), "asked")
    return sim.run(5.0)


def rotary(controller: bb.Block) -> bb.Result:
    sim = bb.Simulation(bb.RotaryPendulum(alpha0=ALPHA0), dt=1e-3)
    sim.close_loop(controller)
    sim.log("plant.voltage_applied", "applied")
    return sim.run(3.0)


def main() -> None:
    runs = {}
    lqr = design.dlqr(None, CART_Q, CART_R, dt=CART_DT).block()
    mpc = design.mpc(
        None, CART_Q, CART_R, dt=CART_DT, horizon=CART_HORIZON,
        u_min=-FORCE, u_max=FORCE, x_min={"x": -BOUND}, x_max={"x": BOUND},
    )  # fmt: skip
    runs["cart"] = {"LQR": cart_pole(lqr), "MPC": cart_pole(mpc)}
    print(f"cart-pole, {TAP} N*s at the tip, +-{TRACK} m and {FORCE} N:")
    for label, r in runs["cart"].items():
        print(
            f"  {label}: {r.stop}; peak |x| {np.abs(r['x']).max():.3f} m, peak |phi| "
            f"{np.abs(r['phi']).max():.3f} rad, peak force asked {np.abs(r['asked']).max():.1f} N"
        )
    print(f"  MPC {mpc.stats.describe()}")

    system = models.linearize_plant(bb.RotaryPendulum())
    arm_lqr = design.dlqr(system, ARM_Q, ARM_R, dt=ARM_DT).block()
    arm_mpc = design.mpc(
        system, ARM_Q, ARM_R, dt=ARM_DT, horizon=ARM_HORIZON,
        u_min=-VOLTS, u_max=VOLTS, x_min={"theta": -ARM_BOUND}, x_max={"theta": ARM_BOUND},
    )  # fmt: skip
    runs["arm"] = {"LQR": rotary(arm_lqr), "MPC": rotary(arm_mpc)}
    print(f"rotary pendulum from alpha = {ALPHA0} rad, |theta| <= {ARM_BOUND} rad for the MPC:")
    for label, r in runs["arm"].items():
        print(
            f"  {label}: {r.stop}; peak |theta| {np.abs(r['theta']).max():.3f} rad, peak |V| "
            f"{np.abs(r['applied']).max():.2f} V, final |alpha| {abs(r['alpha'][-1]):.1e} rad"
        )
    print(f"  MPC {arm_mpc.stats.describe()}")
    plot(runs)
    print("plot: mpc_track_limits.png")


def plot(runs: dict[str, dict[str, bb.Result]]) -> None:
    fig, axes = plt.subplots(3, 2, sharex="col", figsize=(11, 7.5), layout="constrained")
    style = {"LQR": {"color": "tab:red"}, "MPC": {"color": "tab:blue"}}
    cart = [
        ("x", "cart x, m", TRACK, BOUND),
        ("phi", "phi, rad", None, None),
        ("asked", "force asked, N", FORCE, None),
    ]
    arm = [
        ("theta", "arm theta, rad", None, ARM_BOUND),
        ("alpha", "pendulum alpha, rad", None, None),
        ("applied", "voltage applied, V", VOLTS, None),
    ]
    for col, (rig, rows) in enumerate((("cart", cart), ("arm", arm))):
        for row, (signal, label, limit, bound) in enumerate(rows):
            ax = axes[row, col]
            for name, r in runs[rig].items():
                end = f" ({r.stop})" if r.stop != "completed" else ""
                ax.plot(r.t, r[signal], label=f"{name}{end}", **style[name])
            if limit is not None:
                for sign in (-1, 1):
                    ax.axhline(sign * limit, color="k", lw=1.2, label="rig limit" if sign > 0 else None)
            if bound is not None:
                for sign in (-1, 1):
                    ax.axhline(
                        sign * bound, color="tab:blue", ls="--", lw=1, label="MPC bound" if sign > 0 else None
                    )
            ax.set_ylabel(label)
            ax.grid(True, alpha=0.3)
        axes[0, col].legend(loc="lower right", fontsize="small")
        axes[-1, col].set_xlabel("time, s")
    axes[0, 0].set_title(
        f"cart-pole, {TAP} N*s at the tip (same Q, R = {CART_R:g}; {1 / CART_DT:g} Hz)", fontsize="medium"
    )
    axes[0, 1].set_title(
        f"rotary pendulum from alpha = {ALPHA0} rad (same Q, R; {1 / ARM_DT:g} Hz)", fontsize="medium"
    )
    fig.savefig("mpc_track_limits.png", dpi=100)
    plt.close(fig)


if __name__ == "__main__":
    main()
