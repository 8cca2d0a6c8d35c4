"""Results: what is logged, how it is saved, and that equal runs give equal bytes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import blockbridge as bb


def case(seed: int = 1) -> bb.Simulation:
    plant = bb.CartPole(
        phi0=0.1, sensors={"phi": bb.Sensor(noise_std=1e-3)}, seed=seed, disturbances=[bb.impulse(0.5, 0.5)]
    )
    sim = bb.Simulation(plant)
    sim.close_loop(bb.blocks.PID(kp=100.0, ki=20.0, kd=20.0))
    return sim


def test_default_log_is_the_plant_outputs_and_the_applied_force() -> None:
    result = case().run(1.0)
    assert result.names == ["x", "x_dot", "phi", "phi_dot", "force"]
    assert len(result.t) == 1001 and result.t[-1] == pytest.approx(1.0)
    assert result["phi"].dtype == np.float64 and result["phi"].shape == (1001,)
    with pytest.raises(KeyError, match="no logged signal 'theta'"):
        result["theta"]


def test_log_selection_by_ref_and_by_name() -> None:
    sim = case()
    pid = next(b for b in sim.blocks if b.name == "pid")
    result = sim.run(0.2, log=["phi", pid.output("force"), "plant.force_applied"])
    assert result.names == ["phi", "pid.force", "plant.force_applied"]  # named as asked
    np.testing.assert_array_equal(result["pid.force"], result["plant.force_applied"])
    sim.log("pid.force", "u")
    assert "u" in sim.run(0.2)
    with pytest.raises(bb.DiagramError, match="no block named 'nobody'"):
        sim.run(0.1, log=["nobody.y"])


def test_csv_and_npz(tmp_path: Path) -> None:
    result = case().run(0.5)
    csv = result.to_csv(tmp_path / "log.csv")
    lines = csv.read_text().splitlines()
    assert lines[0] == "t,x,x_dot,phi,phi_dot,force"
    assert len(lines) == 1 + 501
    back = np.loadtxt(csv, delimiter=",", skiprows=1)
    np.testing.assert_array_equal(back[:, 3], result["phi"])  # 17 digits round-trip exactly
    npz = np.load(result.to_npz(tmp_path / "log.npz"))
    np.testing.assert_array_equal(npz["phi"], result["phi"])
    assert str(npz["stop"]) == "completed"


def test_same_configuration_gives_the_same_bytes(tmp_path: Path) -> None:
    a = case(seed=5).run(1.0).to_csv(tmp_path / "a.csv").read_bytes()
    b = case(seed=5).run(1.0).to_csv(tmp_path / "b.csv").read_bytes()
    c = case(seed=6).run(1.0).to_csv(tmp_path / "c.csv").read_bytes()
    assert a == b and a != c


def test_vector_signals_are_two_dimensional() -> None:
    sim = bb.Simulation(dt=0.1)
    const = sim.add(bb.blocks.Constant([1.0, 2.0, 3.0]))
    result = sim.run(0.2, log=[const.output("y")])
    assert result["constant.y"].shape == (3, 3)
    header, data = result.columns()
    assert header == ["t", "constant.y[0]", "constant.y[1]", "constant.y[2]"]
    np.testing.assert_array_equal(data[:, 1:], [[1, 2, 3]] * 3)


# -- storage: views of the engine's log, decimation, streaming ------------------------------
def vector_case() -> bb.Simulation:
    """The closed loop, with a width-2 signal logged too (a vector column)."""
    sim = case()
    sim.add(bb.blocks.Constant([1.5, -2.5], name="pair"))
    sim.log("pair.y", "pair")
    return sim


def test_signals_are_views_of_one_table_not_copies() -> None:
    result = case().run(1.0)
    assert result.table is not None and result.table.shape == (1001, 6)
    for values in (result.t, *result.signals.values()):
        assert np.shares_memory(values, result.table)
        assert not values.flags.writeable  # a view of the run's log, not scratch space
    header, data = result.columns()
    assert data is result.table and header == ["t", *result.names]


def test_log_every_keeps_exactly_every_nth_row() -> None:
    full, decimated = vector_case().run(2.0), vector_case().run(2.0, log_every=10)
    assert decimated.steps == full.steps == 2001 and len(decimated.t) == 201
    np.testing.assert_array_equal(decimated.table, full.table[::10])
    assert decimated.metadata["log_every"] == 10
    # The last logged row need not be the last step: 2.0 s at 1 ms, every 7th step ends at step 1995.
    assert vector_case().run(2.0, log_every=7).t[-1] == full.t[1995]
    for bad in (0, -3, 2.5, True):
        with pytest.raises(bb.ParameterError, match="log_every"):
            case().run(0.1, log_every=bad)  # type: ignore[arg-type]


def test_a_streamed_csv_is_the_in_memory_csv_byte_for_byte(tmp_path: Path) -> None:
    # 30 s: 30001 rows of 8 columns, more than one 1 MiB chunk.
    memory = vector_case().run(30.0)
    memory.to_csv(tmp_path / "memory.csv")
    streamed = vector_case().run(30.0, stream_to=tmp_path / "stream.csv")
    assert (tmp_path / "stream.csv").read_bytes() == (tmp_path / "memory.csv").read_bytes()
    assert streamed.names == memory.names and streamed["pair"].shape == (30001, 2)
    np.testing.assert_array_equal(streamed.table, memory.table)


def test_a_streamed_npy_is_numpys_own_file_and_memory_mapped(tmp_path: Path) -> None:
    memory = vector_case().run(30.0, log_every=3)
    streamed = vector_case().run(30.0, log_every=3, stream_to=tmp_path / "stream.npy")
    records = np.load(tmp_path / "stream.npy")
    assert records.dtype.names == ("t", *memory.names) and records["pair"].shape == (10001, 2)
    np.save(tmp_path / "numpy.npy", records)  # numpy's writer, as the reference for the bytes
    assert (tmp_path / "stream.npy").read_bytes() == (tmp_path / "numpy.npy").read_bytes()
    assert isinstance(streamed.table, np.memmap)  # nothing read into memory until used
    np.testing.assert_array_equal(streamed.table, memory.table)
    assert streamed.stop == "completed" and streamed.steps == 30001


def test_a_stream_keeps_what_ran_when_the_run_fails(tmp_path: Path) -> None:
    class Fails(bb.Block):
        def __init__(self) -> None:
            super().__init__(inputs={"phi": 1}, outputs={"force": 1})

        def outputs(self, ctx: bb.Context, u: dict, y: dict) -> None:
            if ctx.step == 50_000:
                raise RuntimeError("boom")
            y["force"][0] = -100.0 * u["phi"][0]

    sim = bb.Simulation(bb.CartPole(phi0=0.01))
    sim.close_loop(Fails())
    with pytest.raises(RuntimeError, match="boom") as info:
        sim.run(100.0, stream_to=tmp_path / "log.npy")
    partial = info.value.partial_result  # type: ignore[attr-defined]
    assert partial.stop == "error" and len(partial.t) == 50_000  # steps 0 .. 49 999, from the file
    np.testing.assert_allclose(partial.t, np.arange(50_000) * 1e-3, rtol=0, atol=1e-9)
    with pytest.raises(bb.ParameterError, match=r"'stream_to': 'log.txt': expected a path ending in .csv"):
        sim.run(1.0, stream_to="log.txt")
    missing = tmp_path / "missing" / "log.csv"
    with pytest.raises(OSError, match=r"log file '.*missing/log.csv': cannot open it for writing \(No such"):
        case().run(1.0, stream_to=missing)


def test_a_saved_log_loads_back(tmp_path: Path) -> None:
    result = vector_case().run(0.5)
    loaded = bb.Result.load(result.to_csv(tmp_path / "log.csv"))
    assert loaded.names == result.names
    np.testing.assert_array_equal(loaded.table, result.table)
