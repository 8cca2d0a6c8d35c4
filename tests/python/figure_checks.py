"""What every figure must show, checked on matplotlib's own objects (not pixels): each axis
that has data labelled "quantity (unit)" with a unit from blockbridge.units (or a plant
parameter's from the config schema), and legends without a repeated entry."""

from __future__ import annotations

import re

from matplotlib.axes import Axes
from matplotlib.figure import Figure

from blockbridge import config, units

LABEL = re.compile(r"(?P<quantity>\S.*?) \((?P<unit>.+)\)")
UNITS = units.known() | {spec["unit"] for spec in config.PLANT_SCHEMA.values()}


def unit_of_label(label: str) -> str:
    """The unit in a label's parentheses; AssertionError naming the label when it has none
    or one the units table does not know."""
    match = LABEL.fullmatch(label)
    assert match, f"axis label without a unit in parentheses: {label!r}"
    assert match["unit"] in UNITS, f"axis label {label!r}: {match['unit']!r} is not in the units table"
    return match["unit"]


def assert_axes_have_units(fig: Figure) -> None:
    """Every axes with data: its y label, and its x label where its tick labels show (a shared x
    axis is labelled once, under the bottom panel), name a quantity and a known unit."""
    with_data = [ax for ax in fig.axes if ax.has_data()]
    assert with_data, "a figure with no data"
    for ax in with_data:
        unit_of_label(ax.get_ylabel())
        if _x_ticks_shown(ax):
            unit_of_label(ax.get_xlabel())


def assert_no_repeated_legend_entries(fig: Figure) -> None:
    for ax in fig.axes:
        legend = ax.get_legend()
        if legend is not None:
            labels = [text.get_text() for text in legend.get_texts()]
            assert len(labels) == len(set(labels)), f"repeated legend entries: {labels}"
    for legend in fig.legends:
        labels = [text.get_text() for text in legend.get_texts()]
        assert len(labels) == len(set(labels)), f"repeated legend entries: {labels}"


def _x_ticks_shown(ax: Axes) -> bool:
    ticks = ax.get_xticklabels()
    return bool(ticks) and any(t.get_visible() for t in ticks)
