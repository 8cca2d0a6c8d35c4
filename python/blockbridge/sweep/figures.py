"""A sweep's figures: each metric's histogram, the success rate against each parameter, and
the two most influential parameters in a scatter coloured by outcome.

Figures are matplotlib ``Figure`` objects (no pyplot: no display needed); every axis names
its quantity and unit; legends sit beside the axes.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from .. import config as case_config
from .. import units
from . import statistics
from .spec import path_of

DPI = 100
HISTOGRAMS = "metrics.png"
SUCCESS = "success_vs_parameters.png"
SCATTER = "influence_scatter.png"
NAMES = (HISTOGRAMS, SUCCESS, SCATTER)
OUTCOMES = (("success", "tab:green"), ("failed", "tab:orange"), ("error", "tab:red"))
BINS = 10  # bins of a continuous parameter in the success plot
# A metric's unit from its name's suffix (the summary's naming).
_UNITS = {"_rad": "rad", "_m": "m", "_n": "N", "_s": "s", "_used": "fraction of the limit"}


def write_all(table: pd.DataFrame, parameters: tuple[str, ...], out: Path) -> list[Path]:
    written = []
    for name, figure in (
        (HISTOGRAMS, histograms(table, parameters)),
        (SUCCESS, success_vs_parameters(table, parameters)),
        (SCATTER, influence_scatter(table, parameters)),
    ):
        figure.savefig(out / name, dpi=DPI)
        written.append(out / name)
    return written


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
    fig.suptitle(f"metrics of {len(table)} samples (runs that failed included where they ran)")
    for i, column in enumerate(columns):
        ax = fig.add_subplot(rows, cols, i + 1)
        values = table[column].astype(float).to_numpy()
        finite = values[np.isfinite(values)]
        ax.hist(finite, bins=20, color="tab:blue", edgecolor="white")
        missing = len(values) - finite.size
        ax.set_xlabel(
            _label(column) + (f"  ({missing} without a value)" if missing else ""), fontsize="small"
        )
        ax.set_ylabel("samples")
        ax.grid(True, alpha=0.3)
    return fig


def success_vs_parameters(table: pd.DataFrame, parameters: tuple[str, ...]) -> Figure:
    cols = min(3, max(1, len(parameters)))
    rows = max(1, math.ceil(len(parameters) / cols))
    fig = Figure(figsize=(4.2 * cols, 3.2 * rows), layout="constrained")
    fig.suptitle("success rate against each parameter (bars: 95 % Wilson interval)")
    ok = table["success"].fillna(False).astype(bool)
    for i, key in enumerate(parameters):
        ax = fig.add_subplot(rows, cols, i + 1)
        points, rates, lows, highs, counts = _binned_success(table[key], ok)
        numeric = pd.api.types.is_numeric_dtype(table[key])
        xs = [float(p) for p in points] if numeric else [float(j) for j in range(len(points))]
        err = np.clip(np.array([np.subtract(rates, lows), np.subtract(highs, rates)]), 0.0, None)
        ax.errorbar(xs, rates, yerr=err, fmt="o-", capsize=3, color="tab:blue")
        for x, r, n in zip(xs, rates, counts, strict=True):
            ax.annotate(
                f"n={n}", (x, r), textcoords="offset points", xytext=(0, 6), fontsize="x-small", ha="center"
            )
        if numeric and table[key].nunique() <= BINS:  # a choice or a grid: a tick at each value
            ax.set_xticks(xs, [f"{p:g}" for p in xs])
        elif numeric:
            ax.xaxis.set_major_locator(MaxNLocator(5))
        else:
            ax.set_xticks(xs, [str(p) for p in points])
        ax.set_ylim(-0.05, 1.12)
        ax.set_xlabel(parameter_label(key))
        ax.set_ylabel("success rate")
        ax.grid(True, alpha=0.3)
    return fig


def influence_scatter(table: pd.DataFrame, parameters: tuple[str, ...]) -> Figure:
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
    else:  # one numeric parameter: against the sample index
        xkey = ranked[0] if ranked else "sample"
        ykey = "sample"
        x, y = table[xkey].astype(float), table["sample"].astype(float)
        ax.set_ylabel("sample")
    for name, colour in OUTCOMES:
        chosen = kinds == name
        ax.scatter(x[chosen], y[chosen], s=18, color=colour, label=f"{name} ({int(chosen.sum())})")
    ax.set_xlabel(parameter_label(xkey) if xkey != "sample" else "sample")
    ax.set_title(f"the two parameters that move {ranked_by!r} most (|Spearman|)", fontsize="medium")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, fontsize="small")
    ax.grid(True, alpha=0.3)
    return fig


def _binned_success(
    values: pd.Series, ok: pd.Series
) -> tuple[list[Any], list[float], list[float], list[float], list[int]]:
    """(bin centres or the values themselves, rates, Wilson low, high, counts)."""
    if pd.api.types.is_numeric_dtype(values) and values.nunique() > BINS:
        edges = np.linspace(float(values.min()), float(values.max()), BINS + 1)
        index = np.clip(np.digitize(values, edges[1:-1]), 0, BINS - 1)
        groups = [(float((edges[b] + edges[b + 1]) / 2), ok[index == b]) for b in range(BINS)]
    else:
        groups = [
            (v, ok[values == v]) for v in sorted(values.dropna().unique(), key=lambda v: (str(type(v)), v))
        ]
    groups = [(c, g) for c, g in groups if len(g)]
    centres: list[Any] = []
    rates: list[float] = []
    lows: list[float] = []
    highs: list[float] = []
    counts: list[int] = []
    for centre, group in groups:
        n, k = len(group), int(group.sum())
        low, high = statistics.wilson_interval(k, n)
        centres.append(centre)
        rates.append(k / n)
        lows.append(low)
        highs.append(high)
        counts.append(n)
    return centres, rates, lows, highs, counts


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
        unit = "Hz"
    elif path[0] == "disturbances" and len(path) == 3:
        unit = {"time": "s", "duration": "s"}.get(str(path[2]), "")
        if path[2] == "value":
            unit = "N*s (impulse) or N (force)"
    return f"{key} [{unit}]" if unit else key


def _label(column: str) -> str:
    for suffix, unit in _UNITS.items():
        if column.endswith(suffix):
            return f"{column} [{unit}]"
    return column
