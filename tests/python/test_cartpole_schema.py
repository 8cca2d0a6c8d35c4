"""The cart-pole's parameter schema is defined once (C++, bb/presets/cartpole/cartpole_schema.hpp):
every Python place that names, checks or defaults a plant number agrees with it."""

from __future__ import annotations

import ast
import dataclasses
import math
import re
import subprocess
import typing
from pathlib import Path

import pytest
import tomllib

import blockbridge as bb
from blockbridge import _core, config, models

SCHEMA = {f["name"]: f for f in _core.cartpole_schema()}
PHYSICAL = [name for name, f in SCHEMA.items() if f["physical"]]


def _parse_plant(plant: dict[str, float]) -> config.CaseConfig:
    return config.parse(config.overlay(tomllib.loads(config.default_text()), {"plant": plant}), "<test>")


def _outside(field: dict[str, typing.Any]) -> float:
    """A value just outside the field's range (below it, or above a finite top)."""
    return field["min"] if field["min_open"] else field["min"] * (1 - 1e-9) - 1e-300


def test_the_schema_is_the_plants_keywords_in_order_with_their_defaults() -> None:
    defaults = _core.plant_defaults()
    assert list(SCHEMA) == [k for k in defaults if k not in ("substeps", "seed", "sensors", "disturbances")]
    plant = bb.CartPole()
    for name, field in SCHEMA.items():
        assert defaults[name] == field["default"], name
        assert field["doc"].startswith(f"{field['meaning']}, {field['unit']}")
    assert plant.params == {name: SCHEMA[name]["default"] for name in PHYSICAL}
    assert plant.dt == SCHEMA["dt"]["default"] and plant.force_limit == SCHEMA["force_limit"]["default"]


def test_cartpole_params_is_the_schemas_physical_part() -> None:
    assert [f.name for f in dataclasses.fields(models.CartPoleParams)] == PHYSICAL
    assert PHYSICAL == ["M", "m", "b", "l", "I", "g"]
    assert models.CartPoleParams().as_dict() == {name: SCHEMA[name]["default"] for name in PHYSICAL}
    for name in PHYSICAL:
        field = SCHEMA[name]
        with pytest.raises(bb.ParameterError, match=re.escape(f"'{name}' =")):
            models.CartPoleParams(**{name: _outside(field)})
        with pytest.raises(bb.ParameterError, match=re.escape(f"'{name}' =")):
            models.CartPoleParams(**{name: field["max"] * 2})
        # The C++ plant draws the same line.
        with pytest.raises(bb.ParameterError, match=re.escape(f"'{name} (")):
            bb.CartPole(**{name: field["max"] * 2})
        assert models.CartPoleParams(**{name: field["max"]}).as_dict()[name] == field["max"]


def test_the_stubs_plant_options_name_every_schema_field() -> None:
    stub = ast.parse((Path(_core.__file__).parent / "_core.pyi").read_text())
    (options,) = (n for n in stub.body if isinstance(n, ast.ClassDef) and n.name == "PlantOptions")
    declared = [
        n.target.id
        for n in options.body
        if isinstance(n, ast.AnnAssign)
        and isinstance(n.target, ast.Name)
        and ast.unparse(n.annotation) == "float"
    ]
    assert declared == list(SCHEMA)


def test_the_config_checks_are_the_schemas_ranges() -> None:
    assert set(config.PLANT_NUMBERS) == set(SCHEMA) - {"dt"}
    for name in config.PLANT_NUMBERS:
        field = SCHEMA[name]
        if math.isinf(field["min"]):  # the initial state: any finite value
            with pytest.raises(config.ConfigError, match=re.escape(f"[plant] {name} = inf")):
                _parse_plant({name: math.inf})
            continue
        with pytest.raises(config.ConfigError, match=re.escape(f"[plant] {name} = ")):
            _parse_plant({name: _outside(field)})
        top = field["max"] if math.isfinite(field["max"]) else math.inf
        assert _parse_plant({name: top}).plant[name] == top


def test_cartpole_sim_has_a_flag_per_field_with_its_default(cartpole_sim: Path) -> None:
    text = subprocess.run([str(cartpole_sim), "--help"], capture_output=True, text=True, check=True).stdout
    for name, field in SCHEMA.items():
        if name == "dt":  # the plant steps at the engine's --dt
            continue
        flag = "--" + name.replace("_", "-")
        line = re.search(rf"^\s+{re.escape(flag)} FLOAT:\w+=(\S+)\s*\n?\s*(.*)$", text, re.M)
        assert line, flag
        assert line.group(2).startswith(field["doc"][:30]), (flag, line.group(2))
        if name != "phi0":  # cartpole_sim starts the pendulum at 0.1 rad
            assert float(line.group(1)) == pytest.approx(field["default"], rel=1e-5), flag
