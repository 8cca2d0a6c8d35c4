"""The figures as a reader sees them (issue 10.8): rendered to pixels, labelled with
units, legends clear of the data, the low-pass visible, the track limits drawn,
and the animation playing at the real speed."""

from __future__ import annotations

import io
import math
from pathlib import Path

import matplotlib
import matplotlib.image
import matplotlib.pyplot as plt
import numpy as np
import pytest
from figure_checks import assert_axes_have_units, assert_no_repeated_legend_entries
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from PIL import Image, ImageSequence

import blockbridge as bb
from blockbridge import case_study, config, outputs, plots

matplotlib.use("Agg")

DT = 1e-3
HITS = [bb.impulse(1.0, 1.0), bb.impulse(3.0, 1.0)]
LPF_HZ = 20.0
TAB_RED = np.array([0xD6, 0x27, 0x28]) / 255.0


def kicked(duration: float = 4.0) -> bb.Result:
    """A made-up case-study log: a ringing controller output after each hit, through a 20 Hz low-pass."""
    t = np.arange(0.0, duration + DT / 2, DT)
    controller = np.zeros_like(t)
    for d in HITS:
        s = np.clip(t - d.time, 0.0, None)
        controller += np.where(t >= d.time, 250.0 * np.sin(25.0 * s) * np.exp(-12.0 * s), 0.0)
    alpha = DT / (1.0 / (2 * math.pi * LPF_HZ) + DT)  # the discrete first-order low-pass
    force = np.zeros_like(t)
    for k in range(1, len(t)):
        force[k] = force[k - 1] + alpha * (controller[k] - force[k - 1])
    phi = 0.1 * np.exp(-t) - sum(0.3 * np.clip(t - d.time, 0, None) * np.exp(-6 * (t - d.time)) for d in HITS)
    x = 0.05 * np.sin(t)
    signals = {"x": x, "x_dot": 0.05 * np.cos(t), "phi": phi, "phi_dot": np.gradient(phi, DT)}
    signals.update(force=force, controller_force=controller)
    return bb.Result(t=t, signals=signals, stop="completed", steps=len(t))


def pixels(fig: Figure) -> np.ndarray:
    """The figure as the PNG a reader opens: rows x columns x RGB in [0, 1]."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=plots.DPI)
    buffer.seek(0)
    return matplotlib.image.imread(buffer)[..., :3]


def assert_a_real_image(image: np.ndarray) -> None:
    flat = image.reshape(-1, 3)
    assert len(np.unique(np.round(flat, 2), axis=0)) > 20  # many distinct colours
    assert (flat.min(axis=1) < 0.5).mean() > 0.005  # plotted pixels, not all background


def assert_legends_hide_no_data(fig: Figure) -> None:
    """No drawn data point of any line falls inside a legend's box (in pixels)."""
    FigureCanvasAgg(fig).draw()
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    assert legends, "no legend at all"
    boxes = [legend.get_window_extent() for legend in legends]
    for ax in fig.axes:
        for line in ax.lines:
            points = line.get_transform().transform(np.column_stack(line.get_data()).astype(float))
            inside_axes = ax.get_window_extent().contains
            shown = np.array([inside_axes(px, py) for px, py in points])
            for box in boxes:
                hidden = (
                    shown
                    & (points[:, 0] > box.x0)
                    & (points[:, 0] < box.x1)
                    & (points[:, 1] > box.y0)
                    & (points[:, 1] < box.y1)
                )
                assert not hidden.any(), f"the legend hides {line.get_label()!r}"


def lines_labelled(ax: plt.Axes, text: str) -> list:
    return [line for line in ax.lines if text in str(line.get_label())]


def test_angle_figure() -> None:
    fig = plots.angle_figure(kicked(), HITS)
    assert_axes_have_units(fig)
    assert_legends_hide_no_data(fig)
    assert_a_real_image(pixels(fig))
    (ax,) = fig.axes
    marks = [line for line in ax.lines if line.get_linestyle() == ":"]
    assert [line.get_xdata()[0] for line in marks] == [1.0, 3.0]  # the disturbances, drawn
    # One kind of marker, one legend entry: both times in it (each line had its own entry before).
    assert [line.get_label() for line in marks] == ["1 N·s impulse at the tip, t = 1, 3 s", "_child3"]
    labels = [text.get_text() for text in ax.get_legend().get_texts()]
    assert labels == ["pendulum angle (sensor)", "desired angle", "1 N·s impulse at the tip, t = 1, 3 s"]
    assert ax.get_ylabel() == "phi (rad)"  # SI: the angle as logged
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), kicked()["phi"])


def test_angle_figure_in_degrees_only_when_asked() -> None:
    (ax,) = plots.angle_figure(kicked(), HITS, degrees=True).axes
    assert ax.get_ylabel() == "phi (deg)"
    np.testing.assert_allclose(ax.lines[0].get_ydata(), kicked()["phi"] * 180.0 / math.pi, rtol=1e-15)


def test_actuator_figure_shows_the_low_pass_in_a_zoom_on_each_disturbance() -> None:
    result = kicked()
    fig = plots.actuator_figure(result, lpf_hz=LPF_HZ, disturbances=HITS)
    assert_axes_have_units(fig)
    assert_legends_hide_no_data(fig)
    assert_a_real_image(pixels(fig))
    top, *zooms = fig.axes
    assert len(zooms) == len(HITS)
    FigureCanvasAgg(fig).draw()
    for ax, d in zip(zooms, HITS, strict=True):
        lo, hi = ax.get_xlim()
        assert lo < d.time < hi and hi - lo < 0.5, (lo, hi)
        (before,) = lines_labelled(ax, "before the filter")
        (after,) = lines_labelled(ax, f"after the {LPF_HZ:g} Hz low-pass")
        t = before.get_xdata()  # the window's samples (and one either side)
        np.testing.assert_array_equal(after.get_xdata(), t)
        window = (t >= lo) & (t <= hi)
        assert window.sum() >= (hi - lo) / 1e-3 - 1  # every sample of the window is drawn
        # The filter's lag, in pixels: the two curves lie clearly apart, not on top of each other.
        gap = np.abs(
            ax.transData.transform(np.column_stack([t[window], before.get_ydata()[window]]))[:, 1]
            - ax.transData.transform(np.column_stack([t[window], after.get_ydata()[window]]))[:, 1]
        )
        assert gap.max() > 15.0, gap.max()
        # Zoomed in y too: the visible part of the curves spans most of the panel's height.
        bottom, top_y = ax.get_ylim()
        assert np.ptp(before.get_ydata()[window]) > 0.7 * (top_y - bottom)
    labels = [text.get_text() for text in top.get_legend().get_texts()]
    assert "controller output (before the filter)" in labels
    assert "applied force (after the 20 Hz low-pass)" in labels


def test_many_disturbances_get_a_few_zoom_panels_not_one_each() -> None:
    many = [bb.impulse(0.1 * (30 - i), 1.0) for i in range(30)]  # 3.0 s, 2.9 s, ..., 0.1 s
    fig = plots.actuator_figure(kicked(), lpf_hz=LPF_HZ, disturbances=many)
    top, *zooms = fig.axes
    assert len(zooms) == plots.ZOOM_PANELS_MAX == 4  # 30 panels before, one per disturbance
    assert [ax.get_title().replace("\n", " ") for ax in zooms] == [
        f"zoom: 1 N·s impulse at the tip, t = {t:g} s" for t in (0.1, 0.2, 0.3, 0.4)
    ]  # the first ones in time
    assert top.get_title() == "Actuator outputs (zoomed below: the first 4 of 30 disturbances)"
    assert len([line for line in top.lines if line.get_linestyle() == ":"]) == 30  # all marked above
    assert_legends_hide_no_data(fig)
    # One entry for the 30 markers: the first 6 times and the count (7 entries before).
    for figure in (fig, plots.angle_figure(kicked(), many), plots.cart_figure(kicked(), disturbances=many)):
        assert_no_repeated_legend_entries(figure)
        labels = [text.get_text() for text in figure.axes[0].get_legend().get_texts()]
        marks = [label for label in labels if "impulse" in label]
        assert marks == ["1 N·s impulse at the tip, t = 0.1, 0.2, 0.3,\n0.4, 0.5, 0.6 s and 24 more to 3 s"]


def test_one_legend_entry_per_kind_of_disturbance() -> None:
    kinds = [bb.impulse(1.0, 1.0), bb.force_step(2.0, 3.0, duration=0.5, at="cart"), bb.impulse(3.0, 1.0)]
    assert plots.disturbance_label(kinds) == (
        "1 N·s impulse at the tip, t = 1, 3 s\n3 N force on the cart for 0.5 s, t = 2 s"
    )


def test_a_legend_has_one_entry_per_label() -> None:
    fig = Figure()
    ax = fig.add_subplot()
    for t in (1.0, 2.0, 3.0):  # a stop marker drawn three times, each labelled
        ax.axvline(t, ls="-.", label="run stopped")
    ax.plot([0, 1], [0, 1], label="phi")
    plots.legend(ax)
    assert [text.get_text() for text in ax.get_legend().get_texts()] == ["run stopped", "phi"]


def test_cart_figure_draws_the_track_limits() -> None:
    fig = plots.cart_figure(kicked(), track_limit=0.2, disturbances=HITS)
    assert_axes_have_units(fig)
    assert_legends_hide_no_data(fig)
    image = pixels(fig)
    assert_a_real_image(image)
    (ax,) = fig.axes
    limits = lines_labelled(ax, "track limit")
    assert [line.get_label() for line in limits] == ["track limit ±0.2 m"]
    dashed = [line for line in ax.lines if line.get_linestyle() == "--"]
    assert sorted(line.get_ydata()[0] for line in dashed) == [-0.2, 0.2]
    # In the pixels: a dashed red line across the axes at y = +-0.2 m.
    FigureCanvasAgg(fig).draw()
    box = ax.get_window_extent()
    height = image.shape[0]
    for y in (0.2, -0.2):
        row = round(float(height - ax.transData.transform((0.0, y))[1]))
        band = image[row - 1 : row + 2, int(box.x0) + 5 : int(box.x1) - 5]
        red = (np.abs(band - TAB_RED).max(axis=2) < 0.15).any(axis=0)
        assert 0.4 < red.mean() < 0.95, red.mean()  # dashed: mostly red, with gaps


def test_cart_figure_without_a_track_limit_draws_none() -> None:
    fig = plots.cart_figure(kicked(), track_limit=math.inf)
    assert not lines_labelled(fig.axes[0], "track limit")


def test_case_study_passes_its_disturbances_and_track_limit_to_the_plots(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = tmp_path / "short.toml"
    path.write_text(
        "[run]\nduration = 0.3\n[plant]\ntrack_limit = 2.5\n"
        '[controller]\ntype = "pid"\nkp = 100.0\nki = 20.0\nkd = 20.0\n'
        '[[disturbances]]\nkind = "impulse"\nat = "tip"\ntime = 0.1\nvalue = 0.5\n'
    )
    calls = []
    real = plots.cart_figure

    def recording(result: bb.Result, **options: object) -> Figure:
        calls.append(options)
        return real(result, **options)  # type: ignore[arg-type]

    monkeypatch.setattr(plots, "cart_figure", recording)
    cfg = config.load(path)
    written = outputs.write_outputs(case_study.run(cfg), tmp_path / "out")
    assert {p.name for p in written} >= {"angle.png", "actuator.png", "cart.png"}
    (options,) = calls
    assert options["track_limit"] == 2.5
    kicks = [(d.kind, d.at, d.time, d.value) for d in options["disturbances"]]
    assert kicks == [("impulse", "tip", 0.1, 0.5)]
    image = matplotlib.image.imread(tmp_path / "out" / "actuator.png")[..., :3]
    assert_a_real_image(image)


def test_compare_figure_has_title_units_disturbance_cart_and_sensor_noise() -> None:
    c = bb.compare(
        lambda: bb.blocks.PID(kp=100.0, ki=20.0, kd=20.0),
        disturbances=[bb.impulse(0.5, 0.3)],
        duration=1.0,
        lpf_hz=20.0,
        sensors={"phi": bb.Sensor(noise_std=0.002)},
        seed=3,
    )
    fig = c.plot()
    assert [ax.get_ylabel() for ax in fig.axes] == ["phi (rad)", "x (m)", "force (N)"]
    assert fig.axes[-1].get_xlabel() == "time (s)"
    title = fig.get_suptitle()
    assert title.startswith("One controller on the linear model, the nonlinear model and the ODE plant")
    assert "0.3 N·s impulse at the tip, t = 0.5 s" in title and "phi noise std 0.002 rad" in title
    for ax in fig.axes:
        assert any(line.get_linestyle() == ":" and line.get_xdata()[0] == 0.5 for line in ax.lines)
    assert_legends_hide_no_data(fig)
    assert_a_real_image(pixels(fig))
    plt.close(fig)


def test_sensor_noise_in_words() -> None:
    assert plots.sensor_noise({}) == "none"
    assert plots.sensor_noise({"phi": bb.Sensor(0.0, 0.0)}) == "none"
    noisy = {"x": bb.Sensor(noise_std=1e-3, quantum=1e-4), "phi": bb.Sensor(quantum=0.01)}
    assert plots.sensor_noise(noisy) == "x noise std 0.001 m, x quantum 0.0001 m, phi quantum 0.01 rad"


def test_gif_plays_at_the_real_speed(tmp_path: Path) -> None:
    path = plots.animate(kicked(2.0), tmp_path / "run.gif", pendulum_length=0.3, fps=15)
    with Image.open(path) as gif:
        delays = [frame.info["duration"] for frame in ImageSequence.Iterator(gif)]
    assert len(delays) == 31  # t = 0, 1/15, ..., 2 s
    starts = np.concatenate([[0], np.cumsum(delays)[:-1]]) / 1000.0
    # Frame i shows the run at i/15 s and appears i/15 s into the playback (to the centisecond).
    np.testing.assert_allclose(starts, np.arange(31) / 15.0, atol=0.0051)
    assert sum(delays) == pytest.approx(1000 * 31 / 15, abs=5)


def test_gif_delays_round_without_drifting() -> None:
    assert plots.gif_delays_ms(6, 15) == [70, 60, 70, 70, 60, 70]
    assert plots.gif_delays_ms(4, 25) == [40, 40, 40, 40]
    with pytest.raises(ValueError, match="fps"):
        plots.animate(kicked(), Path("unused.gif"), 0.3, fps=60)
