"""The `blockbridge` command: the default case study, config validation, the other commands."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest

from blockbridge import cli, config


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
    tune = "tune = { peak_phi = 0.1, settling_time = 2.0, impulse = 1.0, at = 'cart' }"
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
        ("[plant]\nM = -0.5\n", "[plant] M = -0.5: expected a value > 0"),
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
        "[run]\nduration = 0.5\n[plant]\nphi0 = 0.05\n[controller]\ntype = 'pid'\nkp = 100\nkd = 20\n"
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
    from blockbridge import design

    compare_module = sys.modules["blockbridge.compare"]
    real = compare_module.compare
    calls = []

    def failing_case(*args: object, **options: object) -> object:
        # Records what the command asked for, and answers with the issue-10.4 case (nonlinear run fails).
        calls.append(options)
        return real(lambda: design.lqr().block(), None, [bb.impulse(1.0, 0.2)], duration=2.0)

    monkeypatch.setattr(compare_module, "compare", failing_case)
    path = tmp_path / "noisy.toml"
    path.write_text(  # gains given, so nothing is tuned: the runs come from failing_case
        '[plant]\nsensors = { phi = { noise_std = 0.002 } }\n[controller]\ntype = "pid"\nkp = 100.0\n'
    )
    assert cli.main(["compare", str(path), "--out", str(tmp_path)]) == cli.EXIT_STOPPED
    (options,) = calls
    assert options["sensors"]["phi"].noise_std == 0.002  # the config's sensor noise reaches the plants
    captured = capsys.readouterr()
    assert "the nonlinear run failed at t = 1.465 s, kept up to there: " in captured.err
    assert "input 'force' is -nan at t = 1.466 s" in captured.err
    assert "max |phi_linear - phi_ode|" in captured.out  # the runs that succeeded are still compared
    assert (tmp_path / "compare.png").stat().st_size > 0
