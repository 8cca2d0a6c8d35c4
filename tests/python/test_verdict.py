"""Honest success: the verdict on a run (blockbridge.verdict), the [goal] table and the exit status."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

import blockbridge as bb
from blockbridge import case_study, cli, config, goal, mechanism_run, models, verdict
from blockbridge.errors import ConfigError
from blockbridge.result import Result
from blockbridge.sweep import metrics

DATA = Path(__file__).resolve().parent.parent / "data" / "urdf"
needs_urdf = pytest.mark.skipif(not hasattr(bb, "UrdfPlant"), reason="this build has no bb.UrdfPlant")

# A state feedback regulating to `ref` (u = -K (x - ref)): a Python block, so that the config
# says where it regulates to, whatever the built-in controllers take.
REGULATOR = """
from typing import Any

import numpy as np

import blockbridge as bb


class Regulator(bb.Block):
    def __init__(self, k: list[float], ref: list[float], states: list[str], output: str) -> None:
        super().__init__(
            inputs=dict.fromkeys(states, 1), outputs={output: 1}, name="controller", direct_feedthrough=True
        )
        self.k, self.ref, self.states, self.port = np.array(k), np.array(ref), states, output

    def outputs(self, ctx: bb.Context, u: Any, y: Any) -> None:
        x = np.array([u[s][0] for s in self.states])
        y[self.port][0] = -float(self.k @ (x - self.ref))
"""
UPRIGHT = {"shoulder.q": math.pi, "elbow.q": 0.0, "shoulder.qd": 0.0, "elbow.qd": 0.0}


def _result(t: np.ndarray, stop: str = "completed", **signals: np.ndarray) -> Result:
    return Result(t=t, signals=dict(signals), stop=stop)


def _last_outside(t: np.ndarray, error: np.ndarray, band: float) -> float:
    """The settling time as a loop from the end: the time of the last sample outside the band."""
    for i in range(len(t) - 1, -1, -1):
        if not abs(error[i]) <= band:
            return float(t[i] - t[0])
    return 0.0


# -- assess on logs of known shape -----------------------------------------------------------------
def test_a_decaying_state_settles_when_the_exponential_says_and_holds_to_the_end() -> None:
    t = np.arange(0, 5001) * 1e-3
    x = 0.2 * np.exp(-2.0 * t)
    v = verdict.assess(_result(t, x=x), verdict.Goal.of({"x": 0.0}, 0.01), ["x"])
    # 0.2 e^(-2 t) = 0.01 at t = ln(20) / 2 = 1.4979 s; the last sample outside is the one before
    assert v.status == verdict.GOAL_REACHED and v.ok
    assert math.log(20) / 2 - 1e-3 <= v.settling_time <= math.log(20) / 2
    assert v.held == pytest.approx(5.0 - v.settling_time) and v.hold == pytest.approx(0.5)  # a tenth of 5 s
    assert v.states["x"].final_error == pytest.approx(0.2 * math.exp(-10.0))
    held_too_short = verdict.assess(_result(t, x=x), verdict.Goal.of({"x": 0.0}, 0.01, hold=4.0), ["x"])
    assert held_too_short.status == verdict.GOAL_NOT_REACHED and not held_too_short.ok
    assert "held 3.5 s of the 4 s required" in held_too_short.line()


def test_a_state_that_never_enters_its_band_is_not_reached_and_a_runaway_rate_is_diverged() -> None:
    t = np.arange(0, 1001) * 1e-3
    offset = verdict.assess(_result(t, x=np.full_like(t, 0.5)), verdict.Goal.of({"x": 0.0}, 0.1), ["x"])
    assert offset.status == verdict.GOAL_NOT_REACHED and offset.settling_time is None
    assert offset.reasons == ("x ended at 0.5 m, outside 0 +- 0.1 m",)
    rate = np.where(t > 0.5, verdict.SPEED_RUNAWAY + 1.0, 0.0)
    spun = verdict.assess(
        _result(t, x=np.zeros_like(t), x_dot=rate), verdict.Goal.of({"x": 0.0}, 0.1), ["x", "x_dot"]
    )
    assert spun.status == verdict.DIVERGED and "x_dot reached 51 m/s" in spun.line()
    brisk = np.where(t > 0.5, verdict.SPEED_RUNAWAY - 1.0, 0.0)  # fast, but sane: not judged here
    fine = verdict.assess(
        _result(t, x=np.zeros_like(t), x_dot=brisk), verdict.Goal.of({"x": 0.0}, 0.1), ["x", "x_dot"]
    )
    assert fine.status == verdict.GOAL_REACHED
    nan = verdict.assess(
        _result(t, x=np.where(t > 0.2, np.nan, 0.0)), verdict.Goal.of({"x": 0.0}, 0.1), ["x"]
    )
    assert nan.status == verdict.DIVERGED and nan.reasons[0] == "x is not finite from t = 0.201 s"


def test_an_input_at_its_limit_for_most_of_the_run_is_diverged_and_a_short_saturation_is_not() -> None:
    t = np.arange(0, 1001) * 1e-3
    goal_ = verdict.Goal.of({"x": 0.0}, 0.1)
    pinned = np.where(t < 0.6, 15.0, 1.0)  # 600 of 1001 samples at the limit
    v = verdict.assess(_result(t, x=np.zeros_like(t), force=pinned), goal_, ["x"], {"force": 15.0})
    assert v.status == verdict.DIVERGED
    assert v.inputs["force"].fraction_at_limit == pytest.approx(600 / 1001)
    assert "force at its limit 15 N for 60 % of the run" in v.line()
    short = np.where(t < 0.1, -15.0, 1.0)
    ok = verdict.assess(_result(t, x=np.zeros_like(t), force=short), goal_, ["x"], {"force": 15.0})
    assert ok.status == verdict.GOAL_REACHED and ok.inputs["force"].peak_abs == 15.0


def test_a_run_that_stopped_early_did_not_hold_its_goal_and_no_goal_is_judged_ok() -> None:
    t = np.arange(0, 101) * 1e-2
    stopped = _result(t, stop="stop condition", x=np.zeros_like(t))
    v = verdict.assess(stopped, verdict.Goal.of({"x": 0.0}, 0.1), ["x"])
    assert v.status == verdict.GOAL_NOT_REACHED and "the run stopped at t = 1 s (stop condition)" in v.line()
    none = verdict.assess(stopped, None, ["x"], no_goal="no controller and no [goal]")
    assert none.status == verdict.NO_GOAL and none.ok
    assert none.line() == "no goal (no controller and no [goal])"


def test_the_plants_input_limits_are_read_from_what_each_plant_exposes(tmp_path: Path) -> None:
    assert verdict.input_limits(bb.CartPole(force_limit=15.0)) == {"force": 15.0}
    assert verdict.input_limits(bb.CartPole()) == {"force": math.inf}
    if hasattr(bb, "RotaryPendulum"):
        assert verdict.input_limits(bb.RotaryPendulum(voltage_limit=6.0)) == {"voltage": 6.0}
    if hasattr(bb, "UrdfPlant"):
        text = (DATA / "double_pendulum.urdf").read_text()
        limited = text.replace(
            '<axis xyz="0 1 0"/>\n  </joint>\n</robot>',
            '<axis xyz="0 1 0"/>\n    <limit effort="2.5" velocity="0"/>\n  </joint>\n</robot>',
        )
        assert limited != text
        plant = bb.UrdfPlant(limited, actuated=["shoulder", "elbow"])
        assert verdict.input_limits(plant) == {"shoulder.effort": math.inf, "elbow.effort": 2.5}
        zero = bb.UrdfPlant(limited.replace('effort="2.5"', 'effort="0"'), actuated=["elbow"])
        assert verdict.input_limits(zero) == {"elbow.effort": math.inf}  # 0: no limit, as the plant reads it


# -- the config's goal and the CLI -------------------------------------------------------------
def _double_pendulum_config(tmp_path: Path, ref: dict[str, float], duration: float, extra: str = "") -> Path:
    """The double pendulum (an external-style URDF: upright is shoulder.q = pi) released 0.1 rad
    from upright under an LQR designed at the upright (scipy's Riccati solution on the plant's
    linearization there) that regulates to `ref`; the [goal] is the upright."""
    (tmp_path / "double_pendulum.urdf").write_text((DATA / "double_pendulum.urdf").read_text())
    (tmp_path / "ctrl.py").write_text(REGULATOR)
    upright = bb.UrdfPlant(DATA / "double_pendulum.urdf", actuated=["shoulder"], q0={"shoulder": math.pi})
    sys_ = models.linearize_plant(upright)
    a, b = np.asarray(sys_.A), np.asarray(sys_.B)
    p = scipy.linalg.solve_continuous_are(a, b, np.diag([100.0, 100.0, 1.0, 1.0]), np.eye(1))
    k = (b.T @ p).ravel().tolist()
    states = list(upright.state_names)
    targets = ", ".join(f'"{s}" = {v!r}' for s, v in UPRIGHT.items())
    text = (
        f"[run]\nduration = {duration}\n"
        '[plant]\ntype = "urdf"\nurdf = "double_pendulum.urdf"\nactuated = ["shoulder"]\n'
        f"q0 = {{ shoulder = {math.pi - 0.1!r} }}\n"
        '[controller]\ntype = "ctrl.py:Regulator"\n'
        f"args = {{ k = {k}, ref = {[ref[s] for s in states]}, states = {states}, "
        'output = "shoulder.effort" }\n'
        f"[goal]\nstate = {{ {targets} }}\n{extra}"
    )
    path = tmp_path / "run.toml"
    path.write_text(text)
    return path


@needs_urdf
def test_a_double_pendulum_balanced_upright_reaches_its_goal_when_the_log_says(tmp_path: Path) -> None:
    cfg = config.load(_double_pendulum_config(tmp_path, UPRIGHT, 2.5, "hold = 0.5\n"))
    case = case_study.run(cfg)
    g = case.summary["goal"]
    assert g["verdict"] == verdict.GOAL_REACHED and g["source"] == "[goal]" and g["hold_s"] == 0.5
    t = case.result.t
    settle = max(_last_outside(t, case.result[s] - v, 0.01) for s, v in UPRIGHT.items())
    assert g["settling_time_s"] == pytest.approx(settle, abs=1e-12) and settle < 2.0
    assert g["held_s"] == pytest.approx(2.5 - settle)
    for s, v in UPRIGHT.items():
        assert g["states"][s]["final_error"] == pytest.approx(abs(case.result[s][-1] - v), abs=1e-15)


@needs_urdf
def test_regulating_to_the_hanging_pose_is_diverged_and_blockbridge_run_exits_non_zero(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    hanging = dict.fromkeys(UPRIGHT, 0.0)  # linearized upright, regulating to the zero state
    path = _double_pendulum_config(tmp_path, hanging, 1.0)
    code = cli.main(["run", str(path), "--out", str(tmp_path / "out"), "--no-progress"])
    printed = capsys.readouterr().out
    assert code == cli.EXIT_GOAL_NOT_REACHED != cli.EXIT_USAGE
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["stop"] == "completed" and summary["goal"]["verdict"] == verdict.DIVERGED
    qd = np.load(tmp_path / "out" / "log.npz")["elbow.qd"]
    assert np.abs(qd).max() > verdict.SPEED_RUNAWAY  # the log agrees: it spun
    assert "DIVERGED ([goal]): " in printed
    assert "a runaway past 50" in printed


@needs_urdf
def test_a_pendulum_pinned_at_its_effort_limit_is_flagged(tmp_path: Path) -> None:
    (tmp_path / "pendulum.urdf").write_text((DATA / "pendulum.urdf").read_text())
    (tmp_path / "ctrl.py").write_text(REGULATOR)
    path = tmp_path / "pinned.toml"
    path.write_text(
        '[run]\nduration = 2.0\n[plant]\ntype = "urdf"\nurdf = "pendulum.urdf"\nq0 = { swing = 0.3 }\n'
        "effort_limits = { swing = 0.01 }\n"  # N m: a sixtieth of gravity's 0.58 N m at 0.3 rad
        '[controller]\ntype = "ctrl.py:Regulator"\n'
        'args = { k = [20.0, 2.0], ref = [0.0, 0.0], states = ["swing.q", "swing.qd"], '
        'output = "swing.effort" }\n'
    )
    case = case_study.run(config.load(path))
    g = case.summary["goal"]
    assert g["source"] == ""  # a Python block without [goal]: no goal, yet its pinned input is judged
    effort = np.abs(case.result["swing.effort"])
    fraction = float(np.mean(effort >= 0.01))
    assert fraction > verdict.PINNED_FRACTION
    assert g["verdict"] == verdict.DIVERGED
    assert g["inputs"]["swing.effort"] == {
        "limit": 0.01,
        "peak_abs": pytest.approx(0.01),
        "peak_abs_asked": None,
        "fraction_at_limit": pytest.approx(fraction),
    }
    assert f"swing.effort at its limit 0.01 for {100 * fraction:.0f} % of the run" in g["text"]
    row = metrics.of_case(case)  # a sweep's sample of it: completed, but no success
    assert row["verdict"] == verdict.DIVERGED and row["stop"] == "completed" and row["success"] is False


@needs_urdf
def test_a_run_without_a_controller_or_a_goal_says_it_has_none_and_exits_0(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "pendulum.urdf").write_text((DATA / "pendulum.urdf").read_text())
    path = tmp_path / "free.toml"
    path.write_text(
        '[run]\nduration = 0.5\n[plant]\ntype = "urdf"\nurdf = "pendulum.urdf"\nq0 = { swing = 0.3 }\n'
    )
    assert cli.main(["run", str(path), "--out", str(tmp_path / "out"), "--no-progress"]) == 0
    assert "no goal (no controller and no [goal])" in capsys.readouterr().out
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["goal"]["verdict"] == verdict.NO_GOAL


@pytest.mark.parametrize(
    ("table", "message"),
    [
        (
            "[goal]\nstate = { theta = 0.0 }\n",
            "config [goal] state: 'theta' is not a state of this plant (states: x,",
        ),
        ("[goal]\ntolerance = 0.0\n", "[goal] tolerance = 0.0: expected a tolerance > 0 or a table of state"),
        (
            "[goal]\nstate = { phi = 0.0 }\ntolerance = { x = 0.1 }\n",
            "[goal] tolerance: 'x' is not a goal state",
        ),
        ("[goal]\nhold = -1.0\n", "[goal] hold = -1.0: expected a value >= 0"),
        ("[goal]\nspeed = 1.0\n", "[goal]: unknown key 'speed'"),
        (
            "[plant]\ntype = 'furuta'\n[goal]\ntolerance = 0.1\n",
            "config [goal]: without a built-in controller (pid, cascade, lqr, mpc) there is no operating "
            "point to aim at; name the target: state = { theta = ... }",
        ),
    ],
)
def test_goal_errors_name_the_key(tmp_path: Path, table: str, message: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(table)
    with pytest.raises(ConfigError) as err:
        case_study.build_simulation(config.load(path))  # before anything runs
    assert message in str(err.value)


def test_a_goal_table_picks_the_states_judged_and_their_tolerances(tmp_path: Path) -> None:
    path = tmp_path / "goal.toml"
    path.write_text("[goal]\nstate = { phi = 0.0, x = 0.05 }\ntolerance = { x = 0.2 }\nhold = 2.0\n")
    cfg = config.load(path)
    g = goal.goal_of(cfg, bb.CartPole(), mechanism_run.goal_point)
    assert g == verdict.Goal({"phi": 0.0, "x": 0.05}, {"phi": cfg.settle_band, "x": 0.2}, 2.0, "[goal]")
    path.write_text("[goal]\ntolerance = 0.05\n")  # no state: the operating point, every state
    g = goal.goal_of(config.load(path), bb.CartPole(), mechanism_run.goal_point)
    assert g.state == dict.fromkeys(("x", "x_dot", "phi", "phi_dot"), 0.0) and set(g.tolerance.values()) == {
        0.05
    }
