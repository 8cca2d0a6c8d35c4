"""Robustness sweeps (blockbridge.sweep): the [sweep] table's validation, per-sample seeds,
metrics against the case study run on its own, failing samples, serial = Dask (also with a
worker killed mid-sweep), replay bit for bit, the Wilson interval against scipy's."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from scipy import stats

from blockbridge import case_study, cli, config
from blockbridge import sweep as bbsweep
from blockbridge.errors import ConfigError, ParameterError
from blockbridge.sweep import sampling, statistics

distributed = pytest.importorskip("distributed")
import dask  # noqa: E402 (with distributed)

# A short case (0.6 s of the cart-pole under a PID with given gains: no tuner) and a sweep over
# a plant mass, sensor noise, a controller gain, a disturbance time and (a grid) the low-pass.
BASE = """
[run]
duration = 0.6
[plant]
phi0 = 0.05
[controller]
type = "pid"
kp = 100.0
ki = 1.0
kd = 20.0
[[disturbances]]
kind = "impulse"
at = "tip"
time = 0.2
value = 0.02
"""
VARY = """
[sweep]
samples = {samples}
seed = {seed}
[sweep.vary]
"plant.m" = {{ uniform = [0.15, 0.25] }}
"sensors.phi.noise_std" = {{ normal = [0.001, 0.0002] }}
"controller.kp" = {{ choice = [80, 100, 120] }}
"disturbances[0].time" = {{ uniform = [0.1, 0.3] }}
"actuator.lpf_hz" = {{ grid = [10.0, 20.0] }}
"""


def write_sweep(tmp_path: Path, samples: int = 50, seed: int = 7, name: str = "study.toml") -> Path:
    path = tmp_path / name
    path.write_text(BASE + VARY.format(samples=samples, seed=seed))
    return path


def comparable(table: pd.DataFrame) -> pd.DataFrame:
    """The table without the samples' own timing (the one column that may differ between runs)."""
    return table.drop(columns=["run_seconds"]).sort_values("sample").reset_index(drop=True)


@pytest.fixture(scope="module")
def serial_table(tmp_path_factory: pytest.TempPathFactory) -> pd.DataFrame:
    path = write_sweep(tmp_path_factory.mktemp("serial"))
    return bbsweep.run(path, workers=0).table


# -- sampling ----------------------------------------------------------------------------------
def test_a_samples_values_depend_only_on_the_seed_and_its_index(tmp_path: Path) -> None:
    few, many = (
        bbsweep.load(write_sweep(tmp_path, 10, name="a.toml")),
        bbsweep.load(write_sweep(tmp_path, 999)),
    )
    assert bbsweep.sample(few, 7) == bbsweep.sample(many, 7)
    assert bbsweep.sample(few, 7) != bbsweep.sample(few, 6)
    other = bbsweep.load(write_sweep(tmp_path, 10, seed=8, name="b.toml"))
    assert bbsweep.sample(other, 7).values["plant.m"] != bbsweep.sample(few, 7).values["plant.m"]
    # The grid is enumerated (sample i takes point i mod 2), the others drawn within their ranges.
    values = [bbsweep.sample(many, i).values for i in range(999)]
    assert [v["actuator.lpf_hz"] for v in values[:4]] == [10.0, 20.0, 10.0, 20.0]
    masses = np.array([v["plant.m"] for v in values])
    assert masses.min() >= 0.15 and masses.max() <= 0.25 and abs(masses.mean() - 0.2) < 0.005
    noise = np.array([v["sensors.phi.noise_std"] for v in values])
    assert abs(noise.mean() - 0.001) < 3e-5 and abs(noise.std() - 0.0002) < 3e-5
    assert {v["controller.kp"] for v in values} == {80, 100, 120}
    assert len({bbsweep.sample(many, i).plant_seed for i in range(999)}) == 999  # its own noise each


def test_a_grid_alone_enumerates_its_product(tmp_path: Path) -> None:
    path = tmp_path / "grid.toml"
    path.write_text(
        BASE + '[sweep]\n[sweep.vary]\n"plant.m" = { grid = [0.1, 0.2] }\n'
        '"actuator.lpf_hz" = { grid = [5, 10, 20] }\n'
    )
    spec = bbsweep.load(path)
    assert spec.samples == 6
    points = [
        (s.values["plant.m"], s.values["actuator.lpf_hz"])
        for s in map(lambda i: bbsweep.sample(spec, i), range(6))
    ]
    assert points == [(0.1, 5), (0.1, 10), (0.1, 20), (0.2, 5), (0.2, 10), (0.2, 20)]


# -- validation --------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("vary", "message"),
    [
        ('"plant.mass" = { uniform = [0.1, 0.2] }', "'plant.mass'"),
        ('"plant.mass" = { uniform = [0.1, 0.2] }', "unknown key 'mass'"),
        ('"plant.m" = { uniform = [0.3, 0.1] }', "'plant.m': uniform = [0.3, 0.1]: expected low < high"),
        ('"plant.m" = { normal = [0.2] }', "expected two finite numbers [mean, std]"),
        ('"plant.m" = { normal = [0.2, 0.0] }', "expected a standard deviation > 0"),
        ('"plant.m" = { triangular = [0.1, 0.2, 0.3] }', "expected one distribution"),
        ('"plant.m" = { choice = [] }', "choice = []: expected a non-empty array"),
        (
            '"plant.m" = { uniform = [-0.1, 0.2] }',
            "-0.1 is not a value of that key: [plant] m = -0.1: expected",
        ),
        ('"actuator.lpf_hz" = { choice = [20.0, -5.0] }', "[actuator] lpf_hz = -5.0: expected a value >= 0"),
        ('"disturbances[3].time" = { uniform = [0.1, 0.2] }', "index 3, but the config has 1 there"),
        ('"disturbances[0].when" = { uniform = [0.1, 0.2] }', "unknown key 'when'"),
        ('"controller.kp" = { choice = ["fast"] }', "[controller] kp = 'fast': expected a number"),
        ('"plant..m" = { uniform = [0.1, 0.2] }', "expected a dotted config key"),
        ('"sensors.theta.noise_std" = { uniform = [0.0, 0.1] }', "unknown key 'theta'"),
    ],
)
def test_distributions_and_keys_are_checked_with_the_configs_messages(
    tmp_path: Path, vary: str, message: str
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(BASE + f"[sweep]\nsamples = 3\n[sweep.vary]\n{vary}\n")
    with pytest.raises(ConfigError) as err:
        bbsweep.load(path)
    assert message in str(err.value)
    assert str(err.value).startswith("config [sweep")


def test_the_sweep_command_reports_a_bad_sweep_as_a_usage_error(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(BASE + '[sweep]\n[sweep.vary]\n"plant.m" = { uniform = [0.1, 0.2] }\n')
    assert cli.main(["sweep", str(path), "--out", str(tmp_path / "o"), "--workers", "0"]) == 2
    assert "config [sweep]: needs samples = N" in capsys.readouterr().err


# -- what a sample records ---------------------------------------------------------------------
def test_a_samples_row_is_the_case_study_run_on_that_config(
    tmp_path: Path, serial_table: pd.DataFrame
) -> None:
    """Sample 5 against its config written out as TOML by hand and run by blockbridge.case_study."""
    spec = bbsweep.load(write_sweep(tmp_path))
    s = bbsweep.sample(spec, 5)
    v = s.values
    text = BASE.replace("time = 0.2", f"time = {v['disturbances[0].time']!r}").replace(
        "kp = 100.0", f"kp = {v['controller.kp']!r}"
    )
    text = text.replace("[plant]\n", f"[plant]\nm = {v['plant.m']!r}\nseed = {s.plant_seed}\n")
    text += f"[plant.sensors.phi]\nnoise_std = {v['sensors.phi.noise_std']!r}\n"
    text += f"[actuator]\nlpf_hz = {v['actuator.lpf_hz']!r}\n"
    by_hand = tmp_path / "sample5.toml"
    by_hand.write_text(text)
    case = case_study.run(config.load(by_hand))
    row = serial_table.set_index("sample").loc[5]
    s_ = case.summary
    assert row["log_sha256"] == bbsweep.log_digest(case.result)
    assert row["peak_abs_phi_rad"] == s_["peak_abs_phi_rad"] and row["rms_force_n"] == s_["rms_force_n"]
    assert row["peak_abs_x_m"] == s_["peak_abs_x_m"] and row["peak_abs_force_n"] == s_["peak_abs_force_n"]
    assert row["within_rig_limits"] == s_["within_rig_limits"] and row["stop"] == s_["stop"] == "completed"
    d = s_["disturbances"][0]
    assert row["d0_settled"] == (d["settling_time"] is not None) and row["d0_recovered"] == d["recovered"]
    assert row["error"] == "" and row["steps"] == 601


def test_the_nominal_design_is_kept_unless_redesign(tmp_path: Path) -> None:
    """A designed controller (an LQR on the linear model) is designed on the base case once;
    redesign = true designs it on each sample's plant."""
    text = BASE.replace('type = "pid"\nkp = 100.0\nki = 1.0\nkd = 20.0\n', 'type = "lqr"\n')
    path = tmp_path / "tuned.toml"
    path.write_text(text + '[sweep]\n[sweep.vary]\n"plant.m" = { grid = [0.3] }\n')
    nominal = bbsweep.run(path, workers=0).table.iloc[0]
    redesigned_path = tmp_path / "redesign.toml"
    redesigned_path.write_text(
        text + '[sweep]\nredesign = true\n[sweep.vary]\n"plant.m" = { grid = [0.3] }\n'
    )
    redesigned = bbsweep.run(redesigned_path, workers=0).table.iloc[0]
    base = config.load(path)
    heavy = config.CaseConfig(**{**base.__dict__, "plant": {**base.plant, "m": 0.3}})
    assert redesigned["log_sha256"] == bbsweep.log_digest(case_study.run(heavy).result)
    designed = case_study.controller_factory(base, case_study.models.CartPoleParams())
    assert nominal["log_sha256"] == bbsweep.log_digest(case_study.run(heavy, designed=designed).result)
    assert nominal["log_sha256"] != redesigned["log_sha256"]


FLAKY = """
import blockbridge as bb
class Flaky(bb.Block):
    def __init__(self, fail=False):
        super().__init__(inputs={'phi': 1, 'phi_dot': 1}, outputs={'force': 1})
        self.fail = fail
    def outputs(self, ctx, u, y):
        if self.fail and ctx.t >= 0.1:
            raise RuntimeError('the flaky controller broke')
        y['force'][0] = -100.0 * u['phi'].item() - 20.0 * u['phi_dot'].item()
"""


def test_a_failing_sample_is_a_row_with_its_error(tmp_path: Path) -> None:
    (tmp_path / "flaky.py").write_text(FLAKY)
    path = tmp_path / "flaky.toml"
    path.write_text(
        "disturbances = []\n[run]\nduration = 0.3\n[controller]\ntype = 'flaky.py:Flaky'\n"
        '[sweep]\n[sweep.vary]\n"controller.args.fail" = { grid = [false, true] }\n'
        '"plant.m" = { grid = [0.2, -0.2] }\n'
    )
    with pytest.raises(ConfigError, match=r"'plant.m'.*-0.2 is not a value of that key"):
        bbsweep.load(path)  # a grid point outside the key's range is refused up front
    path.write_text(
        path.read_text()
        .replace("grid = [0.2, -0.2]", "normal = [0.2, 0.5]")
        .replace("[sweep]\n", "[sweep]\nsamples = 12\nseed = 3\n")
    )
    table = bbsweep.run(path, tmp_path / "out", workers=0).table.set_index("sample")
    broke = table["controller.args.fail"].astype(bool) & (table["plant.m"] > 0)
    negative = table["plant.m"] <= 0  # a normal's tail outside the key's range: that sample's error
    assert broke.any() and negative.any() and (~broke & ~negative).any()
    assert (table.loc[broke, "error"] == "RuntimeError: the flaky controller broke").all()
    assert (table.loc[broke, "steps"] == 100).all()  # the steps before t = 0.1 s are still measured
    assert (table.loc[negative, "error"].str.startswith("ConfigError: config [plant] m = -")).all()
    assert (table.loc[negative, "stop"] == "error").all()
    fine = ~broke & ~negative
    assert (table.loc[fine, "error"] == "").all() and (table.loc[fine, "stop"] == "completed").all()
    assert not table.loc[~fine, "success"].any()
    summary = bbsweep.results.read(tmp_path / "out")[1]
    assert summary["errors"] == int((~fine).sum()) and summary["samples"] == 12


# -- Dask --------------------------------------------------------------------------------------
def test_fifty_samples_on_two_workers_equal_the_serial_run(
    tmp_path: Path, serial_table: pd.DataFrame
) -> None:
    result = bbsweep.run(write_sweep(tmp_path), tmp_path / "out", workers=2, chunk=5, plots=False)
    assert result.summary["run"]["workers"] == 2
    pd.testing.assert_frame_equal(comparable(result.table), comparable(serial_table), check_exact=True)
    on_disk = pd.read_parquet(tmp_path / "out" / "samples.parquet")
    pd.testing.assert_frame_equal(comparable(on_disk), comparable(serial_table), check_exact=True)


def test_a_worker_killed_mid_sweep_still_completes_every_sample(
    tmp_path: Path, serial_table: pd.DataFrame, monkeypatch: pytest.MonkeyPatch
) -> None:
    """On an existing cluster (named by DASK_SCHEDULER_ADDRESS), one of whose workers the test kills."""
    with (
        distributed.LocalCluster(
            n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        pids = client.run(os.getpid)
        outcome: dict[str, object] = {}
        spec = bbsweep.load(write_sweep(tmp_path))
        monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", cluster.scheduler_address)
        thread = threading.Thread(target=lambda: outcome.update(result=bbsweep.run(spec, chunk=1)))
        thread.start()
        deadline = time.monotonic() + 60
        busy: list[str] = []
        while not busy and time.monotonic() < deadline:
            processing = client.processing()
            busy = [w for w, keys in processing.items() if any("blockbridge-sweep" in str(k) for k in keys)]
            time.sleep(0.005)
        assert busy, "no worker ever ran a sweep task"
        os.kill(pids[busy[0]], signal.SIGKILL)  # a sweep task is in flight there
        thread.join(timeout=120)
        assert not thread.is_alive()
        assert pids[busy[0]] not in client.run(os.getpid).values()  # it really died (and was replaced)
    result = outcome["result"]
    assert isinstance(result, bbsweep.SweepResult)
    assert result.summary["run"]["scheduler"] == cluster.scheduler_address  # that cluster, as it was
    pd.testing.assert_frame_equal(comparable(result.table), comparable(serial_table), check_exact=True)


# -- results, replay ---------------------------------------------------------------------------
def test_replay_gives_the_same_bytes_as_in_the_sweep(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_sweep(tmp_path, samples=4)
    out = tmp_path / "sweep"
    assert cli.main(["sweep", str(path), "--out", str(out), "--workers", "0", "--no-progress"]) == 0
    assert "4 samples in this process" in capsys.readouterr().out
    row = pd.read_parquet(out / "samples.parquet").set_index("sample").loc[2]
    again = tmp_path / "again"
    code = cli.main(["run", str(path), "--sample", f"{out}:2", "--out", str(again), "--no-progress"])
    printed = capsys.readouterr().out
    assert code == 0 and "the same bytes as in the sweep" in printed
    case, replayed, recorded = bbsweep.replay(path, f"{out}:2")
    assert bbsweep.log_digest(case.result) == recorded == row["log_sha256"]
    log = np.load(again / "log.npz")
    np.testing.assert_array_equal(log["phi"], case.result["phi"])
    assert replayed["peak_abs_phi_rad"] == row["peak_abs_phi_rad"]
    said = json.loads((again / "summary.json").read_text())["sweep_sample"]
    assert said["sample"] == 2 and said["same_as_the_sweep"] and said["plant_seed"] == row["plant_seed"]
    # Another config than the sweep's is refused, naming both.
    other = write_sweep(tmp_path, samples=4, seed=8, name="other.toml")
    assert cli.main(["run", str(other), "--sample", f"{out}:2", "--out", str(again)]) == 2
    assert "ran another config" in capsys.readouterr().err
    assert cli.main(["run", str(path), "--sample", f"{out}:9", "--out", str(again)]) == 2
    assert "no sample 9" in capsys.readouterr().err


@pytest.mark.parametrize(("k", "n"), [(0, 10), (3, 10), (10, 10), (47, 50), (1, 1), (180, 200)])
def test_the_wilson_interval_is_scipys(k: int, n: int) -> None:
    ci = stats.binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    assert statistics.wilson_interval(k, n) == pytest.approx((ci.low, ci.high), abs=1e-12)


def test_the_summary_and_figures(tmp_path: Path, serial_table: pd.DataFrame) -> None:
    spec = bbsweep.load(write_sweep(tmp_path))
    summary = statistics.summarize(serial_table, spec.keys)
    ok = int(serial_table["success"].sum())
    assert summary["succeeded"] == ok and summary["samples"] == 50
    phi = serial_table["peak_abs_phi_rad"].to_numpy()
    assert summary["quantiles"]["peak_abs_phi_rad"]["q50"] == float(np.median(phi))
    assert summary["quantiles"]["peak_abs_phi_rad"]["q100"] == phi.max()
    written = bbsweep.figures.write_all(serial_table, spec.keys, tmp_path)
    assert [p.name for p in written] == [
        "metrics.png",
        "success_vs_parameters.png",
        "influence_scatter.png",
        "metrics_vs_parameter.png",
    ]
    assert all(p.stat().st_size > 10_000 for p in written)
    assert (
        sampling.case_config_of(spec, bbsweep.sample(spec, 0)).plant["seed"]
        == bbsweep.sample(spec, 0).plant_seed
    )


def test_a_sweep_of_another_plant_records_its_signals_peaks(tmp_path: Path) -> None:
    """A URDF pendulum through mechanism_run: each logged signal's peak, as its summary says."""
    urdf = Path(__file__).resolve().parents[1] / "data" / "urdf" / "pendulum.urdf"
    path = tmp_path / "pendulum.toml"
    path.write_text(
        f"[run]\nduration = 0.3\n[plant]\ntype = 'urdf'\nurdf = '{urdf}'\nactuated = ['swing']\n"
        '[sweep]\nsamples = 3\nseed = 2\n[sweep.vary]\n"plant.q0.swing" = { uniform = [0.05, 0.5] }\n'
    )
    table = bbsweep.run(path, workers=0).table
    spec = bbsweep.load(path)
    cfg = sampling.case_config_of(spec, bbsweep.sample(spec, 1))
    case = case_study.run(cfg)
    row = table.set_index("sample").loc[1]
    assert row["plant.q0.swing"] == cfg.plant["q0"]["swing"] and row["error"] == ""
    assert [c for c in table.columns if c.startswith("peak_abs_")]
    for name, v in case.summary["signals"].items():
        assert row[f"peak_abs_{name}"] == v["peak_abs"]
    assert row["log_sha256"] == bbsweep.log_digest(case.result) and bool(row["success"])


USER_METRICS = """
def energy(case):
    m = case.config.plant["m"]
    if m == 0.25:
        raise KeyboardInterrupt  # as Ctrl-C would, in the middle of the sweep
    return {"m_twice": 2 * m, "heavy": m > 0.12}

def broken(case):
    if case.config.plant["m"] == 0.15:
        raise ValueError("this metric cannot read m = 0.15")
    return 1
"""


def test_user_metrics_and_an_interrupted_sweep_keep_what_finished(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "mymetrics.py").write_text(USER_METRICS)
    path = tmp_path / "metrics.toml"
    path.write_text(
        BASE + '[sweep]\nmetrics = ["mymetrics:energy", "mymetrics.py:broken"]\n[sweep.vary]\n'
        '"plant.m" = { grid = [0.1, 0.15, 0.2, 0.25, 0.3] }\n'
    )
    out = tmp_path / "out"
    assert cli.main(["sweep", str(path), "--out", str(out), "--workers", "0", "--no-progress"]) == 130
    assert "interrupted; the samples that finished are in" in capsys.readouterr().err
    table, summary = bbsweep.results.read(out)
    assert list(table["sample"]) == [0, 1, 2] and summary["run"]["interrupted"] is True
    assert list(table["energy.m_twice"]) == [0.2, 0.3, 0.4]
    assert list(table["energy.heavy"]) == [False, True, True]
    assert list(table["error"]) == ["", "metric broken: ValueError: this metric cannot read m = 0.15", ""]
    assert list(table["broken"].fillna(-1)) == [1.0, -1, 1.0]
    assert list(table["stop"]) == ["completed"] * 3 and not table.loc[1, "success"]
    bad = tmp_path / "bad.toml"
    bad.write_text(path.read_text().replace("mymetrics:energy", "mymetrics:nothing"))
    with pytest.raises(ConfigError, match="config \\[sweep\\] metrics: 'mymetrics:nothing'"):
        bbsweep.run(bad, workers=0)


# -- the [sweep] table under hypothesis ---------------------------------------------------------
_VALUES = st.recursive(
    st.booleans()
    | st.integers(min_value=-(10**400), max_value=10**400)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.sampled_from(["pid", "tip", "", "x"]),
    lambda inner: (
        st.lists(inner, max_size=4)
        | st.dictionaries(st.sampled_from(["uniform", "normal", "choice", "grid", "k"]), inner, max_size=2)
    ),
    max_leaves=8,
)
_KEYS = st.sampled_from(
    [
        "plant.m",
        "plant.phi0",
        "sensors.phi.noise_std",
        "controller.kp",
        "disturbances[0].time",
        "disturbances[1].value",
        "actuator.lpf_hz",
        "run.duration",
        "plant",
        "plant.m[0]",
        "plant.m.x",
        "x.y",
        "disturbances.time",
        "a b.c",
        "plant.seed",
        "run.dt",
        "controller.tune.x",
    ]
)


@settings(max_examples=200, derandomize=True, deadline=None, database=None)
@example(vary={"plant.m": {"uniform": [0, 10**400]}}, sweep={"samples": 2})
@example(vary={"plant.m": {"normal": [0.2, 10**308]}}, sweep={"samples": 3})
@example(vary={"plant.m": {"choice": [10**400]}}, sweep={"samples": 1})
@example(vary={"run.duration": {"uniform": [0.0, 1.0]}}, sweep={"samples": 3})
@given(
    vary=st.dictionaries(_KEYS, _VALUES, max_size=3),
    sweep=st.dictionaries(
        st.sampled_from(["samples", "seed", "metrics", "redesign", "other"]), _VALUES, max_size=3
    ),
)
def test_any_sweep_table_is_a_sweep_or_a_config_error(
    vary: dict[str, object], sweep: dict[str, object]
) -> None:
    document = {**config.document({}), "sweep": {**sweep, "vary": vary}}
    try:
        spec = bbsweep.spec.from_document(document, "<config>")
    except ConfigError as err:
        assert str(err).startswith("config ")
        return
    for i in range(min(spec.samples, 3)):
        with contextlib.suppress(ConfigError):  # a drawn value outside its key's range: that sample's error
            sampling.case_config_of(spec, bbsweep.sample(spec, i))


def test_a_sweep_config_runs_as_its_base_case(tmp_path: Path) -> None:
    path = write_sweep(tmp_path)
    plain = tmp_path / "plain.toml"
    plain.write_text(BASE)
    assert config.load(path) == config.CaseConfig(**{**config.load(plain).__dict__, "source": str(path)})


# -- samples that end their process, stale results, bounded inputs --------------------------------
KILLER = """
import os

def killer(case):
    # ends the process running it (a worker, or a serial sweep's own) at the mass named by the env
    if str(case.config.plant["m"]) == os.environ.get("BB_TEST_KILL_AT_M"):
        os._exit(17)
    return case.config.plant["m"]
"""


def write_killer(tmp_path: Path) -> Path:
    (tmp_path / "killer.py").write_text(KILLER)
    path = tmp_path / "killer.toml"
    path.write_text(
        BASE.replace("duration = 0.6", "duration = 0.3")
        + '[sweep]\nmetrics = ["killer.py:killer"]\n[sweep.vary]\n'
        '"plant.m" = { grid = [0.1, 0.15, 0.2, 0.25, 0.3, 0.35] }\n'
    )
    return path


def stale(out: Path) -> None:
    """A previous run's files in `out`."""
    out.mkdir()
    for name in ("samples.parquet", "summary.json", "metrics.png"):
        (out / name).write_text("the previous run's\n")


def test_a_sample_that_kills_every_worker_is_lost_and_the_others_are_kept(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = write_killer(tmp_path)
    alive = bbsweep.run(path, workers=0).table  # nothing killed: the reference
    out = tmp_path / "out"
    stale(out)
    monkeypatch.setenv("BB_TEST_KILL_AT_M", "0.2")  # sample 2; the workers inherit it
    # One death per task before KilledWorker (the default 3 is the same path, 8 deaths slower);
    # chunks of 2: the killer's neighbour (sample 3) dies with it once, then runs alone and is kept.
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        result = bbsweep.run(path, out, workers=2, chunk=2, plots=False)
    table = result.table.set_index("sample")
    assert table.loc[2, "stop"] == "lost" and table.loc[2, "error"].startswith("lost: every Dask worker")
    assert not table.loc[2, "success"] and np.isnan(table.loc[2, "killer"])
    kept = comparable(result.table[result.table["sample"] != 2])
    expected = comparable(alive[alive["sample"] != 2])
    # (the same values; the lost row's gaps make the bool columns nullable)
    pd.testing.assert_frame_equal(kept[expected.columns], expected, check_exact=True, check_dtype=False)
    on_disk, summary = bbsweep.results.read(out)
    assert list(on_disk["sample"]) == list(range(6)) and summary["lost"] == 1 and summary["errors"] == 1
    assert summary["run"]["interrupted"] is False
    assert sorted(p.name for p in out.iterdir()) == ["samples.parquet", "summary.json"]  # no stale figure


def test_a_serial_sample_that_ends_the_process_leaves_the_finished_rows_and_nothing_stale(
    tmp_path: Path,
) -> None:
    import subprocess
    import sys

    path = write_killer(tmp_path)
    alive = bbsweep.run(path, workers=0).table
    out = tmp_path / "out"
    stale(out)
    code = f"import blockbridge.sweep as s; s.run({str(path)!r}, {str(out)!r}, workers=0)"
    env = {**os.environ, "BB_TEST_KILL_AT_M": "0.2"}
    assert subprocess.run([sys.executable, "-c", code], env=env, timeout=120).returncode == 17
    # The previous run's files are gone; the partial file holds samples 0 and 1, as they ran.
    assert sorted(p.name for p in out.iterdir()) == ["samples.partial.jsonl"]
    rows = bbsweep.journal.read(out)
    assert [r["sample"] for r in rows] == [0, 1]
    assert [r["log_sha256"] for r in rows] == list(alive["log_sha256"][:2])


SYSTEM_EXIT = """
import sys

import blockbridge as bb


def leaves(case):
    if case.config.plant["m"] == 0.2:
        sys.exit(3)
    return 1.0


class Leaves(bb.Block):
    def __init__(self, leave=False):
        super().__init__(inputs={"phi": 1, "phi_dot": 1}, outputs={"force": 1})
        self.leave = leave

    def outputs(self, ctx, u, y):
        if self.leave and ctx.t >= 0.1:
            raise SystemExit("the controller left")
        y["force"][0] = -100.0 * u["phi"].item() - 20.0 * u["phi_dot"].item()
"""


@pytest.mark.parametrize("engine", ["single", "batch"])
def test_systemexit_from_a_metric_or_a_controller_fails_its_sample(tmp_path: Path, engine: str) -> None:
    (tmp_path / "leaving.py").write_text(SYSTEM_EXIT)
    path = tmp_path / "leaving.toml"
    path.write_text(
        "disturbances = []\n[run]\nduration = 0.3\n[controller]\ntype = 'leaving.py:Leaves'\n"
        '[sweep]\nmetrics = ["leaving.py:leaves"]\n[sweep.vary]\n'
        '"controller.args.leave" = { grid = [false, true] }\n"plant.m" = { grid = [0.1, 0.2] }\n'
    )
    out = tmp_path / "out"
    table = bbsweep.run(path, out, workers=0, engine=engine, plots=False).table
    assert list(table["error"]) == [
        "",
        "metric leaves: SystemExit: 3",
        "SystemExit: the controller left",
        "SystemExit: the controller left",
    ]
    assert list(table["steps"]) == [301, 301, 100, 100]  # what ran before it left is measured
    summary = bbsweep.results.read(out)[1]
    assert summary["samples"] == 4 and summary["errors"] == 3 and summary["succeeded"] == 1


def test_an_out_that_cannot_be_a_folder_is_refused_before_any_sample_runs(tmp_path: Path) -> None:
    (tmp_path / "marks.py").write_text(
        f"def ran(case):\n    open({str(tmp_path / 'ran')!r}, 'a').write('x')\n    return 1\n"
    )
    path = tmp_path / "marks.toml"
    path.write_text(
        BASE + '[sweep]\nmetrics = ["marks.py:ran"]\n[sweep.vary]\n"plant.m" = { grid = [0.1, 0.2] }\n'
    )
    (tmp_path / "a file").write_text("")
    with pytest.raises(ParameterError, match=r"sweep: out = '.*a file': exists and is not a folder"):
        bbsweep.run(path, tmp_path / "a file", workers=0)
    (tmp_path / "out" / "summary.json").mkdir(parents=True)
    with pytest.raises(ParameterError, match=r"summary.json' is a folder; the sweep writes a file there"):
        bbsweep.run(path, tmp_path / "out", workers=0)
    assert not (tmp_path / "ran").exists()


def test_a_billion_samples_are_chunked_as_they_run(tmp_path: Path) -> None:
    import tracemalloc

    assert next(bbsweep.execution.chunks(10**9, 4)) == range(4)
    (tmp_path / "stop.py").write_text(  # Ctrl-C at the third sample
        f"def third(case):\n    with open({str(tmp_path / 'n')!r}, 'a+') as f:\n        f.write('x')\n"
        "        f.seek(0)\n        if len(f.read()) == 3:\n"
        "            raise KeyboardInterrupt\n    return 1\n"
    )
    path = tmp_path / "huge.toml"
    path.write_text(
        BASE + '[sweep]\nsamples = 1_000_000_000\nmetrics = ["stop.py:third"]\n[sweep.vary]\n'
        '"plant.m" = { uniform = [0.15, 0.25] }\n'
    )
    tracemalloc.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            bbsweep.run(path, tmp_path / "out", workers=0, plots=False)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 200e6  # the index lists alone were gigabytes
    table, summary = bbsweep.results.read(tmp_path / "out")
    assert list(table["sample"]) == [0, 1] and summary["run"]["interrupted"] is True
