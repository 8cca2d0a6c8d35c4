"""Sample i of a sweep: its values and its noise seed, from (seed, i) alone.

Each sample has its own numpy SeedSequence, ``SeedSequence(seed, spawn_key=(i,))`` (the i-th
child of the sweep's), so a sample is the same whichever worker runs it, in whatever order,
and can be replayed on its own. Its first child draws the random keys in the order the
[sweep.vary] table lists them; its second gives the plant's noise seed ([plant] seed, 63 bits), unless
``plant.seed`` is itself varied. Grid keys are enumerated, not drawn: sample i takes point
i mod (the grid's size) of their Cartesian product, the first key varying slowest.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import config as case_config
from .. import plants_registry
from .spec import SweepSpec, apply

PLANT_SEED = "plant.seed"


@dataclass(frozen=True)
class Sample:
    """Sample `index`: the varied keys' values (by key) and the plant's noise seed."""

    index: int
    values: dict[str, Any]
    plant_seed: int | None  # None: the plant takes no seed, or plant.seed is varied


def sample(spec: SweepSpec, index: int) -> Sample:
    if not 0 <= index < spec.samples:
        raise IndexError(f"sample {index}: the sweep has samples 0 to {spec.samples - 1}")
    root = np.random.SeedSequence(spec.seed, spawn_key=(index,))
    values_seq, noise_seq = root.spawn(2)
    rng = np.random.default_rng(values_seq)
    values: dict[str, Any] = {}
    point = index % spec.grid_size()
    stride = spec.grid_size()
    for key, dist in spec.vary:
        if dist.random:
            values[key] = dist.draw(rng)
        else:
            stride //= len(dist.args)
            values[key] = dist.args[(point // stride) % len(dist.args)]
    seeded = PLANT_SEED not in values and "seed" in _plant_keys(spec)
    seed = int(noise_seq.generate_state(1, np.uint64)[0]) >> 1 if seeded else None
    return Sample(index, values, seed)


def document(spec: SweepSpec, s: Sample) -> dict[str, Any]:
    """The sample's config document: the base case with its values (and noise seed) set."""
    values = dict(s.values)
    if s.plant_seed is not None:
        values[PLANT_SEED] = s.plant_seed
    return apply(spec.document, values)


def case_config_of(spec: SweepSpec, s: Sample) -> case_config.CaseConfig:
    """The sample's validated config (a value drawn outside its key's range: ConfigError)."""
    return case_config.parse(document(spec, s), spec.source)


def design_config_of(spec: SweepSpec, s: Sample) -> case_config.CaseConfig:
    """The config its controller is designed on: the sample's own with ``redesign``, else the
    base case with only the sample's [controller] values (the nominal rig's design)."""
    if spec.redesign:
        return case_config_of(spec, s)
    own = {k: v for k, v in s.values.items() if k.startswith("controller.")}
    return case_config.parse(apply(spec.document, own), spec.source)


def _plant_keys(spec: SweepSpec) -> tuple[str, ...]:
    plant = spec.document.get("plant", {})
    kind = plant.get("type", plants_registry.DEFAULT) if isinstance(plant, dict) else plants_registry.DEFAULT
    return tuple(plants_registry.plant_type(kind).keys)
