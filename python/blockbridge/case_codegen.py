"""The C module of a config's controller: ``blockbridge codegen CONFIG --out DIR``."""

from __future__ import annotations

from pathlib import Path

from . import case_study, codegen
from .config import CaseConfig


def controller_composition(config: CaseConfig) -> codegen.Composition:
    """The config's controller (designed as ``blockbridge run`` designs it) as a composition: a
    cascade's position loop feeding the angle loop's setpoint, or the one controller block."""
    factory, _ = case_study.design_controller(config)
    controller = factory()
    if isinstance(controller, tuple):  # a cascade, wired as case_study.build wires it
        outer, inner = controller
        return codegen.Composition([outer, inner], [(outer.output("phi_ref"), inner.input("setpoint"))])
    return codegen.Composition([controller])


def generate_config(
    config: CaseConfig, out_dir: str | Path, name: str = case_study.CONTROLLER, precision: str = "double"
) -> Path:
    """Writes the C module of the config's controller, at the config's base step where its
    blocks have no sample time of their own; returns the folder."""
    return codegen.generate(controller_composition(config), out_dir, name, precision, dt=config.dt)
