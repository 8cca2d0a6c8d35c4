"""``blockbridge tune`` and ``blockbridge compare`` on a config of any plant (furuta, urdf).

The cart-pole's tuners design on its own models (``case_study``); any other plant is
designed on its linear model at the config's operating point (``models.linearize_plant``):
a PID on one measured state (``design.tune_pid``), an LQR with the config's weights, and
compared there with the ODE plant: the config's controller on the plant's linear model
(``linear_model_plant``) beside the plant itself (``bb.compare``), plus the plant's
nonlinear model where the package has one.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from . import design, mechanism_run, models, plants_registry, units
from .block_ports import input_names
from .comparison import Comparison, compare, nonlinear_model
from .config import CaseConfig, ConfigError
from .errors import ParameterError
from .linear_model_plant import disturbance_column, linear_model_plant
from .linearization import port_names
from .operating_point import OperatingPoint

PID_GOALS = ("peak_phi", "settling_time", "impulse")  # what tune_pid takes from the command line


def describe_point(point: OperatingPoint) -> str:
    """The operating point in words: "swing.q = 3.142, swing.qd = 0; swing.effort = 0"."""
    return f"{mechanism_run.point_values(point.x, 4)}; {mechanism_run.point_values(point.u, 4)}"


def default_output(plant: Any) -> str:
    """The state a PID measures by default: the actuated joint's position ("<joint>.q" for the
    input "<joint>.effort"), else the plant's first state."""
    states = [str(s) for s in plant.state_names]
    inputs = input_names(plant)
    joint = inputs[0].rpartition(".")[0] if len(inputs) == 1 else ""
    return f"{joint}.q" if joint and f"{joint}.q" in states else states[0]


def tune_pid(
    config: CaseConfig, *, output: str | None = None, goals: Mapping[str, float] | None = None
) -> str:
    """A PID on the config's plant at its operating point, in words (``blockbridge tune pid``).

    output: the measured state (default ``default_output``); goals: ``design.tune_pid``'s
    peak_phi (here: of the measured state's deviation), settling_time and impulse (at the
    plant's input), each defaulting to the tuner's."""
    plant = mechanism_run.make_plant(config)
    inputs = input_names(plant)
    if len(inputs) != 1:
        raise ConfigError(f"blockbridge tune pid: a PID drives one input; this plant has {inputs}")
    measured = default_output(plant) if output is None else output
    states = [str(s) for s in plant.state_names]
    if measured not in states:
        raise ConfigError(
            f"blockbridge tune pid: --output {measured!r} is not a state of the plant ({states})"
        )
    at = mechanism_run.operating_point(config, plant)
    chosen: dict[str, Any] = dict(goals or {})  # the goals tune_pid takes by keyword
    tuned = design.tune_pid(
        plant, at=at, output=measured, n=config.controller.n, lpf_hz=config.lpf_hz, **chosen
    )
    unit = _unit(plant, measured)
    named = {
        "peak_phi": f"peak |{measured} - {tuned.setpoint:.4g}| <= {{:g}}{unit}",
        "settling_time": "settling <= {:g} s",
    }
    wanted = (
        ", ".join(named[k].format(v) for k, v in chosen.items() if k in named) or "the tuner's default goals"
    )
    return (
        f"PID on {measured} tuned on the linear model at the operating point ({describe_point(at)}) "
        f"for {wanted} after {tuned.disturbance()}: kp={tuned.kp:.4g} ki={tuned.ki:.4g} kd={tuned.kd:.4g} "
        f"(setpoint {tuned.setpoint:.4g}{unit}); the linear model predicts peak |{measured} - setpoint| "
        f"{tuned.peak_phi:.4g}{unit}, settling {tuned.settling_time:.2f} s, peak |{tuned.actuated}| "
        f"{tuned.peak_force:.4g}; {tuned.margins.describe()}"
    )


def tune_cascade(
    config: CaseConfig, *, outer: str | None, inner: str | None, goals: Mapping[str, float]
) -> str:
    """A cascade on the config's plant at its operating point, in words (``blockbridge tune
    cascade``): the outer loop on `outer`, the inner on `inner` (default ``default_output``);
    goals: ``design.tune_cascade``'s impulse, force_limit (the input's bound), track_limit (the
    outer state's), settling_time."""
    plant = mechanism_run.make_plant(config)
    inner = default_output(plant) if inner is None else inner
    missing = [
        f"--{k.replace('_', '-')}" for k in ("impulse", "force_limit", "track_limit") if k not in goals
    ]
    if outer is None or missing:
        needed = (["--outer STATE"] if outer is None else []) + [f"{m} VALUE" for m in missing]
        raise ConfigError(
            f"blockbridge tune cascade on a {config.plant_type!r} plant: give {', '.join(needed)} (the outer "
            "loop's state, the impulse at the input, the input's and the outer state's bounds)"
        )
    at = mechanism_run.operating_point(config, plant)
    chosen: dict[str, Any] = dict(goals)  # the goals tune_cascade takes by keyword
    d = design.tune_cascade(
        plant, at=at, outer=outer, inner=inner, n=config.controller.n, lpf_hz=config.lpf_hz, **chosen
    )
    o, i = d.outer, d.inner
    u_unit, o_unit, i_unit = (_unit(plant, name) for name in (d.actuated, outer, inner))
    return (
        f"cascade tuned on the linear model at the operating point ({describe_point(at)}) for "
        f"{d.disturbance()} within +-{d.force_limit:g}{u_unit} ({d.actuated}) and "
        f"+-{d.track_limit:g}{o_unit} ({outer}): outer loop on {outer} kp={o.kp:.4g} kd={o.kd:.4g} -> "
        f"inner PID on {inner} kp={i.kp:.4g} "
        f"ki={i.ki:.4g} kd={i.kd:.4g} (derivative on measurement); the linear model predicts peak "
        f"|{inner}| {d.peak_phi:.3g}{i_unit}, peak |{outer} - {d.setpoint:.4g}| {d.peak_x:.3g}{o_unit}, "
        f"peak |{d.actuated}| {d.peak_force:.3g}{u_unit}, settling {d.settling_time:.2f} s; "
        f"{d.margins.describe()}"
    )


def tune_lqr(config: CaseConfig) -> list[str]:
    """An LQR on the config's plant at its operating point, in words (``blockbridge tune lqr``):
    Q = diag(config q) when it has one weight per state, else the identity; R = config r."""
    plant = mechanism_run.make_plant(config)
    at = mechanism_run.operating_point(config, plant)
    system = models.linearize_plant(plant, at.state().tolist(), at.input().tolist())
    states = list(port_names(system, "states"))
    q = list(config.controller.q)
    if len(q) != len(states):
        q = [1.0] * len(states)  # the cart-pole's weights do not fit: one per state, the identity
    try:
        lq = design.lqr(system, np.diag(q), config.controller.r)
    except (ValueError, np.linalg.LinAlgError) as err:
        raise ConfigError(f"blockbridge tune lqr: no LQR for this plant's linear model ({err})") from None
    return [
        f"LQR on the linear model at the operating point ({describe_point(at)}) for "
        f"Q = diag{tuple(q)}, R = {config.controller.r:g}: K = {np.round(np.asarray(lq.K), 4)} on {states}",
        f"  closed-loop poles: {np.round(lq.closed_loop_poles, 3)}",
    ]


def compare_config(config: CaseConfig) -> tuple[Comparison, str, list[str]]:
    """The config's controller on the plant's linear model at the operating point, its
    nonlinear model where one exists, and the ODE plant: the comparison, the controller's
    note, and notes on what the models leave out.

    The config's disturbances act on every run: on the linear model through their input
    columns, measured on the plant (``linear_model_plant.disturbance_column``)."""
    pipeline = plants_registry.pipeline(config.plant_type)
    make, note = pipeline.design_controller(config)
    plant = mechanism_run.make_plant(config)
    at = mechanism_run.operating_point(config, plant)
    kind = plants_registry.recipe(config.plant_type)

    def bare(disturbances: list[Any]) -> Any:  # the plant with these disturbances, exact sensors
        return kind.make(dict(config.plant), config.dt, {}, disturbances)

    scheduled = list(getattr(plant, "disturbances", []) or [])
    columns = [(d, disturbance_column(bare, d)) for d in scheduled]
    linear = linear_model_plant(bare([]), at, disturbances=columns)
    notes = [f"the linear model is at the operating point {describe_point(at)}"]
    if columns:
        notes.append(
            "the disturbances enter the linear model through their input columns at the initial pose"
        )
    model = nonlinear_model(bare(scheduled))  # the ODE run's disturbances, exact sensors
    plants: dict[str, Any] = {"linear": linear, **({"nonlinear": model} if model is not None else {})}
    try:
        runs = compare(
            make,
            plants={**plants, "ode": lambda: mechanism_run.make_plant(config)},
            duration=config.duration,
            lpf_hz=config.lpf_hz or None,
        )
    except ParameterError as err:
        raise ConfigError(f"blockbridge compare: {err}") from None
    return runs, note, notes


def state_signals(runs: Comparison) -> list[str]:
    """The states (the linear model's outputs) every run logged, in the plant's order."""
    states = runs.results["linear"].names if "linear" in runs.results else []
    return [name for name in states if all(name in r for r in runs.results.values())]


def _unit(plant: Any, state: str) -> str:
    unit = units.unit_of(state)
    return f" {unit}" if unit else ""
