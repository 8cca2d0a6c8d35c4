"""The distributions a [sweep.vary] key may take: uniform, normal, choice and grid.

Each is read from its TOML form (``{ uniform = [low, high] }``, ``{ normal = [mean, std] }``,
``{ choice = [a, b, ...] }``, ``{ grid = [a, b, ...] }``) with a message naming the key and
what was expected, says which values stand for it when the key's own rule is checked
(``probes``), and draws a value from a seeded generator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ConfigError

KINDS = ("uniform", "normal", "choice", "grid")


@dataclass(frozen=True)
class Distribution:
    """One varied key's distribution: its kind and its arguments as the file gave them."""

    kind: str
    args: tuple[Any, ...]

    @property
    def random(self) -> bool:
        """True for a drawn value (uniform, normal, choice); a grid is enumerated instead."""
        return self.kind != "grid"

    def probes(self) -> tuple[Any, ...]:
        """Values the key's own rule must accept before the sweep runs: both ends of a uniform,
        every choice and grid point, a normal's mean (its tails may still leave the key's range:
        such a sample is recorded with its error)."""
        if self.kind == "uniform":
            return self.args
        if self.kind == "normal":
            return self.args[:1]
        return self.args

    def draw(self, rng: np.random.Generator) -> Any:
        """A value drawn from the generator (not for a grid)."""
        if self.kind == "uniform":
            return float(rng.uniform(self.args[0], self.args[1]))
        if self.kind == "normal":
            return float(rng.normal(self.args[0], self.args[1]))
        if self.kind == "choice":
            return self.args[int(rng.integers(len(self.args)))]
        raise ValueError("a grid is enumerated, not drawn")

    def describe(self) -> str:
        return f"{self.kind} {list(self.args)}"


def parse(key: str, spec: Any) -> Distribution:
    """A [sweep.vary] entry, checked: exactly one of the kinds, with well-formed arguments."""
    where = f"config [sweep.vary] {key!r}"
    if not isinstance(spec, dict) or len(spec) != 1 or next(iter(spec)) not in KINDS:
        raise ConfigError(
            f"{where} = {spec!r}: expected one distribution: {{ uniform = [low, high] }}, "
            "{ normal = [mean, std] }, { choice = [a, b, ...] } or { grid = [a, b, ...] }"
        )
    kind, args = next(iter(spec.items()))
    if not isinstance(args, list) or not args:
        raise ConfigError(f"{where}: {kind} = {args!r}: expected a non-empty array")
    if kind in ("uniform", "normal"):
        if len(args) != 2 or not all(_is_finite_number(a) for a in args):
            names = "[low, high]" if kind == "uniform" else "[mean, std]"
            raise ConfigError(f"{where}: {kind} = {args!r}: expected two finite numbers {names}")
        a, b = float(args[0]), float(args[1])
        if kind == "uniform" and not a < b:
            raise ConfigError(f"{where}: uniform = {args!r}: expected low < high")
        if kind == "normal" and not b > 0:
            raise ConfigError(f"{where}: normal = {args!r}: expected a standard deviation > 0")
        return Distribution(kind, (a, b))
    if any(isinstance(a, dict | list) for a in args):
        raise ConfigError(f"{where}: {kind} = {args!r}: expected an array of plain values")
    if len({repr(a) for a in args}) != len(args):
        raise ConfigError(f"{where}: {kind} = {args!r}: a value is listed twice")
    return Distribution(kind, tuple(args))


def _is_finite_number(value: Any) -> bool:
    """A TOML number that is a finite float (an integer past 1.8e308 is not)."""
    if not isinstance(value, int | float) or isinstance(value, bool):
        return False
    try:
        return math.isfinite(float(value))
    except OverflowError:
        return False
