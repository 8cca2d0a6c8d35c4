"""The batch engine of blockbridge.sweep (a chunk's samples as the copies of bb.Batch runs) and
the nominal design made once per sweep: the same sweep serially, on a 2-worker LocalCluster and
on the batch engine gives the same table, metrics bit for bit; the case study's cascade diagram
runs in a batch; copies that stop early, fail or log decimated are the single runs' rows; what
cannot be a copy runs on its own with a note; a batch sweep's sample replays to the same bytes;
the workers never design the nominal controller (counted on them)."""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pandas as pd
import pytest
from test_sweep import BASE, FLAKY, comparable, write_sweep

from blockbridge import case_study, cli
from blockbridge import sweep as bbsweep
from blockbridge._core import DiagramError
from blockbridge.sweep import chunk, engines

distributed = pytest.importorskip("distributed")

ROOT = Path(__file__).resolve().parents[2]


def assert_same_table(got: pd.DataFrame, expected: pd.DataFrame) -> None:
    """Equal tables (sorted by sample), every value bit for bit (not within a tolerance)."""
    pd.testing.assert_frame_equal(comparable(got), comparable(expected), check_exact=True)


@pytest.fixture(scope="module")
def cluster() -> Iterator[tuple[Any, Any]]:
    """A 2-worker LocalCluster shared by this file's Dask sweeps (its workers' start-up, their
    imports mostly, is paid once), and a client of it."""
    with (
        distributed.LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.CRITICAL,
        ) as local,
        distributed.Client(local) as client,
    ):
        yield local, client


@pytest.fixture(scope="module")
def fifty(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, pd.DataFrame]:
    """test_sweep's 50-sample sweep and its table, run serially (each sample its own run)."""
    path = write_sweep(tmp_path_factory.mktemp("fifty"))
    return path, bbsweep.run(path, workers=0, plots=False).table


def test_serially_on_two_workers_and_on_the_batch_engine_the_table_is_the_same(
    tmp_path: Path, fifty: tuple[Path, pd.DataFrame], cluster: tuple[Any, Any]
) -> None:
    path, serial = fifty
    address = cluster[0].scheduler_address
    dask = bbsweep.run(path, scheduler=address, chunk=5, plots=False)
    assert dask.summary["run"]["workers"] == 2
    assert_same_table(dask.table, serial)
    here = bbsweep.run(path, tmp_path / "here", workers=0, engine="batch", threads=2, chunk=16, plots=False)
    assert here.summary["run"]["engine"] == "batch" and here.summary["run"]["chunk"] == 16
    assert "batch_fallback" not in here.summary["run"]  # every sample was a copy
    assert_same_table(here.table, serial)
    assert_same_table(pd.read_parquet(tmp_path / "here" / "samples.parquet"), serial)
    # Dask workers, each running its tasks as batches of 2 threads
    both = bbsweep.run(path, scheduler=address, chunk=10, engine="batch", threads=2, plots=False)
    assert both.summary["run"]["workers"] == 2 and both.summary["run"]["threads"] == 2
    assert_same_table(both.table, serial)


# Copies that stop early (the track limit), fail (a PID of gains 1e308 writes NaN: the plant
# refuses it), log every 3rd step, and several batches per task (chunk < the samples).
EDGES = """
[sweep]
samples = 24
seed = 3
[sweep.vary]
"controller.kp" = { choice = [100, -3000, 1e308] }
"controller.kd" = { choice = [20, 1e308] }
"run.log_every" = { choice = [1, 3] }
"plant.m" = { uniform = [0.15, 0.25] }
"""


def test_copies_that_stop_fail_or_decimate_are_their_single_runs(tmp_path: Path) -> None:
    path = tmp_path / "edges.toml"
    path.write_text(BASE + EDGES)
    spec = bbsweep.load(path)
    single = pd.DataFrame(engines.run_chunk(spec, list(range(spec.samples))))
    batched = pd.DataFrame(engines.run_chunk(spec, list(range(spec.samples)), engine="batch", threads=2))
    assert set(single["stop"]) == {"completed", "stop condition", "error"}
    stopped = single[single["stop"] != "completed"]
    assert set(stopped["run.log_every"]) == {1, 3}  # early ends with and without decimation
    assert single.loc[single["stop"] == "error", "error"].str.startswith("NonFiniteSignalError").all()
    assert_same_table(batched, single)


def test_the_case_studys_cascade_runs_in_a_batch() -> None:
    """examples/sweep_robustness.toml: the cascade (position loop -> angle PID), the low-pass,
    a tap at the tip and a noisy angle sensor, 5 s runs; its nominal design made once."""
    spec = dataclasses.replace(bbsweep.load(ROOT / "examples" / "sweep_robustness.toml"), samples=6)
    nominal = chunk.nominal_design(spec)
    assert nominal is not None
    cfg = bbsweep.sampling.case_config_of(spec, bbsweep.sample(spec, 0))
    sim, _ = case_study.build(cfg, nominal)
    assert cfg.controller.type == "cascade" and cfg.lpf_hz > 0 and cfg.disturbances
    assert {"position", "low_pass"} <= {b.name for b in sim.blocks}  # and the angle PID
    single = pd.DataFrame(engines.run_chunk(spec, list(range(6)), nominal))
    batched = pd.DataFrame(engines.run_chunk(spec, list(range(6)), nominal, engine="batch", threads=2))
    assert single["success"].any() and (single["steps"] == 5001).all()
    assert_same_table(batched, single)


def test_a_sample_that_cannot_be_a_copy_runs_on_its_own_with_a_note(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A Python controller is not run in a batch: the sample runs as its single run, and the
    summary and the command say so (and why)."""
    (tmp_path / "flaky.py").write_text(FLAKY)
    path = tmp_path / "flaky.toml"
    path.write_text(
        "disturbances = []\n[run]\nduration = 0.3\n[controller]\ntype = 'flaky.py:Flaky'\n"
        '[sweep]\nsamples = 6\nseed = 3\n[sweep.vary]\n"controller.args.fail" = { grid = [false, true] }\n'
        '"plant.m" = { normal = [0.2, 0.5] }\n'
    )
    single = bbsweep.run(path, workers=0, plots=False)
    batched = bbsweep.run(path, workers=0, engine="batch", plots=False)
    assert_same_table(batched.table, single.table)
    ran = int((batched.table["plant.m"] > 0).sum())  # a negative mass fails in its config, before any run
    assert 0 < ran < 6
    why = "[controller] type = 'flaky.py:Flaky' is a Python block; a batch runs C++ blocks per copy"
    assert batched.summary["run"]["batch_fallback"] == {why: ran}
    out = tmp_path / "out"
    assert cli.main(["sweep", str(path), "--out", str(out), "--workers", "0", "--engine", "batch"]) == 0
    printed = capsys.readouterr().out
    assert "6 samples in this process, as bb.Batch copies on 1 thread:" in printed
    assert f"{ran} samples ran on their own, not in a batch: {why}" in printed


def test_a_batch_sweeps_sample_replays_to_the_same_bytes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = write_sweep(tmp_path, samples=6)
    out = tmp_path / "sweep"
    command = ["sweep", str(path), "--out", str(out), "--workers", "0", "--no-progress", "--no-plots"]
    assert cli.main([*command, "--engine", "batch", "--threads", "2", "--chunk", "4"]) == 0
    assert "as bb.Batch copies on 2 threads" in capsys.readouterr().out
    row = pd.read_parquet(out / "samples.parquet").set_index("sample").loc[5]
    again = tmp_path / "again"
    code = cli.main(["run", str(path), "--sample", f"{out}:5", "--out", str(again), "--no-progress"])
    assert code == 0 and "the same bytes as in the sweep" in capsys.readouterr().out
    case, _, recorded = bbsweep.replay(path, f"{out}:5")
    assert bbsweep.log_digest(case.result) == recorded == row["log_sha256"]


def test_bad_engine_or_threads_are_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = write_sweep(tmp_path, samples=2)
    with pytest.raises(ValueError, match=r"engine = 'gpu': expected one of \('single', 'batch'\)"):
        bbsweep.run(path, workers=0, engine="gpu")
    with pytest.raises(ValueError, match="threads = 0: expected a whole number >= 1"):
        bbsweep.run(path, workers=0, engine="batch", threads=0)
    for bad in (["--engine", "gpu"], ["--threads", "0"]):
        with pytest.raises(SystemExit) as exit_:
            cli.main(["sweep", str(path), "--out", str(tmp_path / "o"), *bad])
        assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "invalid choice: 'gpu'" in err and "'0' is not a whole number >= 1" in err


# -- the nominal design, once per sweep ----------------------------------------------------------
LQR = BASE.replace('type = "pid"\nkp = 100.0\nki = 1.0\nkd = 20.0\n', 'type = "lqr"\n')


@pytest.mark.parametrize("engine", ["single", "batch"])
def test_the_nominal_design_is_made_once_per_sweep_not_on_the_workers(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, engine: str, cluster: tuple[Any, Any]
) -> None:
    """An LQR designed on the base case: counted here (once) and on each worker (never), on an
    existing 2-worker cluster running 8 tasks; a sample varying a [controller] key is designed
    on its own (on a worker)."""
    path = tmp_path / "lqr.toml"
    path.write_text(
        LQR + '[sweep]\nsamples = 8\nseed = 2\n[sweep.vary]\n"plant.m" = { uniform = [0.15, 0.25] }\n'
    )
    here: list[Any] = []
    design = case_study.controller_factory
    monkeypatch.setattr(case_study, "controller_factory", lambda *a: here.append(a) or design(*a))

    def count_designs() -> None:  # runs on each worker: counts its controller_factory's calls
        from blockbridge import case_study

        if not hasattr(case_study, "designs_counted"):
            original = case_study.controller_factory

            def counted(*args: Any) -> Any:
                case_study.designs_counted += 1  # type: ignore[attr-defined]
                return original(*args)

            case_study.controller_factory = counted
        case_study.designs_counted = 0  # type: ignore[attr-defined]

    def designs_counted() -> int:
        from blockbridge import case_study

        return int(case_study.designs_counted)  # type: ignore[attr-defined]

    local, client = cluster
    client.run(count_designs)
    result = bbsweep.run(path, scheduler=local.scheduler_address, chunk=1, engine=engine, plots=False)
    assert list(client.run(designs_counted).values()) == [0, 0]
    assert len(here) == 1  # the driver's one design, of the base case
    assert (result.table["error"] == "").all() and result.table["sample"].tolist() == list(range(8))
    # The rows are those of samples designed on the nominal rig where they run.
    assert_same_table(result.table, bbsweep.run(path, workers=0, plots=False).table)
    own = tmp_path / "own.toml"  # a sample that varies a [controller] key: its own design
    own.write_text(path.read_text() + '"controller.r" = { choice = [1.0, 2.0] }\n')
    bbsweep.run(own, scheduler=local.scheduler_address, chunk=4, engine=engine, plots=False)
    assert sum(client.run(designs_counted).values()) >= 2


def test_a_batch_that_is_refused_runs_its_samples_on_their_own(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Should bb.Batch refuse a group of copies (a diagram error), each sample still runs, on
    its own, with the reason noted: the table is unchanged."""
    from blockbridge.sweep import batch_engine

    path = write_sweep(tmp_path, samples=4)
    single = bbsweep.run(path, workers=0, plots=False)

    class Refusing:
        def __init__(self, *args: Any, **kwargs: Any) -> None:
            raise DiagramError("Batch: copy 1 is another diagram")

    monkeypatch.setattr(batch_engine, "Batch", Refusing)
    batched = bbsweep.run(path, workers=0, engine="batch", plots=False)
    assert_same_table(batched.table, single.table)
    why = "the batch refused it: DiagramError: Batch: copy 1 is another diagram"
    assert batched.summary["run"]["batch_fallback"] == {why: 4}
