"""The plants a config's ``[plant] type`` names: each name -> its factory and its keyword check.

Adding a plant to the config and the CLI means its preset folder and one
entry here, nothing else: ``KEYS`` says which ``[plant]`` keys it takes and
what each holds, ``make`` builds it from the checked keywords. A plant that
arrives from an extension built without it (``bb.UrdfPlant``,
``bb.RotaryPendulum``) is looked up only when a config names it, and its
absence is a config error saying so.

- ``cartpole`` (the default): ``bb.CartPole``, the case study's plant;
- ``furuta``: ``bb.RotaryPendulum``, the Quanser QUBE-Servo 2;
- ``urdf``: ``bb.UrdfPlant`` on the mechanism in ``urdf = "path"`` (relative
  to the config file), ``actuated = [joint, ...]`` (default: the URDF's
  ``<transmission>`` elements), ``q0``/``qd0 = { joint = value }``,
  ``gravity`` (m/s^2 down, or [gx, gy, gz]), ``stops = { output = bound or [low, high] }``,
  ``effort_limits = { joint = value }``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from . import _core
from .errors import ConfigError

# What a [plant] key holds (config_schema.RULES has the checked type of each): "number" (a real),
# "positive" (> 0), "non_negative" (>= 0), "count" (a whole number >= 1), "seed"
# (0 .. 2**64 - 1), "path" (an existing file, relative to the config's folder), "names" (a
# list of strings), "joint_values" (a table of name = number), "bounds" (a table of
# name = a bound or [low, high]), "vector" (a number or a list of 3), "cartpole_schema" (within
# the range the cart-pole's C++ schema gives the key).
KeyRule = str
KEY_RULES = (
    "number",
    "positive",
    "non_negative",
    "count",
    "seed",
    "path",
    "names",
    "joint_values",
    "bounds",
    "vector",
    "cartpole_schema",
)


@dataclass(frozen=True)
class PlantType:
    """One [plant] type: the keys it takes and how to build it.

    Attributes:
        name: the [plant] type, e.g. "urdf".
        description: what it is, for error messages and docs.
        keys: [plant] key -> its KeyRule (the keys every plant takes beyond
            these are the config's own: type, sensors).
        open_numbers: whether a number under another key goes to the plant
            as a keyword (its own parameters, checked by the plant itself).
        make: (checked keywords, dt, sensors, disturbances) -> the plant.
    """

    name: str
    description: str
    keys: Mapping[str, KeyRule]
    open_numbers: bool
    make: Callable[[dict[str, Any], float, dict[str, Any], list[Any]], Any]


def _cartpole_keys() -> dict[str, KeyRule]:
    """bb.CartPole's numeric keywords from its schema (dt belongs to [run]), then its integers."""
    keys: dict[str, KeyRule] = {
        f["name"]: "cartpole_schema" for f in _core.cartpole_schema() if f["name"] != "dt"
    }
    return {**keys, "substeps": "count", "seed": "seed"}


def _make_cartpole(kw: dict[str, Any], dt: float, sensors: dict[str, Any], disturbances: list[Any]) -> Any:
    return _core.CartPole(dt=dt, sensors=sensors, disturbances=disturbances, **kw)


def _with_extras(kw: dict[str, Any], sensors: dict[str, Any], disturbances: list[Any]) -> dict[str, Any]:
    """The keywords, with sensors and disturbances only when the config gives some."""
    extras = {"sensors": sensors} if sensors else {}
    return {**kw, **extras, **({"disturbances": disturbances} if disturbances else {})}


def _make_furuta(kw: dict[str, Any], dt: float, sensors: dict[str, Any], disturbances: list[Any]) -> Any:
    return _core.RotaryPendulum(dt=dt, **_with_extras(kw, sensors, disturbances))


def _make_urdf(kw: dict[str, Any], dt: float, sensors: dict[str, Any], disturbances: list[Any]) -> Any:
    options = dict(kw)
    path = options.pop("urdf")
    return _core.UrdfPlant(str(path), dt=dt, **_with_extras(options, sensors, disturbances))


REGISTRY: dict[str, PlantType] = {
    plant.name: plant
    for plant in (
        PlantType("cartpole", "the cart-pole (bb.CartPole)", _cartpole_keys(), False, _make_cartpole),
        PlantType(
            "furuta",
            "the rotary pendulum, Quanser QUBE-Servo 2 (bb.RotaryPendulum)",
            {"substeps": "count", "seed": "seed"},
            True,
            _make_furuta,
        ),
        PlantType(
            "urdf",
            "any mechanism from a URDF file (bb.UrdfPlant)",
            {
                "urdf": "path",
                "actuated": "names",
                "q0": "joint_values",
                "qd0": "joint_values",
                "substeps": "count",
                "seed": "seed",
                "gravity": "vector",
                "stops": "bounds",
                "effort_limits": "joint_values",
            },
            True,
            _make_urdf,
        ),
    )
}
DEFAULT = "cartpole"
REQUIRED = {"urdf": ("urdf",)}  # keys a type cannot do without


def plant_type(name: object) -> PlantType:
    """The registered type `name`; ConfigError listing the types otherwise."""
    if not isinstance(name, str) or name not in REGISTRY:
        raise ConfigError(f"config [plant] type = {name!r}: expected one of {', '.join(map(repr, REGISTRY))}")
    return REGISTRY[name]
