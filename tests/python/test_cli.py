"""The `blockbridge` command: the default case study, config validation, the other commands."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest
import tomllib

import blockbridge as bb
from blockbridge import block_reference, cli, config


def blockbridge(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "blockbridge.cli", *args], capture_output=True, text=True, cwd=cwd, timeout=300
    )


@pytest.fixture(scope="module")
def default_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[subprocess.CompletedProcess[str], Path]:
    out = tmp_path_factory.mktemp("case") / "out"
    return blockbridge("run", "--out", str(out), "--animate", "--no-progress"), out


def test_default_run_writes_every_output(default_run: tuple) -> None:
    proc, out = default_run
    assert proc.returncode == 0, proc.stderr
    for name in (
        "log.csv",
        "log.npz",
        "summary.json",
        "angle.png",
        "actuator.png",
        "cart.png",
        "cartpole.gif",
    ):
        assert (out / name).stat().st_size > 0, name
    header = (out / "log.csv").read_text().splitlines()[0].split(",")
    assert header[:6] == ["t", "x", "x_dot", "phi", "phi_dot", "force"]
    assert len((out / "log.csv").read_text().splitlines()) == 1 + 10001
    assert "settled in" in proc.stdout  # the summary table


def test_default_run_stays_upright_and_settles_after_each_impulse(default_run: tuple) -> None:
    _, out = default_run
    summary = json.loads((out / "summary.json").read_text())
    assert summary["stop"] == "completed" and summary["upright"]
    assert [d["time"] for d in summary["disturbances"]] == [2.0, 6.0]
    for d in summary["disturbances"]:
        assert d["settling_time"] is not None and d["settling_time"] < 3.0, d
    data = np.load(out / "log.npz")
    t, phi = data["t"], data["phi"]
    for hit in (2.0, 6.0):
        assert np.abs(phi[(t > hit) & (t < hit + 0.3)]).max() > 0.05  # the kick was felt
        assert np.all(np.abs(phi[(t > hit + 3.0) & (t < hit + 4.0)]) < 0.01)
    assert summary["steps"] == 10001 and summary["real_time_factor"] > 1


def test_default_run_stays_within_the_rigs_limits_and_recovers_after_each_tap(default_run: tuple) -> None:
    proc, out = default_run
    summary = json.loads((out / "summary.json").read_text())
    data = np.load(out / "log.npz")
    t, x = data["t"], data["x"]
    # the rig (case_study.toml): +-0.4 m of track, 15 N of force
    assert summary["track_limit_m"] == 0.4 and summary["force_limit_n"] == 15.0
    assert np.abs(x).max() < 0.4 and np.abs(data["controller_force"]).max() <= 15.0
    assert summary["within_rig_limits"] is True
    assert summary["track_used"] == pytest.approx(np.abs(x).max() / 0.4, abs=1e-6)
    for d in summary["disturbances"]:
        assert d["recovered"] is True, d
    for hit in (2.0, 6.0):  # the cart is back at the centre before the next tap
        assert np.abs(x[(t > hit) & (t < hit + 0.5)]).max() > 0.1  # the tap moved it
        assert np.all(np.abs(x[(t > hit + 3.0) & (t < hit + 4.0)]) < 0.02)
    assert "within the rig's limits  yes" in proc.stdout and "of the track" in proc.stdout
    # tuned for the disturbance that is applied, and the note says which
    assert "for a 0.05 N*s impulse at the pendulum tip" in summary["controller"]
    assert "NOT the disturbance" not in summary["controller"]


def test_default_run_says_it_reached_its_goal_when_its_log_says(default_run: tuple) -> None:
    proc, out = default_run
    assert proc.returncode == 0, proc.stderr
    goal = json.loads((out / "summary.json").read_text())["goal"]
    assert goal["verdict"] == "goal reached" and goal["source"] == "the controller's operating point"
    assert "goal reached (the controller's operating point): settled at t =" in proc.stdout
    data = np.load(out / "log.npz")
    t = data["t"]
    # upright at rest, the cart at the centre, each within the 0.01 settle band: the last sample
    # outside any band, from the log itself
    outside = np.zeros(t.size, dtype=bool)
    for name in ("x", "x_dot", "phi", "phi_dot"):
        outside |= np.abs(data[name]) > 0.01
    settled = float(t[np.flatnonzero(outside)[-1]])
    assert goal["settling_time_s"] == pytest.approx(settled, abs=1e-9) and 6.0 < settled < 9.0
    assert goal["held_s"] == pytest.approx(10.0 - settled) and goal["hold_s"] == pytest.approx(1.0)
    assert goal["inputs"]["force"]["limit"] == 15.0
    assert goal["inputs"]["force"]["peak_abs"] == pytest.approx(np.abs(data["force"]).max())
    assert goal["inputs"]["force"]["peak_abs_asked"] == pytest.approx(np.abs(data["controller_force"]).max())


def test_the_papers_angle_only_loop_drifts_off_the_track(tmp_path: Path) -> None:
    config_path = Path(__file__).resolve().parents[2] / "examples" / "paper_angle_only.toml"
    proc = blockbridge("run", str(config_path), "--out", str(tmp_path), "--no-progress")
    assert proc.returncode == 1, proc.stderr  # a stop condition: the end of the track
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["within_rig_limits"] is False
    assert summary["reason"].startswith("track limit")
    assert summary["disturbances"][0]["recovered"] is False
    assert "does not hold the cart" in summary["controller"]
    assert "within the rig's limits  NO" in proc.stdout


def test_tuning_for_another_disturbance_says_so(tmp_path: Path) -> None:
    path = tmp_path / "other.toml"
    tune = "tune = { peak_phi = 0.1, settling_time = 2.0, impulse = 1.0, disturbance = 'cart' }"
    path.write_text(f"[controller]\ntype = 'pid'\n{tune}\n")
    proc = blockbridge("tune", "pid", str(path))
    assert proc.returncode == 0, proc.stderr
    assert (
        "1 N*s impulse at the cart (NOT the disturbance the run applies: 0.05 N*s at the tip" in proc.stdout
    )


def test_plots_are_real_images(default_run: tuple) -> None:
    _, out = default_run
    for name in ("angle.png", "actuator.png", "cart.png"):
        image = matplotlib.image.imread(out / name)
        assert image.shape[0] >= 300 and image.shape[1] >= 600, name
        # Not blank: many distinct colours, and plotted pixels are not all background.
        flat = image[..., :3].reshape(-1, 3)
        assert len(np.unique(np.round(flat, 2), axis=0)) > 20, name
        assert (flat.min(axis=1) < 0.5).mean() > 0.005, name


def test_a_config_overrides_the_case_study(tmp_path: Path) -> None:
    path = tmp_path / "heavier.toml"
    path.write_text("[plant]\nM = 1.0\n[[disturbances]]\ntime = 1.0\nvalue = 0.5\n")
    cfg = config.load(path)
    assert cfg.plant["M"] == 1.0 and cfg.plant["phi0"] == 0.1  # merged key by key
    assert [d.time for d in cfg.disturbances] == [1.0]  # replaced as a whole
    assert cfg.controller == config.load().controller


def test_config_default_round_trips(tmp_path: Path) -> None:
    proc = blockbridge("config", "--default")
    assert proc.returncode == 0
    path = tmp_path / "case.toml"
    path.write_text(proc.stdout)
    assert config.load(path) == config.CaseConfig(**{**config.load().__dict__, "source": str(path)})


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[plant]\nM = 'heavy'\n", "[plant] M = 'heavy': expected a number"),
        ("[plant]\nmass = 1.0\n", "[plant]: unknown key 'mass'"),
        ("[plant]\nM = -0.5\n", "[plant] M = -0.5: expected a value in [1e-06, 1e+06] kg (cart mass)"),
        ("[controller]\ntype = 'mpc'\n", "[controller] type = 'mpc'"),
        ("[[disturbances]]\nkind = 'kick'\ntime = 1\nvalue = 1\n", "kind = 'kick'"),
        ("[run]\nduration = -1\n", "[run] duration = -1.0"),
    ],
)
def test_config_errors_name_the_key(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    proc = blockbridge("run", str(path), "--out", str(tmp_path / "o"))
    assert proc.returncode == 2
    assert message in proc.stderr, proc.stderr


def test_a_python_controller_is_imported_only_by_reference(tmp_path: Path) -> None:
    module = tmp_path / "my_controllers.py"
    module.write_text(
        "import blockbridge as bb\n"
        "class Pd(bb.Block):\n"
        "    def __init__(self, kp=100.0, kd=20.0):\n"
        "        super().__init__(inputs={'phi': 1, 'phi_dot': 1}, outputs={'force': 1})\n"
        "        self.kp, self.kd = kp, kd\n"
        "    def outputs(self, ctx, u, y):\n"
        "        y['force'][0] = -self.kp * u['phi'].item() - self.kd * u['phi_dot'].item()\n"
    )
    cfg = tmp_path / "pd.toml"
    cfg.write_text(
        "disturbances = []\n[run]\nduration = 2.0\n[plant]\nphi0 = 0.1\n"
        "[controller]\ntype = 'my_controllers:Pd'\nargs = { kp = 120.0 }\n"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")])}
    args = [
        sys.executable,
        "-m",
        "blockbridge.cli",
        "run",
        str(cfg),
        "--out",
        str(tmp_path / "o"),
        "--no-progress",
    ]
    proc = subprocess.run(args, capture_output=True, text=True, cwd=tmp_path, timeout=120, env=env)
    assert proc.returncode == 0, proc.stderr
    assert "Python block my_controllers:Pd" in proc.stdout


def test_realtime_paces_to_the_wall_clock(tmp_path: Path) -> None:
    cfg = tmp_path / "short.toml"
    cfg.write_text(
        # (at rest upright: the goal is held from the start, so the exit status is 0)
        "[run]\nduration = 0.5\n[plant]\nphi0 = 0.0\n[controller]\ntype = 'pid'\nkp = 100\nkd = 20\n"
    )
    start = time.perf_counter()
    assert cli.main(["run", str(cfg), "--out", str(tmp_path / "o"), "--realtime", "--no-progress"]) == 0
    elapsed = time.perf_counter() - start
    assert 0.45 < elapsed < 3.0  # about 0.5 s of wall time, plus start-up and plotting


def test_model_tune_and_compare_commands(tmp_path: Path) -> None:
    model = blockbridge("model")
    assert model.returncode == 0 and "31.18" in model.stdout and "4.545 s" in model.stdout
    lqr = blockbridge("tune", "lqr")
    assert lqr.returncode == 0 and "-70.7107" in lqr.stdout
    pid = blockbridge("tune", "pid")
    assert pid.returncode == 0 and "kp=" in pid.stdout and "settling" in pid.stdout
    # both gain margins, named, as factors and in dB with their frequencies; the phase margin
    assert "gain margin down x" in pid.stdout and " dB) at " in pid.stdout and ", up x" in pid.stdout
    assert "phase margin" in pid.stdout and " deg at " in pid.stdout
    cascade = blockbridge("tune", "cascade")
    assert cascade.returncode == 0 and "position loop kp=" in cascade.stdout and "peak |x|" in cascade.stdout
    # the default cascade (two blocks) compares like any controller
    default = blockbridge("compare", "--out", str(tmp_path / "default"))
    assert default.returncode == 0, default.stderr
    assert (tmp_path / "default" / "compare.png").stat().st_size > 0
    paper = Path(__file__).resolve().parents[2] / "examples" / "paper_angle_only.toml"
    compare = blockbridge("compare", str(paper), "--out", str(tmp_path))
    assert compare.returncode == 0, compare.stderr
    assert (tmp_path / "compare.png").stat().st_size > 0


EXTRA = """
[run]
duration = 1.0
log = ["sat.y"]
[controller]
type = "pid"
kp = 100.0
ki = 20.0
kd = 20.0
[[blocks]]
type = "saturation"
name = "sat"
lower = -3.0
upper = 3.0
[[connections]]
from = "plant.phi"
to = "controller.phi"
[[connections]]
from = "controller.force"
to = "sat.u"
[[connections]]
from = "sat.y"
to = "plant.force"
"""


def test_extra_blocks_wiring_and_log(tmp_path: Path) -> None:
    from blockbridge import case_study

    path = tmp_path / "extra.toml"
    path.write_text(EXTRA)
    case = case_study.run(config.load(path))
    force, limited = case.result["controller_force"], case.result["sat.y"]
    np.testing.assert_array_equal(limited, np.clip(force, -3.0, 3.0))
    np.testing.assert_array_equal(case.result["force"], limited)  # no low-pass: the config wired around it
    assert np.abs(force).max() > 3.0


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (('type = "saturation"', 'type = "lead_lag"'), "type = 'lead_lag': expected one of"),
        (("upper = 3.0", "upper = 3.0\nceiling = 1.0"), "'sat' (saturation): bad arguments"),
        (('to = "sat.u"', 'to = "sat"'), "to = 'sat': expected 'block.port'"),
        (('to = "sat.u"', 'to = "nobody.u"'), "no block 'nobody'"),
        (('log = ["sat.y"]', 'log = "sat.y"'), "log = 'sat.y': expected a list"),
    ],
)
def test_extra_block_errors_name_the_key(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], change: tuple[str, str], message: str
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(EXTRA.replace(*change))
    assert cli.main(["run", str(path), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    assert message in capsys.readouterr().err


def test_compare_command_passes_the_sensors_and_reports_a_failed_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    import blockbridge as bb
    import blockbridge.comparison as compare_module
    real = compare_module.compare
    calls = []

    class FailsOnTheNonlinearModel(bb.Block):
        """A PD controller; the second one made (the nonlinear model's) raises at t = 1.465 s."""

        made = 0

        def __init__(self) -> None:
            super().__init__(inputs={"phi": 1, "phi_dot": 1}, outputs={"force": 1})
            FailsOnTheNonlinearModel.made += 1
            self.fails = FailsOnTheNonlinearModel.made == 2

        def outputs(self, ctx: bb.Context, u: dict, y: dict) -> None:
            if self.fails and ctx.t >= 1.465:
                raise ValueError(f"controller bug at t = {ctx.t:.3f} s")
            y["force"][0] = -100.0 * u["phi"].item() - 20.0 * u["phi_dot"].item()

    def failing_case(*args: object, **options: object) -> object:
        # Records what the command asked for, and answers with an issue-10.4 case (nonlinear run fails).
        calls.append(options)
        return real(FailsOnTheNonlinearModel, None, [bb.impulse(1.0, 0.05)], duration=2.0)

    monkeypatch.setattr(compare_module, "compare", failing_case)
    path = tmp_path / "noisy.toml"
    path.write_text(  # gains given, so nothing is tuned: the runs come from failing_case
        '[plant]\nsensors = { phi = { noise_std = 0.002 } }\n[controller]\ntype = "pid"\nkp = 100.0\n'
    )
    assert cli.main(["compare", str(path), "--out", str(tmp_path)]) == cli.EXIT_STOPPED
    (options,) = calls
    assert options["sensors"]["phi"].noise_std == 0.002  # the config's sensor noise reaches the plants
    captured = capsys.readouterr()
    assert "the nonlinear run failed at t = 1.464 s, kept up to there: " in captured.err  # last full step
    assert "controller bug at t = 1.465 s" in captured.err
    assert "max |phi_linear - phi_ode|" in captured.out  # the runs that succeeded are still compared
    assert (tmp_path / "compare.png").stat().st_size > 0


# -- runs that end early, --out, and what a config may name ---------------------------------
CONTROLLER = """
import math
import time
from pathlib import Path

import blockbridge as bb


class Pd(bb.Block):
    def __init__(self, kp=100.0, kd=20.0, fail_at=-1.0, nan_at=-1.0, marker="", pace=0.0, marker_at=100):
        super().__init__(inputs={"phi": 1, "phi_dot": 1}, outputs={"force": 1})
        self.kp, self.kd, self.fail_at, self.nan_at = kp, kd, fail_at, nan_at
        self.marker, self.pace, self.marker_at = marker, pace, marker_at

    def outputs(self, ctx, u, y):
        if 0 <= self.fail_at <= ctx.t:
            raise ValueError(f"controller gave up at t = {ctx.t:.3f}")
        if self.marker and ctx.step == self.marker_at:
            Path(self.marker).write_text("running")
        time.sleep(self.pace)
        force = -self.kp * u["phi"].item() - self.kd * u["phi_dot"].item()
        y["force"][0] = math.nan if 0 <= self.nan_at <= ctx.t else force
"""


def console_script(*args: str, cwd: Path) -> subprocess.Popen[str]:
    """The installed `blockbridge` command, started elsewhere, with no PYTHONPATH."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    exe = Path(sys.executable).with_name("blockbridge")
    return subprocess.Popen(
        [str(exe), *args], cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def controller_config(folder: Path, controller: str, args: str, duration: float = 2.0) -> Path:
    (folder / "ctrl.py").write_text(CONTROLLER)
    path = folder / "case.toml"
    path.write_text(
        f"[run]\nduration = {duration}\n[controller]\ntype = '{controller}'\nargs = {{ {args} }}\n"
    )
    return path


@pytest.mark.parametrize(
    ("args", "steps", "reason"),
    [
        ("fail_at = 1.0", 1000, "ValueError: controller gave up at t = 1.000"),
        ("nan_at = 0.5", 500, "block 'pd' wrote nan to output 'force' at t = 0.5 s"),
    ],
)
def test_a_failed_run_writes_the_log_summary_and_plots_of_what_ran(
    tmp_path: Path, args: str, steps: int, reason: str
) -> None:
    cfg = controller_config(tmp_path, "ctrl:Pd", args)
    out = tmp_path / "out"
    proc = console_script("run", str(cfg), "--out", str(out), "--no-progress", cwd=Path("/"))
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 1, stderr
    message = stderr.strip().splitlines()
    assert len(message) == 1 and message[0].startswith("blockbridge: the run failed ("), stderr
    assert f"wrote the {steps} steps that ran" in message[0]
    data = np.loadtxt(out / "log.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(data[:, 0], np.arange(steps) * 1e-3, rtol=0, atol=1e-12)  # up to the failure
    summary = json.loads((out / "summary.json").read_text())
    assert summary["stop"] == "error" and summary["reason"].startswith(reason), summary["reason"]
    assert "\nAt:" not in summary["reason"]  # the reason, not a traceback
    assert summary["steps"] == steps
    assert np.load(out / "log.npz")["t"].shape == (steps,)
    for name in ("angle.png", "actuator.png", "cart.png"):
        assert matplotlib.image.imread(out / name).shape[0] >= 300, name


def test_ctrl_c_writes_what_ran_and_exits_130(tmp_path: Path) -> None:
    marker = tmp_path / "running"
    cfg = controller_config(tmp_path, "ctrl.py:Pd", f"marker = '{marker}', pace = 0.001", duration=600.0)
    out = tmp_path / "out"
    proc = console_script("run", str(cfg), "--out", str(out), "--no-progress", cwd=Path("/"))
    try:
        deadline = time.monotonic() + 60
        while not marker.exists():
            assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
            time.sleep(0.01)
        proc.send_signal(signal.SIGINT)  # a real Ctrl-C
        _, stderr = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130, stderr
    assert stderr.strip().splitlines()[-1].startswith("blockbridge: interrupted at t = "), stderr
    summary = json.loads((out / "summary.json").read_text())
    # Steps 0 .. 99 completed before the marker; Ctrl-C may land in step 100 itself.
    assert summary["stop"] == "interrupted" and 100 <= summary["steps"] < 600_001
    data = np.loadtxt(out / "log.csv", delimiter=",", skiprows=1)
    assert data.shape[0] == summary["steps"]
    assert (out / "angle.png").stat().st_size > 0


def test_ctrl_c_in_a_slow_paced_run_writes_what_ran_and_exits_130(tmp_path: Path) -> None:
    marker = tmp_path / "running"
    (tmp_path / "ctrl.py").write_text(CONTROLLER)
    cfg = tmp_path / "slow.toml"
    # At the slowest factor each 50 ms step takes 50 s of wall clock.
    cfg.write_text(
        f"[run]\nduration = 10.0\ndt = 0.05\nrealtime = {config.REALTIME_MIN}\n"
        f"[controller]\ntype = 'ctrl.py:Pd'\nargs = {{ marker = '{marker}', marker_at = 0 }}\n"
    )
    out = tmp_path / "out"
    proc = console_script("run", str(cfg), "--out", str(out), "--no-progress", cwd=Path("/"))
    try:
        deadline = time.monotonic() + 60
        while not marker.exists():
            assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
            time.sleep(0.01)
        time.sleep(0.2)  # into step 0's pacing wait
        proc.send_signal(signal.SIGINT)
        _, stderr = proc.communicate(timeout=30)  # not the 50 s the step would have waited
    finally:
        proc.kill()
    assert proc.returncode == 130, stderr
    last = stderr.strip().splitlines()[-1]
    assert last.startswith("blockbridge: interrupted at t = 0 s; wrote the 1 steps that ran"), stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["stop"] == "interrupted" and summary["steps"] == 1
    assert np.loadtxt(out / "log.csv", delimiter=",", skiprows=1, ndmin=2).shape[0] == 1


@pytest.mark.parametrize("factor", ["1e-9", "0", "2000", "nan", "-1"])
def test_a_realtime_factor_outside_the_sane_range_is_a_usage_error(tmp_path: Path, factor: str) -> None:
    proc = console_script("run", "--realtime", factor, "--out", str(tmp_path / "o"), cwd=tmp_path)
    _, stderr = proc.communicate(timeout=60)  # 1e-9 used to pace the case study for 300 years
    assert proc.returncode == 2, stderr
    assert "--realtime: " in stderr and "between 0.001 and 1000" in stderr, stderr
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("factor", ["1e-09", "2000.0", "inf"])
def test_a_config_realtime_outside_the_sane_range_is_a_config_error(factor: str) -> None:
    expected = rf"\[run\] realtime = {factor}: expected a factor between 0.001 and 1000"
    with pytest.raises(config.ConfigError, match=expected):
        config.parse(config.document(tomllib.loads(f"[run]\nrealtime = {factor}\n")), "case.toml")


def test_a_run_longer_than_its_log_can_hold_is_a_config_error_before_it_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "long.toml"
    path.write_text("[run]\nduration = 1e5\n")  # 1e8 steps of the case study's log: about 6 GiB
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "--out", str(out), "--no-progress"]) == 2  # a failed run (1) before
    err = capsys.readouterr().err
    assert err.startswith("blockbridge: config [run] duration = 100000.0 (dt = 0.001, log_every = 1): "), err
    assert "GiB in memory (limit 4 GiB)" in err and "decimate (log_every)" in err, err
    assert not (out / "summary.json").exists()  # nothing ran, nothing written


def test_out_is_checked_before_the_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    folder_log = tmp_path / "folder_log"
    (folder_log / "log.csv").mkdir(parents=True)
    read_only = tmp_path / "read_only"
    read_only.mkdir()
    read_only.chmod(0o555)
    if os.geteuid() == 0:  # root writes through permissions; /proc is read-only for everyone
        read_only = Path("/proc/blockbridge-out")
    cases = {
        a_file: "exists and is not a folder",
        folder_log: "log.csv' is a folder; the run writes a file there",
        read_only: "cannot write there (",
        a_file / "sub": "cannot write there (Not a directory)",
    }
    for out, message in cases.items():
        start = time.perf_counter()
        assert cli.main(["run", "--out", str(out), "--no-progress"]) == 2, out
        err = capsys.readouterr().err
        assert err.startswith(f"blockbridge: --out {str(out)!r}: ") and message in err, err
        assert time.perf_counter() - start < 5.0  # refused up front, not after a 10 s run


def test_log_every_in_a_config_decimates_the_written_log(tmp_path: Path) -> None:
    path = tmp_path / "every10.toml"
    path.write_text(
        "[run]\nduration = 1.0\nlog_every = 10\n[controller]\ntype = 'pid'\nkp = 100\nki = 20\nkd = 20\n"
    )
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "--out", str(out), "--no-progress"]) == 0
    data = np.loadtxt(out / "log.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(data[:, 0], np.arange(0, 1001, 10) * 1e-3, rtol=0, atol=1e-12)
    assert json.loads((out / "summary.json").read_text())["steps"] == 1001


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[controller]\ntype = 'lqr'\nk = [1, 2, 3, 4]\nq = [1, 1, 1, 1]\n", "either k (the gain) or q/r"),
        ("[controller]\ntype = 'lqr'\nk = [1, 2, 3, 4]\nr = 2.0\n", "either k (the gain) or q/r"),
        ("[run]\nduration = 1.0\ndt = 0.0015\n", "[run] duration = 1.0: is 666.667 steps of dt = 0.0015 s"),
        ("[run]\nlog_every = 0\n", "[run] log_every = 0: expected a whole number from 1"),
        ("[plant]\nseed = 18446744073709551616\n", "seed = 18446744073709551616: expected a whole number"),
        ("[plant]\nsubsteps = 9999999999\n", "substeps = 9999999999: expected a whole number from 1"),
        ("[plant]\nM = " + "9" * 400 + "\n", "M = an integer of 400 digits: expected a number below"),
        ("[run]\nduration = inf\n", "[run] duration = inf: expected a finite number of seconds"),
        ("[controller]\ntype = 'nowhere.py:Pd'\n", "no file"),
        ("[controller]\ntype = 'no_such_module:Pd'\n", "cannot import 'no_such_module'"),
    ],
)
def test_config_gaps_are_errors(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], text: str, message: str
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert cli.main(["run", str(path), "--out", str(tmp_path / "o"), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1, err


def test_a_binary_config_is_an_error_not_a_traceback(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "binary.toml"
    path.write_bytes(b"[run]\nduration = 1.0\n\xff\xfe\x00\x01")
    assert cli.main(["run", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "not a TOML text file (byte 0xff at offset 21 is not UTF-8)" in err, err


def test_a_controller_file_is_found_beside_its_config(tmp_path: Path) -> None:
    (tmp_path / "controllers").mkdir()
    cfg = controller_config(tmp_path / "controllers", "ctrl.py:Pd", "kp = 120.0")
    # Relative to the config file, wherever the command starts.
    cfg.write_text(cfg.read_text().replace("ctrl.py:Pd", "../controllers/ctrl.py:Pd"))
    proc = console_script("run", str(cfg), "--out", str(tmp_path / "o"), "--no-progress", cwd=Path("/"))
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 0, stderr
    assert "Python block ../controllers/ctrl.py:Pd" in stdout


def test_no_controller_lets_the_pendulum_fall_with_zero_force(tmp_path: Path) -> None:
    # type = "none" with the default wiring: zero force, so the pendulum falls from phi0 to the limit.
    path = tmp_path / "none.toml"
    path.write_text("[run]\nduration = 3.0\n[controller]\ntype = 'none'\n")
    out = tmp_path / "out"
    assert cli.main(["run", str(path), "--out", str(out), "--no-progress"]) == cli.EXIT_STOPPED
    summary = json.loads((out / "summary.json").read_text())
    assert summary["stop"] == "stop condition" and "phi limit" in summary["reason"], summary
    data = np.genfromtxt(out / "log.csv", delimiter=",", names=True)
    assert np.all(data["force"] == 0.0)
    assert abs(data["phi"][-1]) > 1.5


# -- a config names Python code: said, or refused with --no-code -----------------------------
IMPORT_MARKER = """
from pathlib import Path

Path(__file__).with_name("imported").write_text("this file ran")

import blockbridge as bb


class Pd(bb.Block):
    def __init__(self):
        super().__init__(inputs={"phi": 1, "phi_dot": 1}, outputs={"force": 1})

    def outputs(self, ctx, u, y):
        y["force"][0] = -100.0 * u["phi"].item() - 20.0 * u["phi_dot"].item()


def energy(case):
    return 1.0
"""


FILE_CONTROLLER = "[controller]\ntype = 'mycode.py:Pd'\n"


def code_config(folder: Path, text: str) -> Path:
    (folder / "mycode.py").write_text(IMPORT_MARKER)
    path = folder / "case.toml"
    # at rest upright: the goal is held from the start (0.05 s would not settle a released pendulum)
    path.write_text("[run]\nduration = 0.05\n[plant]\nphi0 = 0.0\n" + text)
    return path


def test_a_run_says_which_python_file_its_config_loads(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = code_config(tmp_path, FILE_CONTROLLER)
    assert cli.main(["run", str(path), "--out", str(tmp_path / "out"), "--no-progress"]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert first == (
        f"blockbridge: loading Python code: [controller] type = 'mycode.py:Pd' runs the file "
        f"{str(tmp_path.resolve() / 'mycode.py')!r}"
    )
    assert (tmp_path / "imported").exists()


@pytest.mark.parametrize(
    ("command", "text", "named"),
    [
        ("run", FILE_CONTROLLER, "[controller] type = 'mycode.py:Pd' runs the file"),
        ("run", "[controller]\ntype = 'mycode:Pd'\n", "[controller] type = 'mycode:Pd' imports the module"),
        ("compare", FILE_CONTROLLER, "[controller] type = 'mycode.py:Pd' runs the file"),
        (
            "sweep",
            "[sweep]\nmetrics = ['mycode.py:energy']\n[sweep.vary]\n'plant.m' = { grid = [0.1, 0.2] }\n",
            "[sweep] metrics 'mycode.py:energy' runs the file",
        ),
    ],
)
def test_no_code_refuses_a_config_that_names_python_code_before_loading_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], command: str, text: str, named: str
) -> None:
    path = code_config(tmp_path, text)
    argv = [command, str(path), "--out", str(tmp_path / "out"), "--no-code"]
    if command == "sweep":
        argv += ["--workers", "0"]
    assert cli.main([*argv, "--no-progress"] if command != "compare" else argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"blockbridge: config {str(path)!r}: {named}"), err
    assert "refused, --no-code runs built-in types only" in err, err
    assert not (tmp_path / "imported").exists()  # the file never ran


@pytest.mark.parametrize(
    ("extra", "text", "named"),
    [
        ([], FILE_CONTROLLER, "[controller] type = 'mycode.py:Pd' runs the file"),
        (
            ["--sample", "nowhere:0"],
            "[sweep]\nmetrics = ['mycode.py:energy']\n[sweep.vary]\n'plant.m' = { grid = [0.1, 0.2] }\n",
            "[sweep] metrics 'mycode.py:energy' runs the file",
        ),
    ],
)
def test_view_no_code_refuses_a_config_that_names_python_code_before_serving(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], extra: list[str], text: str, named: str
) -> None:
    path = code_config(tmp_path, text)
    assert cli.main(["view", str(path), "--once", "--no-code", *extra]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"blockbridge: config {str(path)!r}: {named}"), err
    assert not (tmp_path / "imported").exists()  # the file never ran, no page was served


def test_no_code_runs_a_config_of_built_in_types(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = code_config(tmp_path, "[controller]\ntype = 'pid'\nkp = 100\nkd = 20\n")
    assert cli.main(["run", str(path), "--out", str(tmp_path / "out"), "--no-progress", "--no-code"]) == 0
    assert "loading Python code" not in capsys.readouterr().out


def test_refusing_code_stops_every_load_and_ends_with_its_block(tmp_path: Path) -> None:
    (tmp_path / "mycode.py").write_text(IMPORT_MARKER)
    with block_reference.refusing_code(), pytest.raises(bb.BlockReferenceError, match="--no-code"):
        block_reference.load_class("mycode.py:Pd", tmp_path)
    assert not (tmp_path / "imported").exists()
    assert block_reference.load_class("mycode.py:Pd", tmp_path).__name__ == "Pd"  # allowed again
