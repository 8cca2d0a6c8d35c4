"""The case study's figures (the seed paper's Figs. 6 and 7) and a side-view animation."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; no display needed
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import FuncAnimation, PillowWriter

from .result import Result


def case_study_plots(
    result: Result, out: Path, *, lpf_hz: float = 0.0, track_limit: float | None = None
) -> list[Path]:
    """angle.png (Fig. 6), actuator.png (Fig. 7) and cart.png (with the track's ends at
    +-track_limit, when given) in `out`."""
    t = result.t
    paths = []

    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(t, np.degrees(result["phi"]), label="pendulum angle (sensor)")
    # a cascade's angle reference comes from its position loop (logged as phi_ref); else it is 0
    desired = result["phi_ref"] if "phi_ref" in result else np.zeros_like(t)
    ax.plot(t, np.degrees(desired), "--", label="desired angle")
    ax.set(xlabel="t [s]", ylabel="phi [deg]", title="Pendulum (sensor value) and desired (input) angle")
    paths.append(_save(fig, ax, out / "angle.png"))

    fig, ax = plt.subplots(figsize=(8, 3.5))
    if "controller_force" in result:
        ax.plot(t, result["controller_force"], alpha=0.6, label="controller output (before the filter)")
    label = f"applied force (after the {lpf_hz:g} Hz low-pass)" if lpf_hz > 0 else "applied force"
    ax.plot(t, result["force"], label=label)
    ax.set(xlabel="t [s]", ylabel="force [N]", title="Actuator outputs")
    paths.append(_save(fig, ax, out / "actuator.png"))

    fig, ax = plt.subplots(figsize=(8, 3.5))
    ax.plot(t, result["x"], label="cart position")
    if track_limit is not None:
        for end in (-track_limit, track_limit):
            ax.axhline(
                end,
                color="tab:red",
                ls="--",
                lw=1,
                label=f"track ends (±{track_limit:g} m)" if end > 0 else None,
            )
    ax.set(xlabel="t [s]", ylabel="x [m]", title="Cart position")
    paths.append(_save(fig, ax, out / "cart.png"))
    return paths


def animate(result: Result, path: Path, pendulum_length: float, *, fps: int = 15) -> Path:
    """A side view of cart and pendulum over the run, as a GIF (pillow; no ffmpeg).

    The view follows the cart; the marks on the track, every 0.25 m, show it moving.
    """
    t, x, phi = result.t, result["x"], result["phi"]
    frames = np.searchsorted(t, np.arange(0.0, t[-1] + 1e-12, 1.0 / fps))
    rod = 2.0 * pendulum_length  # the pendulum's centre of mass is at l; its tip at 2 l
    half_width = 2.0 * rod
    fig, ax = plt.subplots(figsize=(6, 3))
    ax.set_aspect("equal")
    ax.set(ylim=(-0.6 * rod, 1.3 * rod), xlabel="x [m]")
    marks = np.arange(np.floor(x.min()) - 2 * half_width, np.ceil(x.max()) + 2 * half_width, 0.25)
    ax.plot(marks, np.full_like(marks, -0.08 * rod), "|", color="0.5", ms=8)
    ax.axhline(-0.08 * rod, color="0.6", lw=1)
    (cart,) = ax.plot([], [], "s", ms=16, color="tab:blue")
    (pole,) = ax.plot([], [], "-", lw=3, color="tab:red")
    label = ax.text(0.02, 0.9, "", transform=ax.transAxes)
    fig.tight_layout()

    def draw(i: int) -> None:
        k = frames[i]
        tip = (x[k] - rod * math.sin(phi[k]), rod * math.cos(phi[k]))  # phi > 0 leans towards -x
        ax.set_xlim(x[k] - half_width, x[k] + half_width)
        cart.set_data([x[k]], [0.0])
        pole.set_data([x[k], tip[0]], [0.0, tip[1]])
        label.set_text(f"t = {t[k]:.2f} s   phi = {math.degrees(phi[k]):+6.1f} deg")

    animation = FuncAnimation(fig, draw, frames=len(frames), blit=False)
    animation.save(path, writer=PillowWriter(fps=fps))
    plt.close(fig)
    return path


def _save(fig: plt.Figure, ax: plt.Axes, path: Path) -> Path:
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
