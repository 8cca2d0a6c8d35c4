"""The standalone executable: exit codes, CSV layout, summary, determinism."""

from __future__ import annotations

import signal
import subprocess
import time
from pathlib import Path

import numpy as np

from conftest import interrupt_once_running


def run(exe: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(exe), *args], capture_output=True, text=True, timeout=120)


def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    with path.open() as f:
        header = f.readline().strip().split(",")
    return header, np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)


def test_default_run_balances_and_writes_one_row_per_step(cartpole_sim: Path, tmp_path: Path) -> None:
    csv = tmp_path / "log.csv"
    proc = run(cartpole_sim, "--csv", str(csv))
    assert proc.returncode == 0, proc.stderr
    header, data = read_csv(csv)
    assert header == ["t", "x", "x_dot", "phi", "phi_dot", "force"]
    assert data.shape == (10001, 6)  # 10 s at 1 ms, t = 0 included
    assert data[0, 0] == 0.0 and abs(data[-1, 0] - 10.0) < 1e-12
    assert abs(data[0, 3] - 0.1) < 1e-12  # phi0
    assert np.all(np.abs(data[5000:, 3]) < 0.01)
    last = proc.stdout.strip().splitlines()[-1]
    for key in ("final_phi=", "max_abs_phi=", "max_abs_force=", "steps=10001", "wall_s=", "stop=completed"):
        assert key in last, last


def test_force_column_is_the_force_of_the_following_step(cartpole_sim: Path, tmp_path: Path) -> None:
    csv = tmp_path / "log.csv"
    proc = run(
        cartpole_sim,
        "--controller",
        "pid",
        "--ki",
        "0",
        "--kd",
        "0",
        "--kp",
        "50",
        "--duration",
        "0.01",
        "--csv",
        str(csv),
    )
    assert proc.returncode == 0, proc.stderr
    _, data = read_csv(csv)
    # With a pure P controller and no filter, force_k = -kp * phi_k (same row).
    np.testing.assert_allclose(data[:, 5], -50.0 * data[:, 3], rtol=0, atol=1e-12)


def test_stop_condition_exits_1_and_says_why(cartpole_sim: Path, tmp_path: Path) -> None:
    csv = tmp_path / "log.csv"
    proc = run(cartpole_sim, "--controller", "none", "--phi-limit", "0.5", "--csv", str(csv))
    assert proc.returncode == 1
    assert "phi limit" in proc.stdout
    assert "stop=stop condition" in proc.stdout
    _, data = read_csv(csv)
    assert abs(data[-1, 3]) > 0.5 >= abs(data[-2, 3])


def test_bad_arguments_exit_2_naming_the_flag(cartpole_sim: Path) -> None:
    cases = {
        ("--kp", "abc"): "--kp",
        ("--controller", "mpc"): "--controller",
        ("--impulse", "2"): "--impulse",
        ("--M", "-1"): "'M",
        ("--dt", "0"): "'dt",
        ("--k", "1,2,3"): "--k",
        ("--lpf-hz", "-5"): "--lpf-hz",
    }
    for args, needle in cases.items():
        proc = run(cartpole_sim, *args)
        assert proc.returncode == 2, (args, proc.stdout, proc.stderr)
        assert needle in proc.stderr, (args, proc.stderr)


def test_lqr_with_tutorial_gain_centres_the_cart(cartpole_sim: Path, tmp_path: Path) -> None:
    csv = tmp_path / "log.csv"
    proc = run(
        cartpole_sim, "--controller", "lqr", "--k", "-70.7107,-37.8345,105.5298,20.9238", "--csv", str(csv)
    )
    assert proc.returncode == 0, proc.stderr
    _, data = read_csv(csv)
    assert abs(data[-1, 1]) < 1e-4 and abs(data[-1, 3]) < 1e-4


def test_case_study_rejects_both_tip_impulses(cartpole_sim: Path, tmp_path: Path) -> None:
    csv = tmp_path / "log.csv"
    proc = run(cartpole_sim, "--lpf-hz", "20", "--impulse", "2:1", "--impulse", "6:1", "--csv", str(csv))
    assert proc.returncode == 0, proc.stderr
    _, data = read_csv(csv)
    t, phi = data[:, 0], data[:, 3]
    for hit in (2.0, 6.0):
        assert np.abs(phi[(t > hit) & (t < hit + 0.2)]).max() > 0.1, "the kick must be felt"
        after = (t > hit + 3.0) & (t < hit + 4.0)
        assert np.all(np.abs(phi[after]) < 0.01), hit


def test_noisy_run_is_byte_identical_twice(cartpole_sim: Path, tmp_path: Path) -> None:
    args = ["--lpf-hz", "20", "--impulse", "2:1", "--phi-noise", "0.001", "--duration", "3"]
    a, b, c = tmp_path / "a.csv", tmp_path / "b.csv", tmp_path / "c.csv"
    assert run(cartpole_sim, *args, "--seed", "3", "--csv", str(a)).returncode == 0
    assert run(cartpole_sim, *args, "--seed", "3", "--csv", str(b)).returncode == 0
    assert a.read_bytes() == b.read_bytes()
    assert run(cartpole_sim, *args, "--seed", "4", "--csv", str(c)).returncode == 0
    assert a.read_bytes() != c.read_bytes()


def test_bad_numbers_are_refused_before_anything_is_written(cartpole_sim: Path, tmp_path: Path) -> None:
    keep = tmp_path / "keep.csv"
    keep.write_text("precious\n")
    cases = {
        ("--dt", "-1"): "'dt",
        ("--lpf-hz", "nan"): "--lpf-hz: 'nan' is not a finite number >= 0",
        ("--seed", "-1"): "--seed: '-1' is not a whole number >= 0",
        ("--kp", "nan"): "--kp: 'nan' is not a finite number",
        ("--phi-limit", "nan"): "--phi-limit: 'nan' is not a number",
        ("--log-every", "0"): "--log-every: '0' is not a whole number >= 1",
        ("--duration", "1", "--dt", "0.0015"): "666.667 steps of --dt 0.0015 s: expected a whole number",
    }
    for args, message in cases.items():
        proc = run(cartpole_sim, "--csv", str(keep), *args)
        assert proc.returncode == 2, (args, proc.stdout, proc.stderr)
        assert message in proc.stderr, (args, proc.stderr)
        assert keep.read_text() == "precious\n", args


def test_an_unwritable_csv_is_an_error(cartpole_sim: Path, tmp_path: Path) -> None:
    full = run(cartpole_sim, "--duration", "1", "--csv", "/dev/full")
    assert full.returncode == 3, (full.stdout, full.stderr)
    expected = "cartpole_sim: --csv: log file '/dev/full': writing failed (No space left on device)"
    assert expected in full.stderr
    folder = run(cartpole_sim, "--duration", "1", "--csv", str(tmp_path))
    assert folder.returncode == 2 and "cannot open it for writing (Is a directory)" in folder.stderr


def test_log_every_keeps_every_nth_row_of_the_full_log(cartpole_sim: Path, tmp_path: Path) -> None:
    full, decimated = tmp_path / "full.csv", tmp_path / "every10.csv"
    args = ["--duration", "2", "--impulse", "0.5:0.5", "--phi-noise", "0.001"]
    assert run(cartpole_sim, *args, "--csv", str(full)).returncode == 0
    assert run(cartpole_sim, *args, "--log-every", "10", "--csv", str(decimated)).returncode == 0
    lines = full.read_text().splitlines()
    assert decimated.read_text().splitlines() == [lines[0], *lines[1::10]]  # header, steps 0, 10, ..., 2000


def test_sigint_writes_the_partial_csv_and_exits_130(cartpole_sim: Path, tmp_path: Path) -> None:
    csv = tmp_path / "log.csv"
    proc = subprocess.Popen(
        [str(cartpole_sim), "--duration", "100000", "--csv", str(csv)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 60
        while not (csv.exists() and csv.stat().st_size > 0):  # rows reach the file during the run
            assert proc.poll() is None and time.monotonic() < deadline, "the run never got going"
            time.sleep(0.01)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130, (out, err)
    assert "interrupted at t = " in err and "stop=interrupted" in out
    steps = int(out.split("steps=")[1].split()[0])
    header, data = read_csv(csv)
    assert header == ["t", "x", "x_dot", "phi", "phi_dot", "force"]
    assert 0 < steps < 100_000_001 and data.shape == (steps, 6)  # every completed step, the last one whole
    np.testing.assert_allclose(data[:, 0], np.arange(steps) * 1e-3, rtol=0, atol=1e-9)


def test_realtime_outside_the_bounds_is_a_usage_error(cartpole_sim: Path, tmp_path: Path) -> None:
    csv = tmp_path / "log.csv"
    for factor in ("1e-9", "2000", "0", "abc"):
        proc = run(cartpole_sim, "--realtime", factor, "--csv", str(csv))
        assert proc.returncode == 2, (factor, proc.stdout, proc.stderr)  # as every other bad flag
        assert "--realtime" in proc.stderr, (factor, proc.stderr)
        assert not csv.exists()  # refused before anything ran
    # The bounds and the words of `blockbridge run --realtime`.
    assert (
        "1e-09 is not a factor between 0.001 and 1000 (simulated s per wall s)"
        in run(cartpole_sim, "--realtime", "1e-9").stderr
    )


def test_a_paced_run_takes_at_least_its_simulated_time_over_the_factor(cartpole_sim: Path) -> None:
    proc = run(cartpole_sim, "--realtime", "10", "--duration", "1")
    assert proc.returncode == 0, proc.stderr
    assert "realtime: factor=10 " in proc.stdout
    wall = float(proc.stdout.split("wall_s=")[1].split()[0])
    assert wall >= 1.0 / 10  # each step is held until (t + dt) / factor: a lower bound only


def test_sigint_ends_a_slow_paced_run_during_its_wait(cartpole_sim: Path, tmp_path: Path) -> None:
    csv = tmp_path / "log.csv"
    # 0.5 s steps at 1/1000 of real time: every step waits 500 s of wall clock.
    argv = [str(cartpole_sim), "--realtime", "0.001", "--dt", "0.5", "--duration", "1000", "--csv", str(csv)]
    code, out, err = interrupt_once_running(argv, csv)
    assert code == 130, (out, err)
    assert "interrupted at t = " in err and "stop=interrupted" in out
    steps = int(out.split("steps=")[1].split()[0])
    header, data = read_csv(csv)
    assert header == ["t", "x", "x_dot", "phi", "phi_dot", "force"]
    assert 1 <= steps < 2001 and data.shape == (steps, 6)  # the steps that completed, each whole
    np.testing.assert_allclose(data[:, 0], np.arange(steps) * 0.5, rtol=0, atol=1e-9)
