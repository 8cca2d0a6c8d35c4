"""blockbridge tune and compare on a config of a plant other than the cart-pole."""

from __future__ import annotations

import shutil
from pathlib import Path

import matplotlib.image
import pytest

from blockbridge import cli

PENDULUM = Path(__file__).resolve().parents[1] / "data" / "urdf" / "pendulum.urdf"


@pytest.fixture
def config(tmp_path: Path) -> Path:
    """A URDF pendulum 0.2 rad from hanging, an LQR on it at the hanging pose."""
    shutil.copy(PENDULUM, tmp_path / "pendulum.urdf")
    path = tmp_path / "pendulum.toml"
    path.write_text(
        "[plant]\ntype = 'urdf'\nurdf = 'pendulum.urdf'\nq0 = { swing = 0.2 }\n\n"
        "[controller]\ntype = 'lqr'\nat = { \"swing.q\" = 0.0 }\n\n[run]\nduration = 2.0\n"
    )
    return path


def test_compare_on_a_urdf_config_writes_the_figure_and_prints_the_differences(
    config: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    assert cli.main(["compare", str(config), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert (
        "the linear model is at the operating point swing.q = 0, swing.qd = 0; swing.effort = 0" in printed
    )
    lines = {line.split(" = ")[0].strip(): line for line in printed.splitlines() if "max |" in line}
    pairs = ("linear - swing.q{}_nonlinear", "linear - swing.q{}_ode", "nonlinear - swing.q{}_ode")
    assert set(lines) == {f"max |swing.q{rate}_{pair.format(rate)}|" for pair in pairs for rate in ("", "d")}
    # the Pinocchio model and the ODE plant: the same rigid body, ODE's first-order step apart
    assert float(lines["max |swing.q_nonlinear - swing.q_ode|"].split(" = ")[1].split()[0]) < 1e-3
    # 0.2 rad from the operating point the two agree to a few mrad (the linear model is first order)
    assert float(lines["max |swing.q_linear - swing.q_ode|"].split(" = ")[1].split()[0]) < 5e-3
    image = matplotlib.image.imread(out / "compare.png")
    assert image.shape[0] > 300 and image.shape[1] > 600
    assert f"wrote {out / 'compare.png'}" in printed


def test_tune_on_a_urdf_config(config: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["tune", "lqr", str(config)]) == 0
    printed = capsys.readouterr().out
    assert printed.startswith("LQR on the linear model at the operating point (swing.q = 0,")
    assert "Q = diag(1.0, 1.0), R = 1: K = [" in printed and "closed-loop poles: [" in printed
    goals = ["--impulse", "0.05", "--peak-phi", "0.1", "--settling-time", "2"]
    assert cli.main(["tune", "pid", str(config), *goals]) == 0
    printed = capsys.readouterr().out
    assert printed.startswith("PID on swing.q tuned on the linear model at the operating point")
    assert "after an impulse of 0.05 at the input 'swing.effort': kp=" in printed
    assert "(setpoint 0)" in printed and "phase margin" in printed


def test_tune_names_what_does_not_apply(config: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["tune", "pid", str(config), "--output", "swing"]) == cli.EXIT_USAGE
    assert "--output 'swing' is not a state of the plant (['swing.q', 'swing.qd'])" in capsys.readouterr().err
    assert cli.main(["tune", "cascade", str(config), "--impulse", "0.05"]) == cli.EXIT_USAGE
    assert (
        "blockbridge tune cascade on a 'urdf' plant: give --outer STATE, --force-limit VALUE, "
        "--track-limit VALUE" in capsys.readouterr().err
    )
    assert cli.main(["tune", "pid", str(config), "--outer", "swing.q"]) == cli.EXIT_USAGE
    assert "blockbridge tune pid: --outer are for a cascade" in capsys.readouterr().err
    assert cli.main(["tune", "pid", "--output", "phi"]) == cli.EXIT_USAGE  # the default: the cart-pole
    assert "--output are for plants other than the cart-pole" in capsys.readouterr().err


def test_tune_cascade_on_a_furuta_config(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "furuta.toml"
    path.write_text("[plant]\ntype = 'furuta'\n\n[controller]\ntype = 'lqr'\n")
    limits = ["--impulse", "0.05", "--force-limit", "10", "--track-limit", "1"]
    assert cli.main(["tune", "cascade", str(path), "--outer", "theta", "--output", "alpha", *limits]) == 0
    printed = capsys.readouterr().out
    assert printed.startswith(
        "cascade tuned on the linear model at the operating point (theta = 0, alpha = 0, theta_dot = 0, "
        "alpha_dot = 0; voltage = 0) for an impulse of 0.05 at the input 'voltage' within +-10 V (voltage) "
        "and +-1 rad (theta): outer loop on theta kp=-"
    )
    assert "-> inner PID on alpha kp=" in printed and "phase margin" in printed
