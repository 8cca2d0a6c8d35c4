"""The figures: the case study's (the seed paper's Figs. 6 and 7, and the cart),
a result's signals, a comparison of plants, and a side-view animation.

Figures are ``matplotlib.figure.Figure`` objects, not pyplot's: writing files
needs no display and leaves the caller's backend (a notebook's) alone. Every
axis has its unit; legends sit outside the axes, so they hide no data.
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from PIL import Image

from . import figure_options, units
from ._core import Disturbance, Sensor
from .comparison import PLANT_LABELS, Comparison
from .disturbances import describe
from .result import Result

DPI = figure_options.DPI  # the figures' resolution by default (--dpi changes it)
TIME_LABEL = units.TIME_LABEL
# The zoom panels of actuator.png: from just before a disturbance to when the
# low-pass has long caught up with the controller (its time constant at 20 Hz is 8 ms).
ZOOM_BEFORE_S = 0.02
ZOOM_AFTER_S = 0.15
# At most this many zoom panels (the first disturbances'): past a few they are too narrow to
# read, and each costs a panel's drawing (a run with 100 disturbances took minutes to plot).
ZOOM_PANELS_MAX = 4
LEGEND_TIMES_MAX = 6  # the times a legend entry lists of one kind of disturbance; the rest are counted
LEGEND_KINDS_MAX = 3  # kinds of disturbance a legend entry describes; the rest are counted
LEGEND_WIDTH = 44  # characters per line of a legend entry: the legend stays narrower than the axes
GIF_MAX_FPS = 50  # GIF delays are whole centiseconds; viewers slow down delays under 2 cs


def case_study_figures(
    result: Result,
    *,
    lpf_hz: float = 0.0,
    disturbances: Sequence[Disturbance] = (),
    track_limit: float | None = None,
    degrees: bool = False,
) -> dict[str, Figure]:
    """The case study's figures by file name: angle.png (Fig. 6), actuator.png (Fig. 7) and
    cart.png (``blockbridge.outputs`` writes them in the format asked; degrees: the angle in deg)."""
    return {
        "angle.png": angle_figure(result, disturbances, degrees=degrees),
        "actuator.png": actuator_figure(result, lpf_hz=lpf_hz, disturbances=disturbances),
        "cart.png": cart_figure(result, track_limit=track_limit, disturbances=disturbances),
    }


def angle_figure(
    result: Result, disturbances: Sequence[Disturbance] = (), *, degrees: bool = False
) -> Figure:
    """The pendulum angle as measured, and the desired angle (the seed paper's Fig. 6), in rad
    (degrees: in deg)."""
    fig = Figure(figsize=(10, 3.8), layout="constrained")
    ax = fig.add_subplot()
    phi, unit = units.shown(result["phi"], units.unit_of("phi"), degrees=degrees)
    ax.plot(result.t, phi, label="pendulum angle (sensor)")
    if "phi_ref" in result:  # a cascade's angle reference comes from its position loop
        reference, _ = units.shown(result["phi_ref"], units.unit_of("phi_ref"), degrees=degrees)
        ax.plot(result.t, reference, ls="--", color="tab:orange", label="desired angle")
    else:
        ax.axhline(0.0, ls="--", color="tab:orange", label="desired angle")
    _mark_disturbances(ax, _struck(disturbances, result.t))
    ax.set(
        xlabel=TIME_LABEL,
        ylabel=units.label("phi", unit),
        title="Pendulum (sensor value) and desired (input) angle",
    )
    _finish(ax)
    return fig


def actuator_figure(
    result: Result, *, lpf_hz: float = 0.0, disturbances: Sequence[Disturbance] = ()
) -> Figure:
    """The force before and after the low-pass (the seed paper's Fig. 7), and a zoom on each of
    the first ZOOM_PANELS_MAX disturbances (the title says when there are more).

    Over the whole run the filter's lag is a fraction of a line's width; the
    zoom panels below show it where the controller moves fastest.
    """
    t = result.t
    hits = _struck(disturbances, t)
    zoomed = sorted(hits, key=lambda d: d.time)[:ZOOM_PANELS_MAX]
    windows = [(d.time - ZOOM_BEFORE_S, d.time + ZOOM_AFTER_S) for d in zoomed] or [(0.0, ZOOM_AFTER_S)]
    # Wrapped to its panel's width (about 90 characters across the figure), so titles never overlap.
    width = max(20, 90 // max(1, len(zoomed)))
    titles = [textwrap.fill(f"zoom: {describe(d)}", width) for d in zoomed] or ["zoom: the start"]
    fig = Figure(figsize=(10, 6.5), layout="constrained")
    grid = fig.add_gridspec(2, len(windows), height_ratios=(1.2, 1.0))
    top = fig.add_subplot(grid[0, :])
    zooms = [fig.add_subplot(grid[1, i]) for i in range(len(windows))]
    after = f"applied force (after the {lpf_hz:g} Hz low-pass)" if lpf_hz > 0 else "applied force"
    spans = [slice(None)] + [_span(t, lo, hi) for lo, hi in windows]
    axes_and_spans = zip((top, *zooms), spans, strict=True)
    for ax, span in axes_and_spans:  # a zoom panel draws its window's samples only
        if "controller_force" in result:
            ax.plot(
                t[span],
                result["controller_force"][span],
                lw=1.0,
                color="tab:blue",
                alpha=0.7,
                label="controller output (before the filter)",
            )
        ax.plot(t[span], result["force"][span], lw=1.6, color="tab:red", label=after)
    for i, (lo, hi) in enumerate(windows):
        top.axvspan(lo, hi, color="0.85", zorder=0, label="zoomed below" if i == 0 else None)
    _mark_disturbances(top, hits)
    title = "Actuator outputs"
    if len(hits) > len(zoomed):
        title += f" (zoomed below: the first {len(zoomed)} of {len(hits)} disturbances)"
    top.set(xlabel=TIME_LABEL, ylabel=units.label("force"), title=title)
    _finish(top)
    for ax, (lo, hi), title in zip(zooms, windows, titles, strict=True):
        _zoom(ax, lo, hi)
        _mark_disturbances(ax, [d for d in hits if lo <= d.time <= hi], label=False)
        ax.set(xlabel=TIME_LABEL, ylabel=units.label("force"))
        ax.set_title(title, fontsize="medium")
        ax.grid(True, alpha=0.3)
    return fig


def cart_figure(
    result: Result, *, track_limit: float | None = None, disturbances: Sequence[Disturbance] = ()
) -> Figure:
    """The cart position, with the track's limits (dashed, when it has any)."""
    fig = Figure(figsize=(10, 3.8), layout="constrained")
    ax = fig.add_subplot()
    ax.plot(result.t, result["x"], label="cart position")
    if track_limit is not None and math.isfinite(track_limit):
        for sign in (1.0, -1.0):
            ax.axhline(
                sign * track_limit,
                ls="--",
                color="tab:red",
                label=f"track limit ±{track_limit:g} m" if sign > 0 else None,
            )
    _mark_disturbances(ax, _struck(disturbances, result.t))
    ax.set(xlabel=TIME_LABEL, ylabel=units.label("x"), title="Cart position")
    _finish(ax)
    return fig


def draw_signals(
    fig: Figure,
    result: Result,
    signals: Sequence[str] | None = None,
    *,
    degrees: bool = False,
    unit_table: Mapping[str, str] | None = None,
) -> Figure:
    """`signals` (default: all) against time on `fig`, one axis per unit.

    Signals with the same unit share an axis; a signal of unknown unit gets
    an axis of its own (two unknowns need not be comparable). degrees: angles
    in deg, not rad. unit_table: the plant's own signals' units (``units.urdf_units``).
    """
    names = list(result.names if signals is None else signals)
    if not names:
        raise ValueError("plot: no signals to plot (the result logged none)")
    groups = unit_groups(names, unit_table)
    axes = fig.subplots(len(groups), 1, sharex=True, squeeze=False)[:, 0]
    for ax, members in zip(axes, groups, strict=True):
        unit = units.unit_of(members[0], unit_table)
        for name in members:
            values, unit = units.shown(result[name], units.unit_of(name, unit_table), degrees=degrees)
            columns = [values] if values.ndim == 1 else list(values.T)
            for i, column in enumerate(columns):
                ax.plot(result.t, column, label=name if values.ndim == 1 else f"{name}[{i}]")
        ax.set_ylabel(units.label(", ".join(members), unit))
        _finish(ax, with_legend=len(ax.lines) > 1)  # one line: the y label names it
    axes[-1].set_xlabel(TIME_LABEL)
    span = f"{len(result.t)} steps to t = {result.t[-1]:g} s" if len(result.t) else "no steps"
    stop = result.stop + (f": {result.reason}" if result.reason else "")
    fig.suptitle(f"{span}, {stop}", fontsize="medium")
    return fig


def plot_result(result: Result, signals: Sequence[str] | None = None, *, degrees: bool = False) -> Figure:
    """`signals` (default: every logged one) of `result` against time, one axis per unit, on a new
    pyplot figure (a notebook shows it; ``fig.savefig(path)`` writes it). ``result.plot()`` is this.
    degrees: angles in deg (default rad, SI)."""
    import matplotlib.pyplot as plt

    count = len(unit_groups(result.names if signals is None else signals))
    fig = plt.figure(figsize=(9, 1.2 + 2.0 * max(count, 1)), layout="constrained")
    return draw_signals(fig, result, signals, degrees=degrees)


def plot_comparison(
    comparison: Comparison, signals: Sequence[str] | None = None, *, degrees: bool = False
) -> Figure:
    """Each signal (default ``comparison.default_signals()``) on every plant, overlaid, with the
    disturbances and sensor noise, on a new pyplot figure. ``comparison.plot()`` is this.
    degrees: angles in deg (default rad, SI)."""
    import matplotlib.pyplot as plt

    signals = comparison.default_signals() if signals is None else signals
    fig = plt.figure(figsize=(11, 1.4 + 2.4 * len(signals)), layout="constrained")
    return draw_comparison(fig, comparison, signals, degrees=degrees)


def unit_groups(names: Sequence[str], unit_table: Mapping[str, str] | None = None) -> list[list[str]]:
    """`names` grouped by unit, in order of first appearance; each unknown-unit name alone."""
    groups: dict[str, list[str]] = {}
    for name in names:
        groups.setdefault(units.unit_of(name, unit_table) or f"?{name}", []).append(name)
    return list(groups.values())


def draw_comparison(
    fig: Figure,
    comparison: Comparison,
    signals: Sequence[str],
    *,
    degrees: bool = False,
    unit_table: Mapping[str, str] | None = None,
) -> Figure:
    """Each signal on every plant, overlaid, on `fig`; the legend says which run failed or stopped.
    degrees: angles in deg (default rad, SI); unit_table: the plant's own units
    (``units.urdf_units``), looked up before the units table's."""
    styles = {"linear": ":", "nonlinear": "--", "ode": "-"}
    # The solid ODE line goes underneath, so the dashed models stay visible where the runs agree.
    layers = {"ode": 2.0, "nonlinear": 2.1, "linear": 2.2}
    axes = fig.subplots(len(signals), 1, sharex=True, squeeze=False)[:, 0]
    stopped = comparison.stopped
    times = [r.t for r in comparison.results.values() if len(r.t)]
    span = [min(t[0] for t in times), max(t[-1] for t in times)] if times else []  # the longest run's
    for row, (ax, signal) in enumerate(zip(axes, signals, strict=True)):
        kept = []  # what the y range is fitted to: the runs that completed, when any did
        for name, result in comparison.results.items():
            label = PLANT_LABELS.get(name, name)
            error = comparison.errors.get(name)
            when = f" at t = {result.t[-1]:.3g} s" if len(result.t) else " before the first step"
            if error is not None:
                label += f" (failed{when}: {type(error).__name__})"
            elif not result.completed:
                label += f" (stopped{when})"
            style = styles.get(name, "-")
            values, _ = units.shown(result[signal], units.unit_of(signal, unit_table), degrees=degrees)
            (line,) = ax.plot(result.t, values, style, lw=1.4, zorder=layers.get(name, 2.0), label=label)
            if error is None:
                kept.append(values)
                if name in stopped and len(result.t):
                    # where the run stopped, at its last value; the legend says why
                    ax.plot(
                        result.t[-1:],
                        np.asarray(values).reshape(len(result.t), -1)[-1:, 0],
                        "X",
                        color=line.get_color(),
                        ms=8,
                        zorder=3.0,
                        label=f"stopped: {stopped[name].reason}",
                    )
            elif len(result.t):
                # Where it failed, whatever the y range: a diverging run leaves the axes.
                ax.axvline(result.t[-1], color=line.get_color(), ls="-.", lw=1.0)
        if comparison.errors and kept:
            _fit_ylim(ax, np.concatenate(kept))
        _mark_disturbances(ax, _struck(comparison.disturbances, span), label=row == 0)
        shown = units.shown_unit(units.unit_of(signal, unit_table), degrees=degrees)
        ax.set_ylabel(units.label(signal, shown))
        ax.grid(True, alpha=0.3)
    legend(axes[0])
    axes[-1].set_xlabel(TIME_LABEL)
    disturbed = "; ".join(describe(d) for d in comparison.disturbances) or "none"
    runs = [f"the {PLANT_LABELS[name]}" if name in PLANT_LABELS else name for name in comparison.results]
    on = ", ".join(runs[:-1]) + f" and {runs[-1]}" if len(runs) > 1 else "".join(runs)
    fig.suptitle(
        f"One controller on {on}\n"
        f"disturbances: {disturbed}   sensor noise: {sensor_noise(comparison.sensors)}",
        fontsize="medium",
    )
    return fig


def sensor_noise(sensors: Mapping[str, Sensor]) -> str:
    """The sensors' noise and quantization in words, with units ("none" for exact sensors)."""
    parts = []
    for name, sensor in sensors.items():
        unit = units.unit_of(name)
        unit = f" {unit}" if unit else ""
        if sensor.noise_std > 0:
            parts.append(f"{name} noise std {sensor.noise_std:g}{unit}")
        if sensor.quantum > 0:
            parts.append(f"{name} quantum {sensor.quantum:g}{unit}")
    return ", ".join(parts) or "none"


def animate(result: Result, path: Path, pendulum_length: float, *, fps: int = 15) -> Path:
    """A side view of cart and pendulum over the run, as a GIF that plays at the real speed.

    The view follows the cart; the marks on the track, every 0.25 m, show it
    moving. Frame ``i`` shows the run at ``i / fps`` s and starts at that time
    when played: GIF delays are whole centiseconds, so they alternate (70, 60,
    70 ms at 15 fps) rather than all rounding the same way.
    """
    if not 0 < fps <= GIF_MAX_FPS:
        raise ValueError(f"animate: fps = {fps}; expected 1 .. {GIF_MAX_FPS} (GIF delays are centiseconds)")
    t, x, phi = result.t, result["x"], result["phi"]
    if not len(t):
        raise ValueError("animate: the result has no steps to show")
    frames = np.minimum(np.searchsorted(t, np.arange(0.0, t[-1] + 1e-12, 1.0 / fps)), len(t) - 1)
    rod = 2.0 * pendulum_length  # the pendulum's centre of mass is at l; its tip at 2 l
    half_width = 2.0 * rod
    fig = Figure(figsize=(6, 3), layout="constrained")
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.set_aspect("equal")
    ax.set(ylim=(-0.6 * rod, 1.3 * rod), xlabel=units.label("x"), ylabel=units.label("height", "m"))
    marks = np.arange(np.floor(x.min()) - 2 * half_width, np.ceil(x.max()) + 2 * half_width, 0.25)
    ax.plot(marks, np.full_like(marks, -0.08 * rod), "|", color="0.5", ms=8)
    ax.axhline(-0.08 * rod, color="0.6", lw=1)
    (cart,) = ax.plot([], [], "s", ms=16, color="tab:blue")
    (pole,) = ax.plot([], [], "-", lw=3, color="tab:red")
    label = ax.text(0.02, 0.9, "", transform=ax.transAxes)
    ax.set_xlim(x[0] - half_width, x[0] + half_width)  # the span every frame has
    canvas.draw()  # lays the axes out once (room for the labels); every frame keeps that layout
    fig.set_layout_engine("none")
    images = []
    for k in frames:
        tip = (x[k] - rod * math.sin(phi[k]), rod * math.cos(phi[k]))  # phi > 0 leans towards -x
        ax.set_xlim(x[k] - half_width, x[k] + half_width)
        cart.set_data([x[k]], [0.0])
        pole.set_data([x[k], tip[0]], [0.0, tip[1]])
        label.set_text(f"t = {t[k]:.2f} s   phi = {phi[k]:+6.3f} rad")
        canvas.draw()
        images.append(Image.fromarray(np.asarray(canvas.buffer_rgba())[..., :3]).quantize(colors=64))
    images[0].save(
        path, save_all=True, append_images=images[1:], duration=gif_delays_ms(len(images), fps), loop=0
    )
    return path


def gif_delays_ms(frames: int, fps: float) -> list[int]:
    """Per-frame GIF delays (ms, whole centiseconds) whose running sum stays within 5 ms of i / fps."""
    ends = np.round(np.arange(1, frames + 1) * 100.0 / fps).astype(int)
    return [int(v) * 10 for v in np.diff(ends, prepend=0)]


def _struck(disturbances: Sequence[Disturbance], t: np.ndarray | Sequence[float]) -> list[Disturbance]:
    """The disturbances within the run's time `t` (a run that stopped early met none of the later
    ones; marking them would stretch the time axis past the run)."""
    return [d for d in disturbances if len(t) and t[0] <= d.time <= t[-1]]


def _mark_disturbances(ax: Axes, disturbances: Sequence[Disturbance], *, label: bool = True) -> None:
    """A dotted line at each disturbance, and one legend entry for them all (one kind of marker):
    ``disturbance_label`` says which they were."""
    ordered = sorted(disturbances, key=lambda d: d.time)
    text = disturbance_label(ordered) if label and ordered else None
    for i, d in enumerate(ordered):
        ax.axvline(d.time, color="0.3", ls=":", lw=1.3, label=text if i == 0 else None)


def disturbance_label(disturbances: Sequence[Disturbance]) -> str:
    """The legend entry of a figure's disturbance markers: each kind (its size and where) with
    the times it struck, "1 N·s impulse at the tip, t = 2, 6 s"; past LEGEND_TIMES_MAX times
    the first ones and a count, past LEGEND_KINDS_MAX kinds a count; wrapped to LEGEND_WIDTH."""
    kinds: dict[str, list[float]] = {}
    for d in sorted(disturbances, key=lambda d: d.time):
        what, _, _ = describe(d).rpartition(", t = ")  # describe ends with the time
        kinds.setdefault(what, []).append(d.time)
    lines = []
    for what, times in list(kinds.items())[:LEGEND_KINDS_MAX]:
        shown = ", ".join(f"{t:g}" for t in times[:LEGEND_TIMES_MAX]) + " s"
        if len(times) > LEGEND_TIMES_MAX:
            shown += f" and {len(times) - LEGEND_TIMES_MAX} more to {times[-1]:g} s"
        lines.append(textwrap.fill(f"{what}, t = {shown}", LEGEND_WIDTH))
    if len(kinds) > LEGEND_KINDS_MAX:
        rest = sum(len(t) for t in list(kinds.values())[LEGEND_KINDS_MAX:])
        lines.append(f"and {rest} more disturbances")
    return "\n".join(lines)


def _span(t: np.ndarray, lo: float, hi: float) -> slice:
    """The samples of `t` (sorted) within [lo, hi], and one either side so lines reach the edges."""
    first = max(int(np.searchsorted(t, lo, side="left")) - 1, 0)
    return slice(first, int(np.searchsorted(t, hi, side="right")) + 1)


def _zoom(ax: Axes, lo: float, hi: float) -> None:
    """Limits to [lo, hi] s, the y range fitted to what is visible there."""
    ax.set_xlim(lo, hi)
    visible = [np.zeros(0)]
    for line in ax.get_lines():
        xs, ys = (np.asarray(v, dtype=float) for v in line.get_data())
        visible.append(ys[(xs >= lo) & (xs <= hi)])
    _fit_ylim(ax, np.concatenate(visible))


def _fit_ylim(ax: Axes, values: np.ndarray) -> None:
    values = values[np.isfinite(values)]
    if values.size:
        bottom, top = float(values.min()), float(values.max())
        pad = 0.08 * (top - bottom) or 0.5
        ax.set_ylim(bottom - pad, top + pad)


def legend(ax: Axes) -> None:
    """The axes' legend, outside them to the right (drawn inside, it would hide data somewhere),
    with one entry per label: repeated markers (a stop on every panel) are one kind, one entry."""
    handles, labels = ax.get_legend_handles_labels()
    unique = dict(zip(labels, handles, strict=True))  # the first of each label
    ax.legend(
        unique.values(),
        unique.keys(),
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        borderaxespad=0.0,
        fontsize="small",
    )


def _finish(ax: Axes, *, with_legend: bool = True) -> None:
    ax.grid(True, alpha=0.3)
    if with_legend:
        legend(ax)
