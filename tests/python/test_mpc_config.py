"""[controller] type = "mpc": the config's keys, `blockbridge run` / `tune mpc`, the summary's solve times."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from blockbridge import cli, config

ROOT = Path(__file__).resolve().parents[2]
TRACK_EXAMPLE = ROOT / "examples" / "mpc_track_limits.toml"
ARM_EXAMPLE = ROOT / "examples" / "mpc_rotary_arm.toml"
MPC = "[controller]\ntype = 'mpc'\nsample_time = 0.02\nhorizon = 10\n"


def _run(path: Path, out: Path, capsys: pytest.CaptureFixture[str]) -> tuple[int, str, dict]:
    code = cli.main(["run", str(path), "--out", str(out), "--no-progress"])
    printed = capsys.readouterr().out
    return code, printed, json.loads((out / "summary.json").read_text())


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[controller]\ntype = 'mpc'\nhorizon = 10\n", "type = 'mpc' needs sample_time (s)"),
        ("[controller]\ntype = 'mpc'\nsample_time = 0.02\n", "type = 'mpc' needs horizon"),
        (MPC.replace("10", "0"), "[controller] horizon = 0: expected a whole number from 1 to 10000"),
        (MPC.replace("10", "2.5"), "[controller] horizon = 2.5: expected a whole number"),
        (MPC + "x_max = [0.3, 1.0]\n", "[controller] x_max = [0.3, 1.0]: expected 4 numbers"),
        (MPC + "q = [1, 1, -1, 1]\n", "[controller] q = [1.0, 1.0, -1.0, 1.0]: expected weights >= 0"),
        (MPC + "soft_state = 'yes'\n", "[controller] soft_state = 'yes': expected true or false"),
        (MPC + "max_iter = 0\n", "[controller] max_iter = 0: expected a whole number from 1"),
        (MPC + "kp = 3\n", "[controller]: unknown key 'kp' (known: at, horizon, max_iter, q, qn, r, ref"),
        (MPC + "u_min = 5.0\nu_max = -5.0\n", "type = 'mpc': mpc: u_min > u_max for 'force' (5 > -5)"),
        (MPC + "x_min = [nan, 0, 0, 0]\n", "[controller] x_min = nan: expected a number"),
    ],
)
def test_config_errors_name_the_key(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, message: str
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert cli.main(["run", str(path), "--out", str(tmp_path / "o"), "--no-progress"]) == cli.EXIT_USAGE
    assert message in capsys.readouterr().err


def test_the_keys_reach_the_design(tmp_path: Path) -> None:
    path = tmp_path / "mpc.toml"
    path.write_text(
        MPC + "qn = [1, 2, 3, 4]\nu_max = 9.0\nsoft_state = false\nmax_iter = 77\nslack_weight = 5.0\n"
    )
    options = config.load(path).controller.mpc
    assert options == config.MpcOptions(
        horizon=10, qn=(1.0, 2.0, 3.0, 4.0), u_max=9.0, soft_state=False, max_iter=77, slack_weight=5.0
    )


def test_the_track_example_stays_within_the_rig_and_reports_its_solve_times(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, printed, summary = _run(TRACK_EXAMPLE, tmp_path / "a", capsys)
    assert code == 0 and summary["within_rig_limits"] and summary["stop"] == "completed"
    assert summary["peak_abs_x_m"] < 0.35 and summary["peak_abs_controller_force_n"] <= 15.0
    stats = summary["mpc"]
    assert stats["samples"] == 301 and stats["fallbacks"] == 0 and stats["sample_period_s"] == 0.02
    assert stats["solve_time_mean_s"] <= stats["solve_time_p99_s"] <= stats["solve_time_max_s"]
    assert stats["period_used_max"] == pytest.approx(stats["solve_time_max_s"] / 0.02)
    assert 1 <= stats["iterations_mean"] <= stats["iterations_max"] <= 500
    assert 0 < stats["cpu_time_mean_s"] <= stats["cpu_time_p99_s"] <= stats["cpu_time_max_s"]
    assert "MPC solve mean/p99/max" in printed and "of the 20 ms period" in printed
    assert "MPC solve CPU time" in printed
    assert "MPC fallbacks to LQR     0 of 301 samples" in printed
    # the same run again: the same bytes
    _run(TRACK_EXAMPLE, tmp_path / "b", capsys)
    assert (tmp_path / "a" / "log.csv").read_bytes() == (tmp_path / "b" / "log.csv").read_bytes()


def test_the_lqr_of_the_same_weights_leaves_the_track(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text = TRACK_EXAMPLE.read_text().replace('type = "mpc"', 'type = "lqr"')
    kept = [line for line in text.splitlines() if not line.startswith(("horizon", "x_min", "x_max"))]
    path = tmp_path / "lqr.toml"
    path.write_text("\n".join(kept) + "\n")
    code, _, summary = _run(path, tmp_path / "o", capsys)
    assert code == cli.EXIT_STOPPED and not summary["within_rig_limits"]
    assert "track limit" in summary["reason"] and "mpc" not in summary


def test_the_rotary_example_keeps_the_arm_within_its_bound(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code, printed, summary = _run(ARM_EXAMPLE, tmp_path / "mpc", capsys)
    assert code == 0 and summary["stop"] == "completed" and summary["mpc"]["fallbacks"] == 0
    assert summary["signals"]["theta"]["peak_abs"] < 0.5 + 2e-3  # the soft bound, met to 2 mrad
    assert abs(summary["signals"]["alpha"]["final"]) < 1e-3 and "MPC iterations" in printed
    lqr = ARM_EXAMPLE.read_text().replace('type = "mpc"', 'type = "lqr"')
    lqr = "\n".join(line for line in lqr.splitlines() if not line.startswith(("horizon", "u_m", "x_m")))
    (tmp_path / "lqr.toml").write_text(lqr + "\n")
    _, _, reference = _run(tmp_path / "lqr.toml", tmp_path / "lqr", capsys)
    assert reference["signals"]["theta"]["peak_abs"] > 0.6  # what the bound prevents


def test_tune_mpc_shows_the_design(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["tune", "mpc", str(TRACK_EXAMPLE)]) == 0
    printed = capsys.readouterr().out
    assert "MPC (OSQP) every 0.02 s over 50 moves (1 s)" in printed
    assert "x in [-0.35, 0.35] (soft)" in printed and "force in [-15, 15]" in printed
    assert "QP: 304 variables, 404 constraints" in printed
    poles = printed.split("closed-loop poles |z|: [")[1].split("]")[0]
    assert max(float(v) for v in poles.split()) < 1.0


def test_tune_mpc_needs_an_mpc_config(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["tune", "mpc"]) == cli.EXIT_USAGE
    assert (
        "the config's [controller] type is 'cascade'; give one with type = 'mpc'" in capsys.readouterr().err
    )


def test_the_summary_of_a_run_without_an_mpc_has_no_solve_times(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "lqr.toml"
    path.write_text("[run]\nduration = 0.5\n[controller]\ntype = 'lqr'\n")
    code, printed, summary = _run(path, tmp_path / "o", capsys)
    # (0.5 s is too short for the LQR to settle: the verdict says so, and the exit status)
    assert code == cli.EXIT_GOAL_NOT_REACHED and "mpc" not in summary and "MPC" not in printed
    assert np.isfinite(summary["peak_abs_x_m"])


MPC_VALUES = st.one_of(
    st.booleans(),
    st.integers(min_value=-3, max_value=60),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from(["mpc", "inf", "x"]),
    st.lists(st.floats(allow_nan=True, allow_infinity=True) | st.integers(-2, 2), max_size=5),
)


@settings(max_examples=120, derandomize=True, deadline=None, database=None)
@given(
    st.dictionaries(
        st.sampled_from(["q", "r", "sample_time", *config.MPC_KEYS]) | st.text(max_size=4),
        MPC_VALUES,
        max_size=8,
    )
)
@example({"sample_time": 0.01, "horizon": 5, "x_min": [math.inf, 0, 0, 0]})
@example({"sample_time": 0.01, "horizon": 5, "slack_weight": math.inf})
@example({"sample_time": 0.01, "horizon": 5, "r": math.inf})
def test_any_mpc_table_is_a_controller_or_a_config_error(table: dict) -> None:
    """Parsed and then designed (as `blockbridge run` does before the run): a ConfigError or a block."""
    from blockbridge import case_study, models

    try:
        cfg = config.parse({"controller": {"type": "mpc", **table}}, "<fuzz>")
        make, _ = case_study.controller_factory(cfg, models.CartPoleParams())
    except config.ConfigError as err:
        assert str(err).startswith("config ") and "\n" not in str(err), str(err)
        return
    assert make().dt == cfg.controller.sample_time
