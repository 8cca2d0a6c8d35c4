"""The goal a config's run is judged against (blockbridge.verdict), and the judgement itself.

``[goal]`` names it: ``state = { name = value, ... }`` (only the states named are judged),
``tolerance`` (one number for every judged state, or ``{ name = value }``; a state left out
takes ``[run] settle_band``) and ``hold`` (s; default the last tenth of the run). Without
``state`` (or without ``[goal]``) the goal is the controller's operating point
(``default_goal``): every state at x*. A run without a controller (``type = "none"``) and
without ``[goal]`` has no goal: nothing to judge. Both pipelines' summaries carry the verdict
(``judge``) as their ``goal`` section.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from . import plants_registry
from .config import CaseConfig
from .errors import ConfigError
from .result import Result
from .verdict import Goal, Verdict, assess, input_limits

OPERATING_POINT = "the controller's operating point"
GOAL_TABLE = "[goal]"
# On the cart-pole the angle PID holds the pendulum, not the cart ("this loop does not hold
# the cart"): its operating point judges the pendulum's angle and rate only.
ANGLE_ONLY = {"pid": ("phi", "phi_dot")}
# The controllers whose operating point the config knows (the rest: "none", a Python block).
BUILT_IN = ("pid", "cascade", "lqr", "mpc")


# (config, plant) -> the config's operating point (an object with ``x``: state name -> x*)
Resolve = Callable[[CaseConfig, Any], Any]


def default_goal(config: CaseConfig, plant: Any, operating_point: Resolve) -> Goal | None:
    """The goal of a run without [goal] state: the controller's operating point, every state
    at x* (the cart-pole's angle PID: phi and phi_dot), within [run] settle_band; None for a
    run with no controller (type "none") or a Python block: what a Python block is for is its
    own (its setpoints are not the config's), so [goal] names it."""
    if config.controller.type not in BUILT_IN:
        return None
    point = operating_point(config, plant)
    x = dict(point.x)
    if plants_registry.recipe(config.plant_type).cartpole_model and config.controller.type in ANGLE_ONLY:
        x = {k: v for k, v in x.items() if k in ANGLE_ONLY[config.controller.type]}
    return Goal.of(x, config.settle_band, source=OPERATING_POINT)


def goal_of(config: CaseConfig, plant: Any, operating_point: Resolve) -> Goal | None:
    """The goal the config's run is judged against ([goal], else ``default_goal``); a
    ConfigError for a [goal] naming a state the plant does not have."""
    spec = config.goal
    states = list(plant.state_names)
    if spec is None:
        return default_goal(config, plant, operating_point)
    if spec.state is not None:
        unknown = [s for s in spec.state if s not in states]
        if unknown:
            raise ConfigError(
                f"config [goal] state: {unknown[0]!r} is not a state of this plant (states: "
                f"{', '.join(states)})"
            )
        target: Mapping[str, float] = spec.state
        source = GOAL_TABLE
    else:
        base = default_goal(config, plant, operating_point)
        if base is None:
            raise ConfigError(
                "config [goal]: without a built-in controller (pid, cascade, lqr, mpc) there is no operating "
                "point to aim at; name the "
                f"target: state = {{ {states[0]} = ... }}"
            )
        target, source = base.state, OPERATING_POINT
    tolerance = spec.tolerance if spec.tolerance is not None else config.settle_band
    try:
        return Goal.of(target, tolerance, spec.hold, source, default_tolerance=config.settle_band)
    except ValueError as err:
        raise ConfigError(f"config [goal] {err}") from None


def limits_of(config: CaseConfig, plant: Any) -> dict[str, float]:
    """The plant's input limits (verdict.input_limits), with the config's [plant]
    effort_limits (joint = N or N m) over a URDF's own."""
    limits = input_limits(plant)
    for joint, value in dict(config.plant.get("effort_limits") or {}).items():
        name = f"{joint}.effort"
        if name in limits:
            limits[name] = float(value) if value > 0 else math.inf
    return limits


def judge(config: CaseConfig, plant: Any, result: Result, operating_point: Resolve) -> Verdict:
    """The verdict of the config's run `result` on `plant` (a plant like the run's, for its
    names, operating point and limits)."""
    goal = goal_of(config, plant, operating_point)
    none = config.controller.type == "none"
    why = (
        "no controller and no [goal]"
        if none
        else "a Python controller and no [goal] (its own setpoints are not the config's: name them in [goal])"
    )
    return assess(
        result,
        goal,
        list(plant.state_names),
        limits_of(config, plant),
        duration=config.duration,
        no_goal=why,
    )


def summary_section(
    config: CaseConfig, plant: Any, result: Result, operating_point: Resolve
) -> dict[str, Any]:
    """The summary's ``goal`` section: the verdict and its figures (JSON-ready)."""
    return _plain(judge(config, plant, result, operating_point).as_dict())


def _plain(value: Any) -> Any:
    """JSON-ready: an infinite or NaN float as None, numpy scalars as Python's."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
