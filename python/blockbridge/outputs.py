"""A config run's files in a folder: its log, its summary and its figures.

What ``blockbridge run --out`` writes. The cart-pole's case study gets the seed paper's
figures (angle.png, actuator.png, cart.png, optionally cartpole.gif); any other plant
``signals.png``, every logged signal against time.
"""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

from matplotlib.figure import Figure

from . import models, plots
from .case_run import CaseRun, disturbance
from .case_study import CARTPOLE

SIGNALS_FIGURE = "signals.png"  # another plant's one figure


def write_outputs(case: CaseRun, out: Path, *, animate: bool = False) -> list[Path]:
    """log.csv, log.npz, summary.json, angle.png, actuator.png, cart.png [, cartpole.gif] in `out`;
    for another [plant] type than the cart-pole log.csv, log.npz, summary.json and signals.png.
    The paths written, in that order."""
    if animate and case.config.plant_type != CARTPOLE:
        plant = case.config.plant_type
        raise ValueError(f"write_outputs: animate draws the cart-pole; this plant is {plant!r}")
    out.mkdir(parents=True, exist_ok=True)
    written = [case.result.to_csv(out / "log.csv"), case.result.to_npz(out / "log.npz")]
    summary = dict(case.summary, controller=case.controller_note, config=case.config.source)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    written.append(out / "summary.json")
    if case.config.plant_type != CARTPOLE:
        return written + _signals_figure(case, out)
    written += plots.case_study_plots(
        case.result,
        out,
        lpf_hz=case.config.lpf_hz,
        disturbances=[disturbance(d) for d in case.config.disturbances],
        track_limit=case.config.plant.get("track_limit"),
    )
    if animate:
        length = case.config.plant.get("l", models.CartPoleParams().l)
        written.append(plots.animate(case.result, out / "cartpole.gif", length))
    return written


def _signals_figure(case: CaseRun, out: Path) -> list[Path]:
    if not (case.result.names and len(case.result.t)):
        return []
    rows = len(plots.unit_groups(case.result.names))
    fig = Figure(figsize=(10, 1.2 + 2.0 * rows), layout="constrained")
    plots.draw_signals(fig, case.result)
    title = f"{case.config.plant_type} plant, {case.result.stop}: {case.controller_note}"
    fig.suptitle(textwrap.fill(title, 120), fontsize="medium")
    fig.savefig(out / SIGNALS_FIGURE, dpi=plots.DPI)
    return [out / SIGNALS_FIGURE]

