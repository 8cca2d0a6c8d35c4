"""A sweep's figures: each metric's histogram, the success rate against each parameter, the
most influential parameters in a scatter coloured by outcome, and each metric's mean against
the most influential parameter with its confidence band.

Figures are matplotlib ``Figure`` objects (no pyplot: no display needed); every axis names
its quantity and unit (``blockbridge.units``); legends sit beside the axes; titles are wrapped
to their figure's width, so none runs off the canvas.
"""

from __future__ import annotations

import math
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator, ScalarFormatter

from .. import config as case_config
from .. import units
from ..figure_options import FigureOptions
from ..outputs import save_figure
from ..plots import legend
from . import statistics
from .spec import path_of

HISTOGRAMS = "metrics.png"
SUCCESS = "success_vs_parameters.png"
SCATTER = "influence_scatter.png"
METRIC_VS_PARAMETER = "metrics_vs_parameter.png"
NAMES = (HISTOGRAMS, SUCCESS, SCATTER, METRIC_VS_PARAMETER)
OUTCOMES = (("success", "tab:green"), ("failed", "tab:orange"), ("error", "tab:red"))
BINS = 10  # bins of a continuous parameter in the success and metric plots
CONFIDENCE = 0.95  # the metric plot's band: the Student t interval of each bin's mean
NARROW = 1e-3  # a spread this small against the values: their ticks need many digits
# Characters of a title per inch of its figure's width (at matplotlib's default sizes): wrapped
# to that, a title stays inside the canvas.
TITLE_CHARS_PER_INCH = {"large": 9.5, "medium": 11.0}
SAMPLE_LABEL = units.label("sample", units.INDEX)


def write_all(
    table: pd.DataFrame, parameters: tuple[str, ...], out: Path, options: FigureOptions | None = None
) -> list[Path]:
    """The sweep's figures in `out`, in ``options``' format (default PNG); the paths written."""
    options = options or FigureOptions()
    return [
        save_figure(figure, out / name, options)
        for name, figure in (
            (HISTOGRAMS, histograms(table, parameters)),
            (SUCCESS, success_vs_parameters(table, parameters)),
            (SCATTER, influence_scatter(table, parameters)),
            (METRIC_VS_PARAMETER, metrics_vs_parameter(table, parameters)),
        )
    ]


def outcome(table: pd.DataFrame) -> pd.Series:
    """success | failed (ran, but not a success) | error, per sample."""
    errored = table["error"] != ""
    ok = table["success"].fillna(False).astype(bool)
    return pd.Series(np.where(errored, "error", np.where(ok, "success", "failed")), index=table.index)


def histograms(table: pd.DataFrame, parameters: tuple[str, ...]) -> Figure:
    columns = [c for c in statistics.metric_columns(table, parameters) if c != "steps"]
    cols = min(3, max(1, len(columns)))
    rows = max(1, math.ceil(len(columns) / cols))
    fig = Figure(figsize=(4.2 * cols, 3.0 * rows), layout="constrained")
    _suptitle(fig, f"metrics of {len(table)} samples (runs that failed included where they ran)")
    for i, column in enumerate(columns):
        ax = fig.add_subplot(rows, cols, i + 1)
        values = table[column].astype(float).to_numpy()
        finite = values[np.isfinite(values)]
        ax.hist(finite, bins=20, color="tab:blue", edgecolor="white")
        missing = len(values) - finite.size
        ax.set_xlabel(metric_label(column), fontsize="small")
        if missing:  # in the title: the label is the quantity and its unit only
            ax.set_title(f"{missing} of {len(values)} samples without a value", fontsize="small")
        ax.set_ylabel(units.label("samples", units.COUNT))
        ax.yaxis.set_major_locator(MaxNLocator(integer=True))  # a count: whole numbers
        if finite.size and np.ptp(finite) < NARROW * np.abs(finite).max():
            ax.xaxis.set_major_locator(MaxNLocator(3))  # long plain labels: fewer, so none overlap
        _plain_ticks(ax)
        ax.grid(True, alpha=0.3)
    return fig


def success_vs_parameters(table: pd.DataFrame, parameters: tuple[str, ...]) -> Figure:
    cols = min(3, max(1, len(parameters)))
    rows = max(1, math.ceil(len(parameters) / cols))
    fig = Figure(figsize=(4.2 * cols, 3.2 * rows), layout="constrained")
    _suptitle(fig, "success rate against each parameter (bars: 95 % Wilson interval)")
    ok = table["success"].fillna(False).astype(bool)
    for i, key in enumerate(parameters):
        ax = fig.add_subplot(rows, cols, i + 1)
        points, groups = _groups(table[key])
        counts = [len(g) for g in groups]
        rates = [float(ok.loc[g].sum()) / n for g, n in zip(groups, counts, strict=True)]
        bounds = [statistics.wilson_interval(int(ok.loc[g].sum()), len(g)) for g in groups]
        lows, highs = [b[0] for b in bounds], [b[1] for b in bounds]
        xs = _positions(table[key], points)
        err = np.clip(np.array([np.subtract(rates, lows), np.subtract(highs, rates)]), 0.0, None)
        ax.errorbar(xs, rates, yerr=err, fmt="o-", capsize=3, color="tab:blue")
        for x, r, n in zip(xs, rates, counts, strict=True):
            ax.annotate(
                f"n={n}", (x, r), textcoords="offset points", xytext=(0, 6), fontsize="x-small", ha="center"
            )
        _parameter_ticks(ax, table[key], points, xs)
        ax.set_ylim(-0.05, 1.12)
        ax.set_xlabel(parameter_label(key))
        ax.set_ylabel(units.label("success rate", units.FRACTION))
        ax.grid(True, alpha=0.3)
    return fig


def influence_scatter(table: pd.DataFrame, parameters: tuple[str, ...]) -> Figure:
    """The two parameters that move the outcome most, one against the other, coloured by outcome;
    with one parameter (or one numeric one), the outcome itself against it: what it does to a
    metric (the one ranked by, or the first that varies), coloured by success."""
    numeric = tuple(p for p in parameters if pd.api.types.is_numeric_dtype(table[p]))
    ranked_by = statistics.outcome_of_influence(table, numeric)
    ranked = list(statistics.influence(table, numeric, ranked_by)) if numeric else []
    fig = Figure(figsize=(7.5, 5.0), layout="constrained")
    ax = fig.add_subplot()
    kinds = outcome(table)
    if len(ranked) >= 2:
        xkey, ykey = ranked[0], ranked[1]
        x, y = table[xkey].astype(float), table[ykey].astype(float)
        ax.set_ylabel(parameter_label(ykey))
        title = f"the two parameters that move {ranked_by!r} most (|Spearman|)"
    else:
        # One parameter: against it, the metric it moves (a sample index would say nothing).
        xkey = ranked[0] if ranked else parameters[0] if parameters else "sample"
        metric = ranked_by if ranked_by != "success" else _first_varying_metric(table, parameters)
        points, _ = _groups(table[xkey]) if xkey in parameters else ([], [])
        x = (
            table[xkey].astype(float)
            if xkey not in parameters or pd.api.types.is_numeric_dtype(table[xkey])
            else table[xkey].map({p: i for i, p in enumerate(points)}).astype(float)
        )
        if metric is None:
            y = table["sample"].astype(float)
            ax.set_ylabel(SAMPLE_LABEL)
        else:
            y = table[metric].astype(float)
            ax.set_ylabel(metric_label(metric))
        if xkey in parameters and not pd.api.types.is_numeric_dtype(table[xkey]):
            ax.set_xticks(range(len(points)), [str(p) for p in points])
        title = (
            f"{metric or 'the samples'} against {xkey}, the only parameter varied"
            if len(parameters) == 1
            else f"{metric or 'the samples'} against {xkey}, the only numeric parameter varied"
        )
    for name, colour in OUTCOMES:
        chosen = kinds == name
        ax.scatter(x[chosen], y[chosen], s=18, color=colour, label=f"{name} ({int(chosen.sum())})")
    ax.set_xlabel(parameter_label(xkey) if xkey != "sample" else SAMPLE_LABEL)
    _title(ax, title, 7.5)
    _plain_ticks(ax)
    legend(ax)
    ax.grid(True, alpha=0.3)
    return fig


def metrics_vs_parameter(table: pd.DataFrame, parameters: tuple[str, ...]) -> Figure:
    """Each metric against the parameter that moves the outcome most (in a one-parameter sweep,
    the parameter): every sample as a dot, the mean per bin (BINS equal bins of a continuous
    parameter, else per value) as a line, and the CONFIDENCE Student t interval of that mean as a
    band (``statistics.mean_interval``; no band over a bin of one sample)."""
    columns = [
        c
        for c in statistics.metric_columns(table, parameters)
        if c != "steps" and table[c].astype(float).nunique() > 1
    ]
    key = _most_influential(table, parameters)
    cols = min(3, max(1, len(columns)))
    rows = max(1, math.ceil(len(columns) / cols))
    fig = Figure(figsize=(4.2 * cols, 3.2 * rows), layout="constrained")
    percent = f"{100 * CONFIDENCE:g} %"
    if key is None or not columns:
        _suptitle(fig, "no metric varied over the samples: nothing to draw against a parameter")
        return fig
    why = "the parameter varied" if len(parameters) == 1 else "the parameter that moves the outcome most"
    _suptitle(
        fig,
        f"each metric against {key} ({why}): the samples, the mean per bin and its {percent} "
        "Student t confidence band",
    )
    points, groups = _groups(table[key])
    xs = _positions(table[key], points)
    for i, column in enumerate(columns):
        ax = fig.add_subplot(rows, cols, i + 1)
        values = table[column].astype(float)
        dots = _positions(table[key], points, table[key])
        ax.scatter(dots, values, s=8, color="0.6", alpha=0.6, label="sample", zorder=1)
        stats = [statistics.mean_interval(values.loc[g].to_numpy(), CONFIDENCE) for g in groups]
        means = np.array([s[0] for s in stats])
        lows, highs = np.array([s[1] for s in stats]), np.array([s[2] for s in stats])
        ax.fill_between(
            xs, lows, highs, color="tab:blue", alpha=0.25, lw=0, label=f"{percent} interval of the mean"
        )
        ax.plot(xs, means, "o-", color="tab:blue", ms=3.5, lw=1.5, label="mean per bin", zorder=3)
        _parameter_ticks(ax, table[key], points, xs)
        ax.set_xlabel(parameter_label(key), fontsize="small")
        ax.set_ylabel(metric_label(column), fontsize="small")
        _plain_ticks(ax)
        ax.grid(True, alpha=0.3)
        if i == 0:
            ax.legend(loc="best", fontsize="x-small")
    return fig


def _most_influential(table: pd.DataFrame, parameters: tuple[str, ...]) -> str | None:
    """The numeric parameter that moves the outcome most (|Spearman|), else the first parameter."""
    numeric = tuple(p for p in parameters if pd.api.types.is_numeric_dtype(table[p]))
    if numeric:
        ranked_by = statistics.outcome_of_influence(table, numeric)
        return next(iter(statistics.influence(table, numeric, ranked_by)))
    return parameters[0] if parameters else None


def _first_varying_metric(table: pd.DataFrame, parameters: tuple[str, ...]) -> str | None:
    return next(
        (
            c
            for c in statistics.metric_columns(table, parameters)
            if c != "steps" and table[c].astype(float).nunique() > 1
        ),
        None,
    )


def _groups(values: pd.Series) -> tuple[list[Any], list[pd.Index]]:
    """(bin centres or the values themselves, each one's samples' index), empty bins left out:
    BINS equal bins of a numeric parameter with more values than that, else its values."""
    if pd.api.types.is_numeric_dtype(values) and values.nunique() > BINS:
        edges = np.linspace(float(values.min()), float(values.max()), BINS + 1)
        index = np.clip(np.digitize(values, edges[1:-1]), 0, BINS - 1)
        pairs = [
            (float((edges[b] + edges[b + 1]) / 2), pd.Series(index == b, index=values.index))
            for b in range(BINS)
        ]
    else:
        ordered = sorted(values.dropna().unique(), key=lambda v: (str(type(v)), v))
        pairs = [(v, values == v) for v in ordered]
    kept = [(c, values.index[g.to_numpy()]) for c, g in pairs if g.any()]
    return [c for c, _ in kept], [g for _, g in kept]


def _positions(values: pd.Series, points: list[Any], at: pd.Series | None = None) -> list[float]:
    """Where `points` (or each sample's value, `at`) lie on the x axis: a number where the
    parameter is numeric, else its choice's index."""
    shown = points if at is None else list(at)
    if pd.api.types.is_numeric_dtype(values):
        return [float(p) for p in shown]
    where = {p: i for i, p in enumerate(points)}
    return [float(where.get(p, math.nan)) for p in shown]


def _parameter_ticks(ax: Axes, values: pd.Series, points: list[Any], xs: list[float]) -> None:
    numeric = pd.api.types.is_numeric_dtype(values)
    if numeric and values.nunique() <= BINS:  # a choice or a grid: a tick at each value
        ax.set_xticks(xs, [f"{p:g}" for p in xs])
    elif numeric:
        ax.xaxis.set_major_locator(MaxNLocator(5))
    else:
        ax.set_xticks(xs, [str(p) for p in points])


def _plain_ticks(ax: Axes) -> None:
    """Tick labels as plain numbers: matplotlib's offset ("1e-6+1e-1" in a corner) goes unread."""
    for axis in (ax.xaxis, ax.yaxis):
        formatter = axis.get_major_formatter()
        if isinstance(formatter, ScalarFormatter):
            formatter.set_useOffset(False)


def _suptitle(fig: Figure, text: str) -> None:
    width = fig.get_figwidth()
    fig.suptitle(textwrap.fill(text, int(width * TITLE_CHARS_PER_INCH["large"])))


def _title(ax: Axes, text: str, figure_width: float) -> None:
    ax.set_title(textwrap.fill(text, int(figure_width * TITLE_CHARS_PER_INCH["medium"])), fontsize="medium")


def parameter_label(key: str, table: pd.DataFrame | None = None) -> str:
    """A varied key with its unit where the config defines one: the cart-pole's [plant] schema,
    a sensor's signal, the low-pass, a disturbance's time or size."""
    path = path_of(key)
    unit = ""
    if path[0] == "plant" and len(path) == 2 and path[1] in case_config.PLANT_SCHEMA:
        unit = case_config.PLANT_SCHEMA[str(path[1])]["unit"]
    elif path[:2] == ("plant", "sensors") and len(path) == 4:
        unit = units.unit_of(str(path[2]))
    elif path == ("actuator", "lpf_hz"):
        unit = units.HERTZ
    elif path[0] == "disturbances" and len(path) == 3:
        unit = {"time": units.TIME_UNIT, "duration": units.TIME_UNIT}.get(str(path[2]), "")
        if path[2] == "value":
            unit = units.IMPULSE_OR_FORCE
    return units.label(key, unit)


def metric_label(column: str) -> str:
    """A metric's axis label with the unit its name ends in: ``peak_abs_phi_rad (rad)``."""
    return units.label(column, units.metric_unit(column))
