"""The config's JSON Schema (blockbridge.config_schema): the committed file is the generated one,
an independent JSON Schema validator agrees with config.parse on good and bad documents, and the
docs' reference page is written from it."""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path
from typing import Any

import pydantic
import pytest
import tomllib

from blockbridge import cli, config, config_schema
from blockbridge._core import cartpole_schema

ROOT = Path(__file__).resolve().parents[2]
COMMITTED = ROOT / "docs" / "reference" / "blockbridge-config.schema.json"
EXAMPLES = sorted((ROOT / "examples").glob("*.toml"))


def locked_version(name: str) -> str:
    lock = (ROOT / "tools" / "requirements.lock").read_text()
    return re.search(rf"^{name}==(\S+)$", lock, re.MULTILINE).group(1)  # type: ignore[union-attr]


def test_the_committed_schema_is_the_generated_one(capsys: pytest.CaptureFixture[str]) -> None:
    locked = locked_version("pydantic")
    if locked != pydantic.VERSION:  # another release writes it a little differently
        pytest.skip(f"the committed schema is pydantic {locked}'s; this is {pydantic.VERSION}")
    assert cli.main(["config", "--schema"]) == 0
    printed = capsys.readouterr().out
    assert printed == json.dumps(config_schema.json_schema(), indent=2) + "\n"
    assert COMMITTED.read_text() == printed, (
        "docs/reference/blockbridge-config.schema.json is stale: "
        "blockbridge config --schema > docs/reference/blockbridge-config.schema.json"
    )


def test_the_schema_is_json_without_nulls_or_infinities() -> None:
    text = COMMITTED.read_text()
    json.loads(text, parse_constant=lambda name: pytest.fail(f"{name} in the schema: not JSON"))
    assert '"type": "null"' not in text and '"default": null' not in text  # TOML has no null


def test_the_bounds_are_the_cpp_schemas() -> None:
    plant = json.loads(COMMITTED.read_text())["$defs"]["Plant_cartpole"]["properties"]
    for field in cartpole_schema():
        if field["name"] == "dt":
            continue
        prop = plant[field["name"]]
        low = prop.get("exclusiveMinimum" if field["min_open"] else "minimum", float("-inf"))
        assert (low, prop.get("maximum", float("inf"))) == (field["min"], field["max"]), field["name"]
        assert prop.get("default", float("inf")) == field["default"], field["name"]  # (inf: left out)


def test_the_dataclass_defaults_are_the_schemas() -> None:
    case, run = config.CaseConfig(), config_schema.RunTable()
    assert (case.duration, case.dt, case.settle_band, case.realtime, case.log_every, case.log) == (
        run.duration,
        run.dt,
        run.settle_band,
        run.realtime,
        run.log_every,
        run.log,
    )
    assert case.lpf_hz == config_schema.ActuatorTable().lpf_hz
    pid = config_schema.PidController(kp=1.0)
    assert (case.controller.n, case.controller.b, case.controller.c) == (pid.n, pid.b, pid.c)
    assert case.controller.r == config_schema.LqrController(type="lqr").r


jsonschema = pytest.importorskip("jsonschema")


def schema_errors(document: dict[str, Any]) -> list[str]:
    validator = jsonschema.Draft202012Validator(json.loads(COMMITTED.read_text()))
    return [e.message for e in validator.iter_errors(document)]


@pytest.mark.parametrize("path", [None, *EXAMPLES], ids=lambda p: p.name if p else "case_study")
def test_the_shipped_configs_are_valid_for_the_schema_and_the_parser(path: Path | None) -> None:
    document = tomllib.loads(config.default_text()) if path is None else config.read_toml(path)
    assert schema_errors(document) == []
    config.load(path)  # and the parser agrees


@pytest.mark.parametrize(
    "document",
    [
        {"plant": {"mass": 1.0}},
        {"plant": {"M": -1.0}},
        {"plant": {"type": "robot"}},
        {"plant": {"substeps": 0}},
        {"run": {"log_every": 1.5}},
        {"run": {"dt": 0.0}},
        {"controller": {"type": "lqr", "r": -1.0}},
        {"controller": {"type": "mpc", "horizon": 10}},
        {"disturbances": [{"kind": "kick", "time": 1.0, "value": 1.0}]},
        {"connections": [{"from": "sat", "to": "plant.force"}]},
        {"blocks": [{"type": "lead_lag", "name": "c"}]},
        {"units": "SI"},
    ],
    ids=json.dumps,
)
def test_a_document_the_parser_rejects_the_schema_rejects(document: dict[str, Any]) -> None:
    with pytest.raises(config.ConfigError):
        config.parse(config.document(document))
    assert schema_errors(document), document


def test_the_reference_page_lists_every_key_with_its_bounds() -> None:
    sys.path.insert(0, str(ROOT / "tools"))
    try:
        import docs_reference
    finally:
        sys.path.remove(str(ROOT / "tools"))
    page = docs_reference.config_reference()
    schema = json.loads(COMMITTED.read_text())
    for name, table in schema["$defs"].items():
        for key in table["properties"]:
            assert f"| `{key}` |" in page, (name, key)
    assert "| `M` | number | `0.5` | >= 1e-06, <= 1e+06 | cart mass, kg |" in page
    assert "| `horizon` | integer | (required) | >= 1, <= 10000 |" in page


def test_every_plant_key_rule_has_a_checked_type_and_a_description() -> None:
    from blockbridge import plants_registry

    assert (
        set(config_schema.RULES)
        == set(config_schema.RULE_DOCS)
        == set(plants_registry.KEY_RULES) - {"cartpole_schema"}
    )
    for kind in plants_registry.REGISTRY.values():
        table = config_schema.plant_table(kind).model_json_schema()
        assert set(kind.keys) <= set(table["properties"]), kind.name
