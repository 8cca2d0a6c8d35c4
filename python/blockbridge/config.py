"""Case-study configuration (TOML): read, validated key by key, never evaluated.

A config file overrides the built-in case study (``blockbridge config
--default``): [run], [plant] and [actuator] key by key, [controller] and
[[disturbances]] as a whole. Each table is checked by its pydantic model in
config_schema (which also gives the config's JSON Schema); every error names
the section, the key, the value and what was expected (config_messages);
unknown keys are errors. A Python controller is
imported only when the config names it explicitly, as
``"package.module:ClassName"`` or ``"path/to/file.py:ClassName"`` (both
found beside the config file first); ``code_references`` says which code that
runs, and the command's ``--no-code`` refuses it.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from pydantic import TypeAdapter, ValidationError

from . import block_reference, plants_registry
from . import config_schema as schema
from ._core import REALTIME_MAX, REALTIME_MIN  # noqa: F401 (part of this module's interface)
from .config_messages import config_error
from .config_schema import (  # noqa: F401 (part of this module's interface)
    BLOCK_TYPES,
    CARTPOLE_CONTROLLERS,
    CARTPOLE_SENSORS,
    CONTROLLER_TYPES,
    LOG_EVERY_MAX,
    MPC_HORIZON_MAX,
    MPC_KEYS,
    MPC_MAX_ITER_MAX,
    PLANT_SCHEMA,
    SEED_MAX,
    SUBSTEPS_MAX,
    TUNE_GOALS,
)
from .errors import ConfigError
from .settling import SETTLE_BAND_RAD

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib


@dataclass(frozen=True)
class Disturbance:
    kind: str  # "impulse" | "force"
    at: str  # "tip" | "cart"
    time: float
    value: float
    duration: float = math.inf


@dataclass(frozen=True)
class Controller:
    type: str = "pid"  # pid | cascade | lqr | mpc | none | "package.module:ClassName"
    kp: float | None = None
    ki: float | None = None
    kd: float | None = None
    n: float = 100.0
    b: float = 1.0  # PID setpoint weights (bb.blocks.PID)
    c: float = 1.0
    tune: dict[str, Any] = field(default_factory=dict)  # design goals; "disturbance": "cart" | "tip"
    q: tuple[float, ...] = schema.CASE_STUDY_Q
    r: float = 1.0
    k: tuple[float, ...] | None = None
    sample_time: float | None = None
    args: dict[str, Any] = field(default_factory=dict)
    mpc: MpcOptions | None = None  # type = "mpc": design.mpc's keywords (q, r, sample_time above)
    # type = "lqr" | "mpc": the operating point's fixed values (None: the plant type's default)
    # and per state a setpoint (a number) or a signal (a table: config_schema.ReferenceSignal)
    at: dict[str, float] | None = None
    reference: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class MpcOptions:
    """[controller] type = "mpc": design.mpc's arguments besides Q (q), R (r) and dt (sample_time).

    None: design.mpc's default (QN the Riccati solution; u bounds the rig's force limit on the
    cart-pole, none elsewhere; no state bounds; OSQP's iteration cap of blockbridge.mpc)."""

    horizon: int
    qn: tuple[float, ...] | None = None
    u_min: float | None = None
    u_max: float | None = None
    x_min: tuple[float, ...] | None = None
    x_max: tuple[float, ...] | None = None
    soft_state: bool = True
    slack_weight: float | None = None
    max_iter: int | None = None


@dataclass(frozen=True)
class ExtraBlock:
    """A built-in block added by [[blocks]]: its type, name and constructor arguments."""

    type: str
    name: str
    args: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class GoalSpec:
    """[goal]: what the run is judged against (blockbridge.goal). None: not given (the
    state: the controller's operating point; the tolerance: [run] settle_band; the hold: the
    last tenth of the run)."""

    state: dict[str, float] | None = None
    tolerance: float | dict[str, float] | None = None
    hold: float | None = None


@dataclass(frozen=True)
class CaseConfig:
    duration: float = 10.0
    dt: float = 1e-3
    settle_band: float = SETTLE_BAND_RAD
    realtime: float = 0.0
    log_every: int = 1  # log every n-th step
    plant_type: str = plants_registry.DEFAULT  # [plant] type (plants_registry)
    plant: dict[str, Any] = field(default_factory=dict)
    sensors: dict[str, dict[str, float]] = field(default_factory=dict)
    controller: Controller = field(default_factory=Controller)
    lpf_hz: float = 0.0
    disturbances: tuple[Disturbance, ...] = ()
    log: tuple[str, ...] | None = None  # None: the plant outputs, the forces
    blocks: tuple[ExtraBlock, ...] = ()
    connections: tuple[tuple[str, str], ...] = ()  # (from "block.port", to "block.port")
    source: str = "<default>"
    goal: GoalSpec | None = None  # [goal]; None: the controller's operating point


PLANT_NUMBERS = tuple(PLANT_SCHEMA)


def default_text() -> str:
    """The built-in case study as TOML (what ``blockbridge config --default`` prints)."""
    return resources.files("blockbridge").joinpath("case_study.toml").read_text()


def load(path: str | Path | None = None) -> CaseConfig:
    """Reads and validates a config file; None: the built-in case study."""
    if path is None:
        return parse(tomllib.loads(default_text()), "<default>")
    data = read_toml(path)
    return parse(document(data), str(path))


def read_toml(path: str | Path) -> dict[str, Any]:
    """A config file's TOML document as written (not yet laid over the case study)."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise ConfigError(f"config {str(path)!r}: cannot read it ({err.strerror})") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as err:
        raise ConfigError(
            f"config {str(path)!r}: not a TOML text file (byte 0x{raw[err.start]:02x} at offset {err.start} "
            "is not UTF-8)"
        ) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ConfigError(f"config {str(path)!r}: not valid TOML: {err}") from None
    except RecursionError:  # tomllib parses nested arrays and inline tables recursively
        raise ConfigError(
            f"config {str(path)!r}: nested too deeply to read ({_deepest_nesting(text)}); a config "
            "needs a few levels at most"
        ) from None


def _deepest_nesting(text: str) -> str:
    """Where `text` nests its arrays and inline tables deepest: "N levels at line L, column C"
    (brackets in strings and comments aside)."""
    depth = deepest = 0
    where = (1, 1)
    for number, line in enumerate(text.splitlines(), 1):
        quote = ""
        for column, char in enumerate(line, 1):
            if quote:
                quote = "" if char == quote else quote  # (an escaped quote ends it early: a guess is enough)
            elif char in "\"'":
                quote = char
            elif char == "#":
                break
            elif char in "[{":
                depth += 1
                if depth > deepest:
                    deepest, where = depth, (number, column)
            elif char in "]}":
                depth = max(0, depth - 1)
    return f"{deepest} levels of brackets at line {where[0]}, column {where[1]}"


def document(data: dict[str, Any]) -> dict[str, Any]:
    """What a config file's document means in full: laid over the case study (or, for another
    plant type, over its [run]); `parse` validates the result."""
    return overlay(_base_for(data), data)


def _base_for(data: dict[str, Any]) -> dict[str, Any]:
    """What a config file overrides: the case study for the cart-pole; for another plant type
    only its [run] (the case study's plant, controller, actuator and taps are the cart-pole's)."""
    base = tomllib.loads(default_text())
    plant = data.get("plant")
    name = plant.get("type", plants_registry.DEFAULT) if isinstance(plant, dict) else plants_registry.DEFAULT
    recipe = plants_registry.REGISTRY.get(name) if isinstance(name, str) else None  # unknown: parse says so
    return base if recipe is not None and recipe.cartpole_model else {"run": base["run"]}


def overlay(base: dict[str, Any], override: dict[str, Any]) -> dict[str, Any]:
    """`override` on top of `base`: tables merge key by key, except [controller]
    and arrays, which replace."""
    merged = dict(base)
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(base.get(key), dict) and key != "controller":
            merged[key] = {**base[key], **value}
        else:
            merged[key] = value
    return merged


def parse(data: dict[str, Any], source: str = "<config>") -> CaseConfig:
    """Validates a parsed TOML document, table by table (config_schema's models)."""
    # [sweep] is blockbridge.sweep's (validated there); a run of the file runs its base case.
    unknown = sorted(set(data) - set(schema.SECTIONS))
    if unknown:
        known = ", ".join(sorted(schema.SECTIONS))
        raise ConfigError(f"config top level: unknown key {unknown[0]!r} (known: {known})")
    run = _check(schema.RunTable, data.get("run", {}), "run")
    plant_table = data.get("plant", {})
    kind = plants_registry.plant_type(
        plant_table.get("type", plants_registry.DEFAULT)
        if isinstance(plant_table, dict)
        else plants_registry.DEFAULT
    )
    cartpole = kind.cartpole_model
    plant = _check(schema.plant_table(kind), plant_table, "plant", base=config_folder(source))
    context = {"cartpole": cartpole, "states": 4 if cartpole else None}  # another plant's: checked when built
    disturbances = _check(
        list[schema.DisturbanceTable], data.get("disturbances", []), "disturbances", **context
    )
    return CaseConfig(
        duration=run.duration,
        dt=run.dt,
        settle_band=run.settle_band,
        realtime=run.realtime,
        log_every=run.log_every,
        plant_type=kind.name,
        plant={key: _given(plant, key) for key in plant_table if key not in ("type", "sensors")},
        sensors=_sensors(plant.sensors, plant_table.get("sensors", {})),
        controller=_controller(data.get("controller", {}), context),
        lpf_hz=_check(schema.ActuatorTable, data.get("actuator", {}), "actuator").lpf_hz,
        disturbances=tuple(Disturbance(d.kind, d.at, d.time, d.value, d.duration) for d in disturbances),
        log=tuple(run.log) if run.log is not None else None,
        blocks=tuple(
            ExtraBlock(b.type, b.name, dict(b.model_extra or {}))
            for b in _check(list[schema.BlockTable], data.get("blocks", []), "blocks")
        ),
        connections=tuple(
            (c.from_, c.to)
            for c in _check(list[schema.ConnectionTable], data.get("connections", []), "connections")
        ),
        source=source,
        goal=_goal(data.get("goal")),
    )


def _goal(table: Any) -> GoalSpec | None:
    """[goal], validated (its state names are checked against the plant when it is built)."""
    if table is None:
        return None
    goal = _check(schema.GoalTable, table, "goal")
    tolerance = dict(goal.tolerance) if isinstance(goal.tolerance, dict) else goal.tolerance
    return GoalSpec(dict(goal.state) if goal.state is not None else None, tolerance, goal.hold)


def _check(model: Any, value: Any, section: str, **context: Any) -> Any:
    """`value` (the table or array `section`) validated by `model`; a ConfigError otherwise."""
    try:
        return _adapter(model).validate_python(value, context=context)
    except ValidationError as err:
        raise config_error(err, (section,), model) from None


_ADAPTERS: dict[Any, TypeAdapter[Any]] = {}


def _adapter(model: Any) -> TypeAdapter[Any]:
    """One TypeAdapter per model (building one compiles its validator)."""
    if model not in _ADAPTERS:
        _ADAPTERS[model] = TypeAdapter(model)
    return _ADAPTERS[model]


def _given(table: schema.Table, key: str) -> Any:
    """A key the file gives, as validated (a plant's own numbers are the table's extras)."""
    extra = table.model_extra or {}
    return extra[key] if key in extra else getattr(table, key)


def _sensors(sensors: Any, given: Any) -> dict[str, dict[str, float]]:
    """[plant.sensors]: the outputs the file gives, each with noise_std and quantum."""
    if sensors is None:
        return {}
    tables = sensors if isinstance(sensors, dict) else {name: getattr(sensors, name) for name in given}
    return {name: tables[name].model_dump() for name in given}


def _controller(c: Any, context: dict[str, Any]) -> Controller:
    """[controller]: its type picks the table (config_schema.CONTROLLERS, or a Python block)."""
    if not isinstance(c, dict):
        raise ConfigError(f"config [controller] = {c!r}: expected a table")
    cartpole = context["cartpole"]
    kind = c.get("type", "pid" if cartpole else "none")
    if not isinstance(kind, str) or not (kind in CONTROLLER_TYPES or is_reference(kind)):
        raise ConfigError(
            f"config [controller] type = {kind!r}: expected 'pid', 'cascade', 'lqr', 'mpc', 'none' or a "
            "Python block as 'package.module:ClassName' or 'path/to/file.py:ClassName'"
        )
    if not cartpole and kind in CARTPOLE_CONTROLLERS:
        raise ConfigError(
            f"config [controller] type = {kind!r} is the cart-pole's (designed on its model); for another "
            "plant use 'lqr' or 'mpc' (on its numerical linearization), 'none' or a Python block"
        )
    tune = c.get("tune")
    if isinstance(tune, dict) and "at" in tune:  # the key's old name: at names the operating point now
        raise ConfigError(
            f"config [controller.tune] at = {tune['at']!r}: the key is now disturbance (where the impulse "
            f"acts): write disturbance = {tune['at']!r}; at names the operating point, [controller] at"
        )
    table = _check(
        schema.CONTROLLERS.get(kind, schema.PythonController), {**c, "type": kind}, "controller", **context
    )
    sample_time = table.sample_time or None
    q = tuple(table.q) if getattr(table, "q", None) is not None else (Controller.q if cartpole else ())
    if isinstance(table, schema.PidController):
        return Controller(
            type=kind,
            kp=table.kp,
            ki=table.ki,
            kd=table.kd,
            n=table.n,
            b=table.b,
            c=table.c,
            tune=table.tune.model_dump(exclude_unset=True) if table.tune is not None else {},
            sample_time=sample_time,
        )
    if isinstance(table, schema.CascadeController):
        goals = table.tune.model_dump(exclude_unset=True) if table.tune is not None else {}
        return Controller(type=kind, n=table.n, tune=goals, sample_time=sample_time)
    if isinstance(table, schema.LqrController):
        k = tuple(table.k) if table.k is not None else None
        return Controller(
            type=kind, q=q, r=table.r, k=k, sample_time=sample_time, **_operating_point_keys(table)
        )
    if isinstance(table, schema.MpcController):
        vectors = {
            key: tuple(getattr(table, key)) if getattr(table, key) is not None else None
            for key in ("qn", "x_min", "x_max")
        }
        options = MpcOptions(
            horizon=table.horizon,
            u_min=table.u_min,
            u_max=table.u_max,
            soft_state=table.soft_state,
            slack_weight=table.slack_weight,
            max_iter=table.max_iter,
            **vectors,
        )
        return Controller(
            type=kind, q=q, r=table.r, sample_time=sample_time, mpc=options, **_operating_point_keys(table)
        )
    args = dict(table.args) if isinstance(table, schema.PythonController) else {}
    return Controller(type=kind, args=args, sample_time=sample_time)


def _operating_point_keys(table: schema.LqrController | schema.MpcController) -> dict[str, Any]:
    """[controller] at and reference as Controller's: plain numbers, a signal as its table."""
    reference = {
        name: value if isinstance(value, float | int) else value.model_dump(exclude_none=True)
        for name, value in (table.reference or {}).items()
    }
    return {"at": None if table.at is None else dict(table.at), "reference": reference}


# -- checks --------------------------------------------------------------------
def code_references(cfg: CaseConfig) -> list[str]:
    """The Python code running `cfg` would load, one line each: where the config names it and what
    loading it runs (block_reference.describe). Empty for a config of built-in types only."""
    kind = cfg.controller.type
    if not is_reference(kind):
        return []
    return [f"[controller] type = {kind!r} {block_reference.describe(kind, config_folder(cfg.source))}"]


def config_folder(source: str) -> Path | None:
    """The folder of a config file (None for the built-in case study): relative paths start there."""
    return Path(source).parent if source not in ("<default>", "<config>") else None


def is_reference(text: str) -> bool:
    """'package.module:ClassName' or 'path/to/file.py:ClassName' (the transport's forms)."""
    target, sep, name = text.rpartition(":")
    if not sep or not name.isidentifier():
        return False
    if target.endswith(".py"):
        return len(target) > 3
    return bool(target) and all(p.isidentifier() for p in target.split("."))
