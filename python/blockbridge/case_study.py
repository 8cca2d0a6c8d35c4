"""The case study end to end: a config -> a diagram -> a run -> logs, summary and plots."""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import _core, block_reference, design, models
from .block import Block
from .config import BLOCK_TYPES, CaseConfig, ConfigError
from .disturbances import force_step, impulse
from .result import Result
from .simulation import Simulation

CONTROLLER = "controller"


@dataclass(frozen=True)
class CaseRun:
    """A finished case-study run: the config, the result, its summary, and how the gains came about."""

    config: CaseConfig
    result: Result
    summary: dict[str, Any]
    controller_note: str


def build(config: CaseConfig) -> tuple[Simulation, str]:
    """The diagram of a config: plant -> controller -> [low-pass] -> plant."""
    plant = _core.CartPole(
        dt=config.dt,
        sensors={name: _core.Sensor(**s) for name, s in config.sensors.items()},
        disturbances=[_disturbance(d) for d in config.disturbances],
        **config.plant,
    )
    sim = Simulation(plant, dt=config.dt)
    controller, note = make_controller(config, models.params_of(plant))
    sim.add(controller)
    # With [[connections]] the config wires everything; the low-pass is there if it is wired.
    wired = {end.split(".")[0] for pair in config.connections for end in pair}
    wants_lpf = config.lpf_hz > 0 and (not config.connections or "low_pass" in wired)
    lpf = sim.add(_core.LowPass(config.lpf_hz, name="low_pass")) if wants_lpf else None
    for extra in config.blocks:
        sim.add(_extra_block(extra))
    if config.connections:
        _wire(sim, config.connections)  # the config wires everything itself
    else:
        for port in _inputs(controller):
            sim.connect(plant.output(port), controller.input(port))
        if lpf is not None:
            sim.connect(controller.output("force"), lpf.input("u"))
            sim.connect(lpf.output("y"), plant.input("force"))
        else:
            sim.connect(controller.output("force"), plant.input("force"))
    sim.log(controller.output("force"), "controller_force")
    for signal in config.log or ():
        sim.log(signal)
    return sim, note


def _extra_block(extra: Any) -> Any:
    cls = getattr(_core, BLOCK_TYPES[extra.type])
    try:
        return cls(name=extra.name, **extra.args)
    except TypeError as err:
        raise ConfigError(
            f"config [[blocks]] {extra.name!r} ({extra.type}): bad arguments {sorted(extra.args)}: "
            f"{str(err).splitlines()[0]}"
        ) from None


def _wire(sim: Simulation, connections: Any) -> None:
    by_name = {b.name: b for b in sim.blocks}
    for src, dst in connections:
        ends = []
        for text, kind in ((src, "output"), (dst, "input")):
            block_name, port = text.split(".")
            block = by_name.get(block_name)
            if block is None:
                raise ConfigError(
                    f"config [[connections]] {text!r}: no block {block_name!r} ({', '.join(by_name)})"
                )
            ends.append(getattr(block, kind)(port))
        sim.connect(ends[0], ends[1])


def make_controller(config: CaseConfig, params: models.CartPoleParams) -> tuple[Any, str]:
    """The controller block of a config, and a line saying where its gains came from."""
    factory, note = controller_factory(config, params)
    return factory(), note


def controller_factory(config: CaseConfig, params: models.CartPoleParams) -> tuple[Callable[[], Any], str]:
    """Makes fresh controller blocks of a config (gains designed once), and the note on them."""
    c = config.controller
    if c.type == "pid":
        if c.tune:
            tuned = design.tune_pid(params, n=c.n, lpf_hz=config.lpf_hz, **c.tune)
            gains = {"kp": tuned.kp, "ki": tuned.ki, "kd": tuned.kd}
            note = (
                f"PID tuned on the linear model for {c.tune}: kp={tuned.kp:.4g} ki={tuned.ki:.4g} "
                f"kd={tuned.kd:.4g} (linear-model peak |phi| {tuned.peak_phi:.4f} rad, "
                f"settling {tuned.settling_time:.2f} s)"
            )
        else:
            gains = {"kp": c.kp or 0.0, "ki": c.ki or 0.0, "kd": c.kd or 0.0}
            note = f"PID kp={gains['kp']:g} ki={gains['ki']:g} kd={gains['kd']:g}"
        limit = config.plant.get("force_limit", math.inf)
        options = {"n": c.n, "u_min": -limit, "u_max": limit, "sample_time": c.sample_time, **gains}
        return (lambda: _core.PID(name=CONTROLLER, **options)), note
    if c.type == "lqr":
        if c.k is not None:
            k, nbar, note = list(c.k), 0.0, f"state feedback K={list(c.k)}"
        else:
            lq = (
                design.lqr(params, np.diag(c.q), c.r)
                if c.sample_time is None
                else design.dlqr(params, np.diag(c.q), c.r, dt=c.sample_time)
            )
            k, nbar = [float(v) for v in lq.K], lq.nbar
            note = f"LQR for Q=diag{tuple(c.q)}, R={c.r}: K={[round(v, 4) for v in k]}"
        return (lambda: _core.StateFeedback(k, nbar=nbar, sample_time=c.sample_time, name=CONTROLLER)), note
    if c.type == "none":
        return (lambda: _core.Constant([0.0], name=CONTROLLER)), "no controller (zero force)"
    base = Path(config.source).parent if config.source != "<default>" else None
    return (lambda: _python_controller(c.type, c.args, base)), f"Python block {c.type}"


def run(config: CaseConfig, *, progress: bool = False) -> CaseRun:
    sim, note = build(config)
    start = time.perf_counter()
    try:
        result = sim.run(
            config.duration, realtime=config.realtime or None, progress=progress, log_every=config.log_every
        )
    except BaseException as err:
        # What ran is still a case run (summarized with the reason); the caller writes it.
        partial = getattr(err, "partial_result", None)
        if partial is not None:
            summary = summarize(config, partial, time.perf_counter() - start)
            err.partial_case = CaseRun(config, partial, summary, note)  # type: ignore[attr-defined]
        raise
    wall = time.perf_counter() - start
    return CaseRun(config, result, summarize(config, result, wall), note)


def summarize(config: CaseConfig, result: Result, wall_seconds: float) -> dict[str, Any]:
    """Settling after each disturbance, peaks, force RMS, steps, timing, why it stopped."""
    t, phi, force = result.t, result["phi"], result["force"]
    band = config.settle_band
    times = sorted(d.time for d in config.disturbances)
    settling = []
    for d in config.disturbances:
        # The window runs to the next disturbance (or the end of the run).
        end = next((x for x in times if x > d.time), math.inf)
        window = (t >= d.time) & (t < end)
        outside = window & (np.abs(phi) > band)
        last_outside = float(t[outside].max()) if outside.any() else d.time
        reached = bool(window.any())
        settled = reached and not (np.abs(phi[window][-1:]) > band).any()
        settling.append(
            {
                "time": d.time,
                "kind": d.kind,
                "at": d.at,
                "value": d.value,
                "settling_time": round(last_outside - d.time, 6) if settled else None,
                "reached": reached,
            }
        )
    simulated = float(t[-1]) if len(t) else 0.0
    return {
        "stop": result.stop,
        "reason": result.reason,
        "upright": result.stop == "completed" and bool(np.all(np.abs(phi) < math.pi / 2)),
        "settle_band_rad": band,
        "disturbances": settling,
        "peak_abs_phi_rad": float(np.abs(phi).max()) if len(phi) else 0.0,
        "peak_abs_x_m": float(np.abs(result["x"]).max()) if len(phi) else 0.0,
        "rms_force_n": float(np.sqrt(np.mean(force**2))) if len(force) else 0.0,
        "peak_abs_force_n": float(np.abs(force).max()) if len(force) else 0.0,
        "steps": result.steps,
        "wall_seconds": round(wall_seconds, 6),
        "real_time_factor": round(simulated / wall_seconds, 3) if wall_seconds > 0 else None,
        "realtime_overruns": result.metadata.get("overruns", 0),
        "realtime_worst_lateness_s": result.metadata.get("worst_lateness", 0.0),
    }


def write_outputs(case: CaseRun, out: Path, *, animate: bool = False) -> list[Path]:
    """log.csv, log.npz, summary.json, angle.png, actuator.png, cart.png [, cartpole.gif]."""
    from . import plots

    out.mkdir(parents=True, exist_ok=True)
    written = [case.result.to_csv(out / "log.csv"), case.result.to_npz(out / "log.npz")]
    summary = dict(case.summary, controller=case.controller_note, config=case.config.source)
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    written.append(out / "summary.json")
    written += plots.case_study_plots(case.result, out, lpf_hz=case.config.lpf_hz)
    if animate:
        length = case.config.plant.get("l", models.CartPoleParams().l)
        written.append(plots.animate(case.result, out / "cartpole.gif", length))
    return written


def _disturbance(d: Any) -> _core.Disturbance:
    if d.kind == "impulse":
        return impulse(d.time, d.value, at=d.at)
    return force_step(d.time, d.value, duration=d.duration, at=d.at)


def _inputs(block: Any) -> list[str]:
    if isinstance(block, Block):
        return list(block.input_widths)
    return [name for name, _, _ in block.inputs]


def _python_controller(reference: str, args: dict[str, Any], base: Path | None = None) -> Block:
    class_name = reference.rpartition(":")[2]
    try:
        cls = block_reference.load_class(reference, base)  # beside the config first
    except block_reference.BlockReferenceError as err:
        raise ConfigError(f"config [controller] type = {err}") from None
    if not issubclass(cls, Block):
        raise ConfigError(
            f"config [controller] type = {reference!r}: {class_name!r} is not a bb.Block subclass"
        )
    try:
        block = cls(**args)
    except TypeError as err:
        raise ConfigError(
            f"config [controller] args = {args!r}: {class_name} rejected them ({err})"
        ) from None
    if "force" not in block.output_widths:
        raise ConfigError(f"config [controller]: {class_name} has no 'force' output")
    return block
