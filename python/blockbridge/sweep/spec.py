"""A sweep's definition: the base case config and its [sweep] table, validated.

    [sweep]
    samples = 200
    seed = 1
    metrics = ["mypackage.metrics:overshoot"]   # optional: user metrics, module:function
    redesign = false                             # optional: see below
    [sweep.vary]
    "plant.m" = { uniform = [0.15, 0.25] }
    "sensors.phi.noise_std" = { normal = [0.001, 0.0002] }
    "controller.kp" = { choice = [80, 100, 120] }
    "disturbances[1].value" = { grid = [0.03, 0.05] }

A key is a config key as dotted path: a table, then its keys (``plant.m``,
``actuator.lpf_hz``, ``controller.tune.headroom``, ``plant.sensors.phi.noise_std``, which
``sensors.phi.noise_std`` also names), an array of tables by index
(``disturbances[0].time``). Every key and every value a distribution stands for is checked
by the config's own rules (blockbridge.config) before anything runs, so an unknown key, a
malformed distribution or a value outside the key's range is a ConfigError naming the key.

The controller is designed once on the base case (the nominal rig), and every sample runs
that design: a robustness study of one controller. ``redesign = true`` designs it on each
sample's config instead; a sample that varies a [controller] key always has its own.
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .. import block_reference
from .. import config as case_config
from ..errors import ConfigError
from . import distributions
from .distributions import Distribution

SEED_MAX = 2**128 - 1  # numpy's SeedSequence takes any non-negative int; keep it printable
SAMPLES_MAX = 10**9
# A path component: a name, then any number of [index].
_COMPONENT = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)$")
# [plant.sensors] is what CaseConfig.sensors holds: "sensors.phi.noise_std" names it too.
_ALIASES = {"sensors": ("plant", "sensors")}


@dataclass(frozen=True)
class SweepSpec:
    """Plain data (it travels to Dask workers): the base document and what varies."""

    source: str  # the config file (relative paths in it are relative to its folder)
    document: dict[str, Any]  # the base case in full (config.document), without [sweep]
    samples: int
    seed: int
    vary: tuple[tuple[str, Distribution], ...]
    metrics: tuple[str, ...] = ()
    redesign: bool = False
    config_sha256: str = ""

    @property
    def keys(self) -> tuple[str, ...]:
        return tuple(key for key, _ in self.vary)

    def grid_size(self) -> int:
        size = 1
        for _, d in self.vary:
            size *= 1 if d.random else len(d.args)
        return size


def load(path: str | Path) -> SweepSpec:
    """Reads a config file with a [sweep] table."""
    data = case_config.read_toml(path)
    digest = hashlib.sha256(Path(path).read_bytes()).hexdigest()
    return from_document(data, str(path), digest)


def from_document(data: dict[str, Any], source: str = "<config>", digest: str = "") -> SweepSpec:
    """Validates a config document's [sweep] table against its base case."""
    sweep = data.get("sweep")
    if not isinstance(sweep, dict):
        raise ConfigError(
            f"config {source!r}: no [sweep] table (samples, seed and [sweep.vary]: see blockbridge.sweep)"
        )
    unknown = sorted(set(sweep) - {"samples", "seed", "vary", "metrics", "redesign"})
    if unknown:
        raise ConfigError(
            f"config [sweep]: unknown key {unknown[0]!r} (known: metrics, redesign, samples, seed, vary)"
        )
    document = case_config.document({k: v for k, v in data.items() if k != "sweep"})
    case_config.parse(document, source)  # the base case itself must be valid
    vary = _vary(sweep.get("vary"))
    for key, dist in vary:
        _check_key(document, source, key, dist)
    spec = SweepSpec(
        source=source,
        document=document,
        samples=0,
        seed=_int(sweep, "seed", 0, SEED_MAX, default=0),
        vary=vary,
        metrics=_metrics(sweep.get("metrics", [])),
        redesign=_bool(sweep, "redesign"),
        config_sha256=digest,
    )
    grid = spec.grid_size()
    if "samples" not in sweep and all(d.random for _, d in vary):
        raise ConfigError("config [sweep]: needs samples = N (how many runs)")
    samples = _int(sweep, "samples", 1, SAMPLES_MAX, default=grid)
    return SweepSpec(**{**spec.__dict__, "samples": samples})


def code_references(spec: SweepSpec) -> list[str]:
    """The Python code the sweep's samples would load (config.code_references, for the base
    case, every [controller] type it varies through and the [sweep] metrics), one line each."""
    base = case_config.config_folder(spec.source)
    out = case_config.code_references(case_config.parse(spec.document, spec.source))
    for key, dist in spec.vary:
        if key == "controller.type":
            out += [
                f"[sweep.vary] controller.type {value!r} {block_reference.describe(value, base)}"
                for value in dist.args
                if isinstance(value, str) and case_config.is_reference(value)
            ]
    out += [f"[sweep] metrics {m!r} {block_reference.describe(m, base)}" for m in spec.metrics]
    return out


def path_of(key: str) -> tuple[str | int, ...]:
    """'disturbances[0].time' -> ('disturbances', 0, 'time'); 'sensors.x' -> ('plant', 'sensors', 'x')."""
    parts: list[str | int] = []
    for i, component in enumerate(key.split(".")):
        match = _COMPONENT.match(component)
        if match is None:
            raise ConfigError(
                f"config [sweep.vary] {key!r}: expected a dotted config key like 'plant.m' or "
                "'disturbances[0].time'"
            )
        name, indices = match.groups()
        parts += _ALIASES.get(name, (name,)) if i == 0 else (name,)
        parts += [int(n) for n in re.findall(r"\d+", indices)]
    if len(parts) < 2:
        raise ConfigError(f"config [sweep.vary] {key!r}: expected a key inside a table, like 'plant.m'")
    return tuple(parts)


def apply(document: dict[str, Any], values: dict[str, Any]) -> dict[str, Any]:
    """A copy of the document with each key set to its value (tables made where missing)."""
    out = _copy(document)
    for key, value in values.items():
        *head, last = path_of(key)
        node: Any = out
        for i, part in enumerate(head):
            node = _child(node, part, key, path_of(key)[i + 1])
        if isinstance(last, int):
            if not isinstance(node, list) or last >= len(node):
                raise ConfigError(f"config [sweep.vary] {key!r}: no element {last} there")
        elif not isinstance(node, dict):
            raise ConfigError(f"config [sweep.vary] {key!r}: {'.'.join(map(str, head))} is not a table")
        node[last] = value
    return out


def _child(node: Any, part: str | int, key: str, next_part: str | int) -> Any:
    if isinstance(part, int):
        if not isinstance(node, list) or part >= len(node):
            have = len(node) if isinstance(node, list) else 0
            raise ConfigError(f"config [sweep.vary] {key!r}: index {part}, but the config has {have} there")
        return node[part]
    if not isinstance(node, dict):
        raise ConfigError(f"config [sweep.vary] {key!r}: {part!r} is not inside a table")
    if part not in node:
        if isinstance(next_part, int):
            raise ConfigError(f"config [sweep.vary] {key!r}: the config has no [[{part}]]")
        node[part] = {}
    return node[part]


def _check_key(document: dict[str, Any], source: str, key: str, dist: Distribution) -> None:
    """Each value the distribution stands for, through the config's own validation."""
    for value in dist.probes():
        try:
            case_config.parse(apply(document, {key: value}), source)
        except ConfigError as err:
            message = str(err).removeprefix("config ")
            raise ConfigError(
                f"config [sweep.vary] {key!r} = {{ {dist.kind} = {list(dist.args)} }}: "
                f"{value!r} is not a value of that key: {message}"
            ) from None


def _vary(vary: Any) -> tuple[tuple[str, Distribution], ...]:
    if not isinstance(vary, dict) or not vary:
        raise ConfigError(
            "config [sweep]: needs a [sweep.vary] table, one key per varied config key, e.g. "
            '"plant.m" = { uniform = [0.15, 0.25] }'
        )
    out = []
    for key, spec in _flatten(vary):
        path_of(key)  # well-formed before anything else is said about it
        out.append((key, distributions.parse(key, spec)))
    return tuple(out)


def _flatten(table: dict[str, Any], prefix: str = "") -> list[tuple[str, Any]]:
    """Unquoted dotted keys (plant.m = {...}) arrive as nested tables: one key per distribution."""
    out: list[tuple[str, Any]] = []
    for name, value in table.items():
        key = f"{prefix}{name}"
        if isinstance(value, dict) and value and not set(value) & set(distributions.KINDS):
            out += _flatten(value, f"{key}.")
        else:
            out.append((key, value))
    return out


def _metrics(value: Any) -> tuple[str, ...]:
    if not isinstance(value, list) or not all(
        isinstance(v, str) and v.count(":") == 1 and all(v.split(":")) for v in value
    ):
        raise ConfigError(f"config [sweep] metrics = {value!r}: expected a list of 'module:function'")
    return tuple(value)


def _int(table: dict[str, Any], key: str, low: int, high: int, *, default: int) -> int:
    value = table.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise ConfigError(f"config [sweep] {key} = {value!r}: expected a whole number from {low} to {high}")
    return value


def _bool(table: dict[str, Any], key: str) -> bool:
    value = table.get(key, False)
    if not isinstance(value, bool):
        raise ConfigError(f"config [sweep] {key} = {value!r}: expected true or false")
    return value


def _copy(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _copy(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_copy(v) for v in value]
    return value
