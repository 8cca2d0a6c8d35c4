"""A Result in a notebook: its HTML view, its plot and its DataFrame (issue 10.9)."""

from __future__ import annotations

import sys
from html.parser import HTMLParser

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pytest

import blockbridge as bb
from blockbridge import units

matplotlib.use("Agg")

T = np.linspace(0.0, 1.0, 11)


def fallen() -> bb.Result:
    """A made-up run that stopped on the angle limit, with known, distinct signals."""
    return bb.Result(
        t=T,
        signals={
            "x": 0.5 * T,
            "phi": 0.2 + T,
            "force": -3.0 * T,
            "controller_force": -4.0 * T,
            "sat.y": T**2,  # a block's port: no known unit
            "gains": np.column_stack([T, 2.0 * T]),
        },
        stop="stop condition",
        reason="|phi| = 1.2 rad > phi_limit <1 rad>",
        block="plant",
        steps=11,
    )


class Cells(HTMLParser):
    """The text of every table cell, row by row, and all the text outside the table."""

    def __init__(self) -> None:
        super().__init__()
        self.rows: list[list[str]] = []
        self.outside: list[str] = []
        self._in_cell = False

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        if tag == "tr":
            self.rows.append([])
        self._in_cell = tag in ("td", "th")
        if self._in_cell:
            self.rows[-1].append("")

    def handle_endtag(self, tag: str) -> None:
        if tag in ("td", "th"):
            self._in_cell = False

    def handle_data(self, data: str) -> None:
        if self._in_cell:
            self.rows[-1][-1] += data
        else:
            self.outside.append(data)


def test_html_view_is_a_table_of_units_ranges_and_the_stop_reason() -> None:
    page = Cells()
    page.feed(fallen()._repr_html_())
    head, *rows = page.rows
    assert head == ["signal", "unit", "min", "max", "final"]
    assert [r[:2] for r in rows] == [
        ["x", "m"],
        ["phi", "rad"],
        ["force", "N"],
        ["controller_force", "N"],
        ["sat.y", ""],  # unknown: no unit rather than a wrong one
        ["gains", ""],
    ]
    phi = rows[1]
    assert [float(v) for v in phi[2:]] == pytest.approx([0.2, 1.2, 1.2])
    assert rows[5][4] == "[1, 2]"  # a vector's final row
    text = "".join(page.outside)
    assert "11 steps" in text and "t = 0 .. 1 s" in text
    assert "stop condition: |phi| = 1.2 rad > phi_limit <1 rad> (block plant)" in text  # escaped, not markup


def test_html_view_of_a_real_run() -> None:
    sim = bb.Simulation(bb.CartPole(phi0=0.1))
    sim.close_loop(bb.blocks.PID(kp=100.0, ki=20.0, kd=20.0))
    page = Cells()
    page.feed(sim.run(0.2)._repr_html_())
    assert [r[0] for r in page.rows[1:]] == ["x", "x_dot", "phi", "phi_dot", "force"]
    assert [r[1] for r in page.rows[1:]] == ["m", "m/s", "rad", "rad/s", "N"]
    assert "201 steps" in "".join(page.outside) and "stop: completed" in "".join(page.outside)


def test_plot_puts_one_unit_on_each_axis() -> None:
    result = fallen()
    fig = result.plot()
    axes = fig.axes
    assert [ax.get_ylabel() for ax in axes] == [
        "x (m)",
        "phi (rad)",
        "force, controller_force (N)",  # the same unit: one axis
        "sat.y",  # unknown units: an axis each, none claimed
        "gains",
    ]
    assert axes[-1].get_xlabel() == "time (s)"
    force_axis = axes[2]
    assert [line.get_label() for line in force_axis.lines] == ["force", "controller_force"]
    np.testing.assert_array_equal(force_axis.lines[1].get_ydata(), result["controller_force"])
    assert [line.get_label() for line in axes[4].lines] == ["gains[0]", "gains[1]"]
    np.testing.assert_array_equal(axes[4].lines[1].get_ydata(), 2.0 * T)
    assert fig.get_suptitle() == "11 steps to t = 1 s, stop condition: |phi| = 1.2 rad > phi_limit <1 rad>"
    plt.close(fig)

    fig = result.plot(["phi", "force"])
    assert [ax.get_ylabel() for ax in fig.axes] == ["phi (rad)", "force (N)"]
    plt.close(fig)
    with pytest.raises(KeyError, match="no logged signal 'theta'"):
        result.plot(["theta"])
    plt.close("all")


def test_to_pandas_is_indexed_by_time_with_the_csv_columns() -> None:
    result = fallen()
    frame = result.to_pandas()
    header, data = result.columns()
    assert frame.index.name == "t" and list(frame.columns) == header[1:]
    np.testing.assert_array_equal(frame.index.to_numpy(), T)
    np.testing.assert_array_equal(frame["gains[1]"].to_numpy(), 2.0 * T)
    np.testing.assert_array_equal(frame.to_numpy(), data[:, 1:])


def test_to_pandas_without_pandas_says_how_to_get_it(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "pandas", None)  # as if not installed: importing it raises
    with pytest.raises(ImportError, match="pip install pandas"):
        fallen().to_pandas()


def test_units_are_si_and_unknown_signals_get_none() -> None:
    assert [units.unit_of(n) for n in ("x", "x_dot", "phi", "phi_dot", "force")] == [
        "m",
        "m/s",
        "rad",
        "rad/s",
        "N",
    ]
    assert units.unit_of("gains[1]") == "" and units.unit_of("phi[0]") == "rad"
    assert units.unit_of("controller.force") == ""  # a block's port could be anything
    assert units.label("phi") == "phi (rad)" and units.label("sat.y") == "sat.y"
