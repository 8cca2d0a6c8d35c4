"""A config run's files in a folder: its log, its summary and its figures.

What ``blockbridge run --out`` writes. The [plant] type's recipe (``plants_registry``)
names the figure set: "case_study", the seed paper's figures (angle.png, actuator.png,
cart.png, optionally cartpole.gif), or "signals", ``signals.png``, every logged signal
against time.
"""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

from matplotlib.figure import Figure

from . import models, plants_registry, plots
from .case_run import CaseRun, disturbance

SIGNALS_FIGURE = "signals.png"  # the "signals" figure set's one figure


def write_outputs(case: CaseRun, out: Path, *, animate: bool = False) -> list[Path]:
    """log.csv, log.npz, summary.json and the figures of the [plant] type's recipe in `out`:
    the cart-pole's angle.png, actuator.png, cart.png [, cartpole.gif]; a plant with no figures
    of its own signals.png. The paths written, in that order."""
    plant = plants_registry.recipe(case.config.plant_type)
    if animate and plant.animation is None:
        raise ValueError(f"write_outputs: animate draws the cart-pole; this plant is {plant.name!r}")
    out.mkdir(parents=True, exist_ok=True)
    written = [case.result.to_csv(out / "log.csv"), case.result.to_npz(out / "log.npz")]
    summary = dict(case.summary, controller=case.controller_note, config=case.config.source)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    written.append(out / "summary.json")
    return written + FIGURES[plant.figures](case, out, plant.animation if animate else None)


def _case_study_figures(case: CaseRun, out: Path, animation: str | None) -> list[Path]:
    """The seed paper's figures of the cart-pole's run (and its animation into `animation`)."""
    written = plots.case_study_plots(
        case.result,
        out,
        lpf_hz=case.config.lpf_hz,
        disturbances=[disturbance(d) for d in case.config.disturbances],
        track_limit=case.config.plant.get("track_limit"),
    )
    if animation is not None:
        length = case.config.plant.get("l", models.CartPoleParams().l)
        written.append(plots.animate(case.result, out / animation, length))
    return written


def _signals_figure(case: CaseRun, out: Path, animation: str | None = None) -> list[Path]:
    """Every logged signal against time (a plant with no figures of its own; no animation)."""
    if not (case.result.names and len(case.result.t)):
        return []
    rows = len(plots.unit_groups(case.result.names))
    fig = Figure(figsize=(10, 1.2 + 2.0 * rows), layout="constrained")
    plots.draw_signals(fig, case.result)
    title = f"{case.config.plant_type} plant, {case.result.stop}: {case.controller_note}"
    fig.suptitle(textwrap.fill(title, 120), fontsize="medium")
    fig.savefig(out / SIGNALS_FIGURE, dpi=plots.DPI)
    return [out / SIGNALS_FIGURE]


# plants_registry.FIGURE_SETS -> the writer of that set's figures
FIGURES = {"case_study": _case_study_figures, "signals": _signals_figure}
