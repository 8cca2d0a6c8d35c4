"""Case-study configuration (TOML): read, validated key by key, never evaluated.

A config file overrides the built-in case study (``blockbridge config
--default``): [run], [plant] and [actuator] key by key, [controller] and
[[disturbances]] as a whole. Every error names the section, the key, the
value and what was expected; unknown keys are errors. A Python controller is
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

from . import block_reference, plants_registry
from ._core import REALTIME_MAX, REALTIME_MIN, cartpole_schema
from .errors import ConfigError
from .settling import SETTLE_BAND_RAD

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

_NUMBER = "a number"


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
    tune: dict[str, Any] = field(default_factory=dict)  # design goals; "at" is "cart" | "tip"
    q: tuple[float, ...] = (5000.0, 0.0, 100.0, 0.0)
    r: float = 1.0
    k: tuple[float, ...] | None = None
    sample_time: float | None = None
    args: dict[str, Any] = field(default_factory=dict)
    mpc: MpcOptions | None = None  # type = "mpc": design.mpc's keywords (q, r, sample_time above)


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


# [[blocks]] types -> the native block class names in blockbridge.blocks.
BLOCK_TYPES = {
    "pid": "PID",
    "state_feedback": "StateFeedback",
    "state_space": "StateSpace",
    "low_pass": "LowPass",
    "saturation": "Saturation",
    "gain": "Gain",
    "sum": "Sum",
    "constant": "Constant",
    "step": "Step",
    "pulse": "Pulse",
    "sine": "Sine",
}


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


# The cart-pole's numeric keywords and their ranges, from the C++ schema
# (bb/presets/cartpole/cartpole_schema.hpp; dt belongs to [run]).
PLANT_SCHEMA: dict[str, dict[str, Any]] = {f["name"]: f for f in cartpole_schema() if f["name"] != "dt"}
PLANT_NUMBERS = tuple(PLANT_SCHEMA)
LOG_EVERY_MAX = 2**63 - 1  # an int64 in the engine
SEED_MAX = 2**64 - 1  # the plant's seed is a uint64
SUBSTEPS_MAX = 2**31 - 1  # an int in the plant
CARTPOLE_SENSORS = ("x", "x_dot", "phi", "phi_dot")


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
    kind = plant.get("type", plants_registry.DEFAULT) if isinstance(plant, dict) else plants_registry.DEFAULT
    return base if kind == plants_registry.DEFAULT else {"run": base["run"]}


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
    """Validates a parsed TOML document."""
    # [sweep] is blockbridge.sweep's (validated there); a run of the file runs its base case.
    sections = {"run", "plant", "controller", "actuator", "disturbances", "blocks", "connections", "sweep"}
    _only(data, "", sections)
    run = _table(data, "run")
    _only(run, "run", {"duration", "dt", "settle_band", "realtime", "log", "log_every"})
    plant = _table(data, "plant")
    kind = plants_registry.plant_type(plant.get("type", plants_registry.DEFAULT))
    cartpole = kind.name == plants_registry.DEFAULT
    base = Path(source).parent if source not in ("<default>", "<config>") else None
    actuator = _table(data, "actuator")
    _only(actuator, "actuator", {"lpf_hz"})
    duration, dt = _run_length(run)
    return CaseConfig(
        duration=duration,
        dt=dt,
        settle_band=_number(run, "run", "settle_band", SETTLE_BAND_RAD, positive=True),
        realtime=_realtime(run),
        log_every=_log_every(run),
        plant_type=kind.name,
        plant=_plant(kind, plant, base),
        sensors=_sensors(plant.get("sensors", {}), CARTPOLE_SENSORS if cartpole else None),
        controller=_controller(_table(data, "controller"), cartpole),
        lpf_hz=_number(actuator, "actuator", "lpf_hz", 0.0, minimum=0.0),
        disturbances=tuple(_disturbance(d, i, cartpole) for i, d in enumerate(_list(data, "disturbances"))),
        log=_strings(run, "run", "log") if "log" in run else None,
        blocks=tuple(_block(b, i) for i, b in enumerate(_list(data, "blocks"))),
        connections=tuple(_connection(c, i) for i, c in enumerate(_list(data, "connections"))),
        source=source,
    )


def _realtime(run: dict[str, Any]) -> float:
    """[run] realtime: 0 (unpaced) or a factor within the engine's [REALTIME_MIN, REALTIME_MAX]."""
    factor = _number(run, "run", "realtime", 0.0, minimum=0.0)
    if factor != 0.0 and not REALTIME_MIN <= factor <= REALTIME_MAX:
        raise ConfigError(
            f"config [run] realtime = {factor!r}: expected a factor between {REALTIME_MIN:g} and "
            f"{REALTIME_MAX:g} (simulated s per wall s), or 0: unpaced"
        )
    return factor


def _log_every(run: dict[str, Any]) -> int:
    if "log_every" not in run:
        return 1
    return _integer(run, "run", "log_every", minimum=1, maximum=LOG_EVERY_MAX)


def _run_length(run: dict[str, Any]) -> tuple[float, float]:
    """duration and dt; a run is round(duration / dt) + 1 steps, so a duration
    that is not a whole number of steps is an error, not a silent rounding."""
    duration = _number(run, "run", "duration", 10.0, minimum=0.0)
    dt = _number(run, "run", "dt", 1e-3, positive=True)
    if not math.isfinite(duration) or not math.isfinite(dt):
        key, value = ("duration", duration) if not math.isfinite(duration) else ("dt", dt)
        raise ConfigError(f"config [run] {key} = {value!r}: expected a finite number of seconds")
    steps = duration / dt
    if abs(steps - round(steps)) > 1e-9 * max(1.0, steps):
        raise ConfigError(
            f"config [run] duration = {duration!r}: is {steps:.6g} steps of dt = {dt!r} s; expected a whole "
            f"number of steps (e.g. duration = {round(steps) * dt:.6g})"
        )
    return duration, dt


# -- sections ------------------------------------------------------------------
def _plant(kind: plants_registry.PlantType, plant: dict[str, Any], base: Path | None) -> dict[str, Any]:
    """The plant's keywords from [plant], each checked by its type's rule (plants_registry)."""
    if not kind.open_numbers:
        _only(plant, "plant", {*kind.keys, "type", "sensors"})
    for key in plants_registry.REQUIRED.get(kind.name, ()):
        if key not in plant:
            raise ConfigError(f"config [plant] (type = {kind.name!r}): needs {key} = ...")
    return {
        key: _plant_value(plant, key, kind.keys.get(key, "number"), base)
        for key in plant
        if key not in ("type", "sensors")
    }


def _plant_value(plant: dict[str, Any], key: str, rule: str, base: Path | None) -> Any:
    value = plant[key]
    if rule == "count":
        return _integer(plant, "plant", key, minimum=1, maximum=SUBSTEPS_MAX)
    if rule == "seed":
        return _integer(plant, "plant", key, minimum=0, maximum=SEED_MAX)
    if rule == "path":
        if not isinstance(value, str) or not value:
            raise ConfigError(f"config [plant] {key} = {value!r}: expected the path of a file")
        path = Path(value)
        path = path if path.is_absolute() or base is None else base / path
        if not path.is_file():
            raise ConfigError(
                f"config [plant] {key} = {value!r}: no such file {str(path)!r} (a relative path is "
                "relative to the config file's folder)"
            )
        return path
    if rule == "names":
        if not isinstance(value, list) or not all(isinstance(v, str) and v for v in value):
            raise ConfigError(f"config [plant] {key} = {value!r}: expected a list of names")
        return list(value)
    if rule == "joint_values":
        if not isinstance(value, dict):
            raise ConfigError(f"config [plant] {key} = {value!r}: expected a table of joint = value")
        return {joint: _number(value, f"plant.{key}", joint, 0.0) for joint in value}
    if rule == "bounds":
        if not isinstance(value, dict):
            raise ConfigError(
                f"config [plant] {key} = {value!r}: expected a table of name = bound or [low, high]"
            )
        return {name: _bound(f"plant.{key}", name, bound) for name, bound in value.items()}
    if rule == "vector":
        if isinstance(value, list):
            if len(value) != 3:
                raise ConfigError(f"config [plant] {key} = {value!r}: expected a number or 3 numbers")
            return list(_vector(plant, "plant", key, 3))
        return _number(plant, "plant", key, 0.0)
    if rule == "cartpole_schema":
        return _plant_number(plant, key)
    return _number(
        plant, "plant", key, 0.0, positive=rule == "positive", minimum=0.0 if rule == "non_negative" else None
    )


def _bound(section: str, name: str, bound: Any) -> float | tuple[float, float]:
    """A stop: |signal| <= bound, or low <= signal <= high."""
    if isinstance(bound, list):
        low, high = _vector({name: bound}, section, name, 2)
        if not low < high:
            raise ConfigError(f"config [{section}] {name} = {bound!r}: expected [low, high] with low < high")
        return low, high
    return _number({name: bound}, section, name, 0.0, positive=True)


def _plant_number(plant: dict[str, Any], key: str) -> float:
    """A [plant] number within the schema's range (the initial state: finite; the plant
    checks it against its divergence bound)."""
    spec = PLANT_SCHEMA[key]
    value = _number(plant, "plant", key, 0.0)
    low, high, unit = spec["min"], spec["max"], spec["unit"]
    above = value > low if spec["min_open"] else value >= low
    if math.isinf(low) and math.isinf(high):
        if not math.isfinite(value):
            raise ConfigError(f"config [plant] {key} = {value!r}: expected a finite value, {unit}")
    elif not (above and value <= high):
        if math.isinf(high):
            expected = f"a value {'>' if spec['min_open'] else '>='} {low:g} {unit} (inf: none)"
        else:
            expected = f"a value in {'(' if spec['min_open'] else '['}{low:g}, {high:g}] {unit}"
        raise ConfigError(f"config [plant] {key} = {value!r}: expected {expected} ({spec['meaning']})")
    return value


def _sensors(sensors: Any, known: tuple[str, ...] | None) -> dict[str, dict[str, float]]:
    """[plant.sensors]: one table per measured output (`known`: the outputs there are; None: the
    plant checks the names itself)."""
    if not isinstance(sensors, dict):
        raise ConfigError(f"config [plant.sensors] = {sensors!r}: expected a table")
    if known is not None:
        _only(sensors, "plant.sensors", set(known))
    out = {}
    for name, table in sensors.items():
        section = f"plant.sensors.{name}"
        if not isinstance(table, dict):
            raise ConfigError(f"config [{section}] = {table!r}: expected a table with noise_std, quantum")
        _only(table, section, {"noise_std", "quantum"})
        out[name] = {key: _number(table, section, key, 0.0, minimum=0.0) for key in ("noise_std", "quantum")}
    return out


def _controller(c: dict[str, Any], cartpole: bool = True) -> Controller:
    default = "pid" if cartpole else "none"
    kind = c.get("type", default)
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
    allowed = {"type", "sample_time"} | {
        "pid": {"kp", "ki", "kd", "n", "b", "c", "tune"},
        "cascade": {"n", "tune"},
        "lqr": {"q", "r", "k"},
        "mpc": {"q", "r", *MPC_KEYS},
        "none": set(),
    }.get(kind, {"args"})
    _only(c, "controller", allowed)
    sample_time = _number(c, "controller", "sample_time", 0.0, minimum=0.0) or None
    if kind == "pid":
        gains = {g: _number(c, "controller", g, 0.0) for g in ("kp", "ki", "kd") if g in c}
        goals = _tune(c, TUNE_GOALS["pid"])
        if not gains and not goals:
            raise ConfigError("config [controller]: a pid needs kp/ki/kd or tune = { ... }")
        if gains and goals:
            raise ConfigError("config [controller]: give either kp/ki/kd or tune, not both")
        return Controller(
            type=kind,
            n=_number(c, "controller", "n", 100.0, positive=True),
            b=_number(c, "controller", "b", 1.0),
            c=_number(c, "controller", "c", 1.0),
            tune=goals,
            sample_time=sample_time,
            kp=gains.get("kp"),
            ki=gains.get("ki"),
            kd=gains.get("kd"),
        )
    if kind == "cascade":
        return Controller(
            type=kind,
            n=_number(c, "controller", "n", 100.0, positive=True),
            tune=_tune(c, TUNE_GOALS["cascade"]),
            sample_time=sample_time,
        )
    if kind == "lqr":
        if "k" in c and ("q" in c or "r" in c):
            raise ConfigError(
                "config [controller]: an lqr takes either k (the gain) or q/r (weights), not both"
            )
        size = 4 if cartpole else None  # another plant's state size is checked when it is built
        k = _vector(c, "controller", "k", size) if "k" in c else None
        q = _vector(c, "controller", "q", size) if "q" in c else (Controller.q if cartpole else ())
        if any(v < 0 for v in q):
            raise ConfigError(f"config [controller] q = {list(q)}: expected weights >= 0")
        return Controller(
            type=kind, q=q, r=_number(c, "controller", "r", 1.0, positive=True), k=k, sample_time=sample_time
        )
    if kind == "mpc":
        return _mpc(c, sample_time, 4 if cartpole else None)
    args = c.get("args", {})
    if not isinstance(args, dict):
        raise ConfigError(f"config [controller] args = {args!r}: expected a table of keyword arguments")
    return Controller(type=kind, args=dict(args), sample_time=sample_time)


CONTROLLER_TYPES = ("pid", "cascade", "lqr", "mpc", "none")
MPC_KEYS = ("horizon", "qn", "u_min", "u_max", "x_min", "x_max", "soft_state", "slack_weight", "max_iter")
MPC_HORIZON_MAX = 10_000
MPC_MAX_ITER_MAX = 10_000_000


def _mpc(c: dict[str, Any], sample_time: float | None, size: int | None) -> Controller:
    """[controller] type = "mpc" (size: the state count where known, 4 for the cart-pole)."""
    if sample_time is None:
        raise ConfigError(
            "config [controller] type = 'mpc' needs sample_time (s): the period it solves its QP at, "
            "a whole multiple of [run] dt"
        )
    if "horizon" not in c:
        raise ConfigError("config [controller] type = 'mpc' needs horizon: the number of moves predicted")
    horizon = _integer(c, "controller", "horizon", minimum=1, maximum=MPC_HORIZON_MAX)
    q = _vector(c, "controller", "q", size) if "q" in c else (Controller.q if size == 4 else ())
    qn = _vector(c, "controller", "qn", size) if "qn" in c else None
    for key, weights in (("q", q), ("qn", qn or ())):
        if any(v < 0 for v in weights):
            raise ConfigError(f"config [controller] {key} = {list(weights)}: expected weights >= 0")
    soft = c.get("soft_state", True)
    if not isinstance(soft, bool):
        raise ConfigError(f"config [controller] soft_state = {soft!r}: expected true or false")
    u_min, u_max = (_number(c, "controller", k, 0.0) if k in c else None for k in ("u_min", "u_max"))
    x_min, x_max = (_vector(c, "controller", k, size) if k in c else None for k in ("x_min", "x_max"))
    slack = _number(c, "controller", "slack_weight", 0.0, positive=True) if "slack_weight" in c else None
    cap = (
        _integer(c, "controller", "max_iter", minimum=1, maximum=MPC_MAX_ITER_MAX)
        if "max_iter" in c
        else None
    )
    return Controller(
        type="mpc",
        q=q,
        r=_number(c, "controller", "r", 1.0, positive=True),
        sample_time=sample_time,
        mpc=MpcOptions(
            horizon=horizon,
            qn=qn,
            soft_state=soft,
            slack_weight=slack,
            max_iter=cap,
            u_min=u_min,
            u_max=u_max,
            x_min=x_min,
            x_max=x_max,
        ),
    )


CARTPOLE_CONTROLLERS = ("pid", "cascade")  # tuned on the cart-pole's own model
# [controller] tune keys per controller type (all numbers > 0, except "at": "cart" | "tip").
# impulse and at default to the largest impulse in [[disturbances]]: the tuner designs for
# the disturbance the run applies.
TUNE_GOALS = {
    "pid": {"peak_phi", "settling_time", "impulse", "at", "gain_margin_db"},
    "cascade": {"settling_time", "headroom", "impulse", "at", "gain_margin_db"},
}


def _tune(c: dict[str, Any], known: set[str]) -> dict[str, Any]:
    tune = c.get("tune", {})
    if not isinstance(tune, dict):
        raise ConfigError(f"config [controller] tune = {tune!r}: expected a table of design goals")
    _only(tune, "controller.tune", known)
    goals: dict[str, Any] = {
        k: _number(tune, "controller.tune", k, 0.0, positive=True) for k in tune if k != "at"
    }
    if "at" in tune:
        if tune["at"] not in ("tip", "cart"):
            raise ConfigError(f"config [controller.tune] at = {tune['at']!r}: expected 'tip' or 'cart'")
        goals["at"] = tune["at"]
    return goals


def _disturbance(d: Any, i: int, cartpole: bool = True) -> Disturbance:
    section = f"disturbances[{i}]"
    if not isinstance(d, dict):
        raise ConfigError(f"config [{section}] = {d!r}: expected a table")
    _only(d, section, {"kind", "at", "time", "value", "duration"})
    kind, at = d.get("kind", "impulse"), d.get("at", "tip")
    if kind not in ("impulse", "force"):
        raise ConfigError(f"config [{section}] kind = {kind!r}: expected 'impulse' or 'force'")
    if cartpole and at not in ("tip", "cart"):
        raise ConfigError(f"config [{section}] at = {at!r}: expected 'tip' or 'cart'")
    if not cartpole and not (isinstance(at, str) and at):
        raise ConfigError(
            f"config [{section}] at = {at!r}: expected a link name (or a place the plant names)"
        )
    if "time" not in d or "value" not in d:
        raise ConfigError(f"config [{section}]: needs time (s) and value")
    return Disturbance(
        kind=kind,
        at=at,
        time=_number(d, section, "time", 0.0, minimum=0.0),
        value=_number(d, section, "value", 0.0),
        duration=_number(d, section, "duration", math.inf, positive=True),
    )


def _block(b: Any, i: int) -> ExtraBlock:
    section = f"blocks[{i}]"
    if not isinstance(b, dict):
        raise ConfigError(f"config [{section}] = {b!r}: expected a table")
    kind, name = b.get("type"), b.get("name")
    if not isinstance(kind, str) or kind not in BLOCK_TYPES:
        raise ConfigError(f"config [{section}] type = {kind!r}: expected one of {', '.join(BLOCK_TYPES)}")
    if not isinstance(name, str) or not name.isidentifier() or name in ("plant", "controller"):
        raise ConfigError(
            f"config [{section}] name = {name!r}: expected an identifier other than 'plant' and 'controller'"
        )
    args = {k: v for k, v in b.items() if k not in ("type", "name")}
    return ExtraBlock(kind, name, args)


def _connection(c: Any, i: int) -> tuple[str, str]:
    section = f"connections[{i}]"
    if not isinstance(c, dict):
        raise ConfigError(f"config [{section}] = {c!r}: expected a table with from and to")
    _only(c, section, {"from", "to"})
    ends = []
    for key in ("from", "to"):
        value = c.get(key)
        if not isinstance(value, str) or value.count(".") != 1 or not all(value.split(".")):
            raise ConfigError(f"config [{section}] {key} = {value!r}: expected 'block.port'")
        ends.append(value)
    return ends[0], ends[1]


def _strings(table: dict[str, Any], section: str, key: str) -> tuple[str, ...]:
    value = table[key]
    if not isinstance(value, list) or not all(isinstance(v, str) and v for v in value):
        raise ConfigError(f"config [{section}] {key} = {value!r}: expected a list of signal names")
    return tuple(value)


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


def _table(data: dict[str, Any], key: str) -> dict[str, Any]:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise ConfigError(f"config [{key}] = {value!r}: expected a table")
    return value


def _list(data: dict[str, Any], key: str) -> list[Any]:
    value = data.get(key, [])
    if not isinstance(value, list):
        raise ConfigError(f"config {key} = {value!r}: expected an array of tables ([[{key}]])")
    return value


def _only(table: dict[str, Any], section: str, known: set[str]) -> None:
    unknown = sorted(set(table) - known)
    if unknown:
        where = f"[{section}]" if section else "top level"
        raise ConfigError(f"config {where}: unknown key {unknown[0]!r} (known: {', '.join(sorted(known))})")


def _number(
    table: dict[str, Any],
    section: str,
    key: str,
    default: float,
    *,
    positive: bool = False,
    minimum: float | None = None,
) -> float:
    if key not in table:
        return default
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f"config [{section}] {key} = {value!r}: expected {_NUMBER}")
    try:
        value = float(value)
    except OverflowError:  # an integer past 1.8e308 (too long even to print in full)
        try:
            digits = len(str(abs(value)))
        except ValueError:  # past Python's limit on int-to-text conversion
            digits = int(math.log10(abs(value))) + 1
        raise ConfigError(
            f"config [{section}] {key} = an integer of {digits} digits: expected a number below 1.8e308"
        ) from None
    if math.isnan(value):
        raise ConfigError(f"config [{section}] {key} = nan: expected {_NUMBER}")
    if positive and not value > 0:
        raise ConfigError(f"config [{section}] {key} = {value!r}: expected a value > 0")
    if minimum is not None and value < minimum:
        raise ConfigError(f"config [{section}] {key} = {value!r}: expected a value >= {minimum:g}")
    return value


def _integer(table: dict[str, Any], section: str, key: str, *, minimum: int, maximum: int) -> int:
    value = table[key]
    if isinstance(value, bool) or not isinstance(value, int) or not minimum <= value <= maximum:
        raise ConfigError(
            f"config [{section}] {key} = {value!r}: expected a whole number from {minimum} to {maximum}"
        )
    return value


def _vector(table: dict[str, Any], section: str, key: str, size: int | None) -> tuple[float, ...]:
    value = table[key]
    if not isinstance(value, list) or (len(value) != size if size is not None else not value):
        raise ConfigError(f"config [{section}] {key} = {value!r}: expected {size or 'one or more'} numbers")
    return tuple(_number({key: v}, section, key, 0.0) for v in value)
