"""The plant registry is the one place that knows the plant types: nothing else switches on a
type's name, a type registered through ``plants_registry.register`` runs through every
command, and ``blockbridge --help`` loads none of the pipelines' heavy imports."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from python_plants import dc_motor
from test_layers import MODULES, layer_of

from blockbridge import cli, config, plants_registry

REGISTRY_MODULE = "plants_registry"


def name_comparisons(source: str, names: set[str]) -> list[tuple[int, str]]:
    """(line, name) of every ``==``/``!=``/``in``/``not in`` against a string in `names`, and
    every ``case "name"`` of a match statement, in `source`."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Compare):
            for operand in (node.left, *node.comparators):
                constants = operand.elts if isinstance(operand, (ast.Tuple, ast.List, ast.Set)) else [operand]
                found += [
                    (node.lineno, c.value)
                    for c in constants
                    if isinstance(c, ast.Constant) and isinstance(c.value, str) and c.value in names
                ]
        elif isinstance(node, ast.MatchValue):
            value = node.value
            if isinstance(value, ast.Constant) and isinstance(value.value, str) and value.value in names:
                found.append((node.lineno, value.value))
    return found


def test_the_scan_sees_each_kind_of_comparison() -> None:
    source = (
        "if cfg.plant_type != 'cartpole':\n    pass\n"
        "ok = kind in ('furuta', 'other')\n"
        "match kind:\n    case 'urdf':\n        pass\n"
        "label = 'cartpole'\n"  # a string that is not compared is no switch
    )
    assert name_comparisons(source, {"cartpole", "furuta", "urdf"}) == [
        (1, "cartpole"),
        (3, "furuta"),
        (5, "urdf"),
    ]


def test_no_module_but_the_registry_switches_on_a_plant_type() -> None:
    names = set(plants_registry.REGISTRY)
    assert {"cartpole", "furuta", "urdf"} <= names
    switches = [
        f"blockbridge/{module.replace('.', '/')}.py:{line} compares against {name!r}"
        for module, path in MODULES.items()
        if module != REGISTRY_MODULE
        for line, name in name_comparisons(path.read_text(), names)
    ]
    assert not switches, "ask plants_registry.recipe(...) instead:\n" + "\n".join(switches)


def test_each_pipeline_is_an_app_module_with_the_whole_protocol() -> None:
    for plant in plants_registry.REGISTRY.values():
        module = plant.pipeline.removeprefix("blockbridge.")
        assert layer_of(module) == "app", f"{plant.name}: its pipeline {plant.pipeline} is not an app module"
        pipeline = plant.runs()
        for step in ("build", "run_case", "design_controller", "shared_design", "summarize", "model_report"):
            assert callable(getattr(pipeline, step, None)), f"{plant.pipeline} has no {step}"
        assert plant.figures in plants_registry.FIGURE_SETS
        assert plant.outputs[:3] == ("log.csv", "log.npz", "summary.json")


# -- a type registered through the public function ----------------------------------------------


def _make_motor(kw: dict[str, Any], dt: float, sensors: dict[str, Any], disturbances: list[Any]) -> Any:
    return dc_motor(dt=dt, x0=[kw.get("theta0", 0.0), 0.0])


@pytest.fixture
def motor() -> Iterator[plants_registry.PlantType]:
    """A DC motor type registered for one test (and removed after it)."""
    kind = plants_registry.register(
        plants_registry.PlantType(
            "registered_motor",
            "a DC motor (tests)",
            {"theta0": "number"},
            False,
            _make_motor,
            required=("theta0",),
        )
    )
    yield kind
    plants_registry.unregister(kind.name)
    assert kind.name not in plants_registry.REGISTRY and kind.name not in plants_registry.REQUIRED


def test_a_registered_type_runs_through_the_config_and_the_cli(
    motor: plants_registry.PlantType, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "motor.toml"
    path.write_text(
        "[run]\nduration = 2.0\ndt = 0.01\n[plant]\ntype = 'registered_motor'\ntheta0 = 0.5\n"
        "[controller]\ntype = 'lqr'\nq = [10.0, 0.0]\nat = { theta = 0.0 }\n"
    )
    cfg = config.load(path)
    assert cfg.plant_type == "registered_motor" and cfg.plant == {"theta0": 0.5}
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "--out", str(out), "--no-progress"]) == 0
    assert "LQR on the plant's numerical linearization" in capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    assert summary["plant"] == "registered_motor" and summary["signals"]["theta"]["peak_abs"] == 0.5
    assert sorted(p.name for p in out.iterdir()) == sorted(motor.outputs)  # its recipe's files, no others
    # compare takes any plant: its linear model beside it; --animate draws only the cart-pole
    compared = tmp_path / "compared"
    assert cli.main(["compare", str(path), "--out", str(compared)]) == 0
    assert "max |theta_linear - theta_ode|" in capsys.readouterr().out
    assert (compared / "compare.png").stat().st_size > 0
    assert cli.main(["run", str(path), "--out", str(out), "--animate"]) == cli.EXIT_USAGE
    err = capsys.readouterr().err
    assert "--animate draws the cart-pole" in err
    # the keys its recipe requires and the rules it gives are the config's checks
    path.write_text("[plant]\ntype = 'registered_motor'\n")
    with pytest.raises(config.ConfigError, match="needs theta0"):
        config.load(path)
    path.write_text("[plant]\ntype = 'registered_motor'\ntheta0 = 'far'\n")
    with pytest.raises(config.ConfigError, match="theta0 = 'far': expected a number"):
        config.load(path)


def test_register_refuses_a_taken_name_and_unknown_fields(motor: plants_registry.PlantType) -> None:
    with pytest.raises(ValueError, match="registered already"):
        plants_registry.register(motor)
    with pytest.raises(ValueError, match="unknown key rules"):
        plants_registry.register(
            plants_registry.PlantType("bad_keys", "", {"a": "colour"}, False, _make_motor)
        )
    with pytest.raises(ValueError, match="figures = 'movie'"):
        plants_registry.register(
            plants_registry.PlantType("bad_figs", "", {}, False, _make_motor, figures="movie")
        )
    with pytest.raises(ValueError, match="default"):
        plants_registry.unregister(plants_registry.DEFAULT)
    assert {"bad_keys", "bad_figs"}.isdisjoint(plants_registry.REGISTRY)


# -- blockbridge --help ---------------------------------------------------------------------------


def test_help_loads_neither_python_control_nor_matplotlib() -> None:
    code = (
        "import sys, contextlib, io\n"
        "import blockbridge.cli as cli\n"
        "with contextlib.redirect_stdout(io.StringIO()) as out, contextlib.suppress(SystemExit):\n"
        "    cli.main(['--help'])\n"
        "assert 'blockbridge' in out.getvalue()\n"
        "print(','.join(m for m in ('control', 'matplotlib', 'scipy.signal') if m in sys.modules))\n"
        "from blockbridge import design\n"
        "design.lqr\n"
        "print('control' in sys.modules)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded, designed = done.stdout.splitlines()
    assert loaded == "", f"blockbridge --help loaded {loaded}"
    assert designed == "True"  # the check sees python-control once something asks for it
