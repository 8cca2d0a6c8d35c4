"""The exported cart-pole FMU (blockbridge.fmi.export_fmu, FMI 2.0 and 3.0) as a plant block
(bb.blocks.FMU), closed by a blockbridge PID, against the in-process bb.CartPole.

A plant has no direct feedthrough: the force set at t_k acts over [t_k, t_k+1] and shows in
the sensors at t_k+1, in process and through the FMU alike, so co-simulation adds no delay
here and the two runs agree to 1e-9 rad (the issue's bound; on this build they are
bit-identical: the FMU runs the same C++ plant on the same doubles).
"""

from __future__ import annotations

import re
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmu_rewrite import with_model_description

import blockbridge as bb
from blockbridge.fmi import export_fmu
from blockbridge.fmi.fmu_error import FMUError

pytest.importorskip("fmpy")

SENSORS = ["x", "x_dot", "phi", "phi_dot"]
GAINS = {"kp": 100.0, "ki": 1.0, "kd": 20.0}


@pytest.fixture(scope="module", params=[2, 3], ids=["fmi2", "fmi3"])
def cartpole_fmu(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp(f"plant{request.param}") / "cartpole.fmu"
    return Path(export_fmu("cartpole", out, fmi_version=request.param))


def prefix(fmu: Path) -> str:
    """fmi2 or fmi3: the FMI functions' prefix for this FMU."""
    with zipfile.ZipFile(fmu) as z:
        return "fmi3" if b'fmiVersion="3.0"' in z.read("modelDescription.xml") else "fmi2"


def fmu_plant_run(fmu: Path, T: float, period: float, **parameters: float) -> bb.Result:
    plant = bb.blocks.FMU(fmu, inputs=["force"], outputs=SENSORS, parameters=parameters,
                          step_size=period, name="cartpole")
    sim = bb.Simulation(plant, dt=1e-3)
    sim.close_loop(bb.blocks.PID(**GAINS, sample_time=period))
    return sim.run(T, log=[*(f"cartpole.{s}" for s in SENSORS), "pid.force"])


def in_process_run(T: float, period: float, **parameters: float) -> bb.Result:
    sim = bb.Simulation(bb.CartPole(**parameters))
    sim.close_loop(bb.blocks.PID(**GAINS, sample_time=period))
    return sim.run(T, log=[*SENSORS, "pid.force"])


def test_the_cartpole_fmu_closed_by_a_pid_equals_the_in_process_plant(cartpole_fmu: Path) -> None:
    got = fmu_plant_run(cartpole_fmu, 10.0, 1e-3, phi0=0.1)
    want = in_process_run(10.0, 1e-3, phi0=0.1)
    assert got.completed and want.completed and len(got.t) == len(want.t) == 10001
    for s in SENSORS:
        np.testing.assert_allclose(got[f"cartpole.{s}"], want[s], rtol=0.0, atol=1e-9, err_msg=s)
    assert abs(want["phi"][-1]) < 1e-3 < abs(want["phi"][0])  # a loop that really balances


def test_parameters_set_by_name_reach_the_fmus_plant(cartpole_fmu: Path) -> None:
    changed = {"phi0": 0.15, "m": 0.3, "l": 0.35, "x0": 0.2}
    got = fmu_plant_run(cartpole_fmu, 2.0, 1e-3, **changed)
    want = in_process_run(2.0, 1e-3, **changed)
    assert got["cartpole.phi"][0] == 0.15 and got["cartpole.x"][0] == 0.2
    np.testing.assert_allclose(got["cartpole.phi"], want["phi"], rtol=0.0, atol=1e-9)
    default = in_process_run(2.0, 1e-3, phi0=0.15, x0=0.2)  # m and l made a difference
    assert np.max(np.abs(default["phi"] - want["phi"])) > 1e-4


def test_a_communication_step_of_five_base_steps(cartpole_fmu: Path) -> None:
    # doStep over h = 5 ms runs five base steps under one force, as the in-process plant
    # does under a PID sampled every 5 ms; between hits the FMU block holds its outputs,
    # so the sensors agree at the hits.
    got = fmu_plant_run(cartpole_fmu, 3.0, 5e-3, phi0=0.1)
    want = in_process_run(3.0, 5e-3, phi0=0.1)
    for s in SENSORS:
        np.testing.assert_allclose(got[f"cartpole.{s}"][::5], want[s][::5], rtol=0.0, atol=1e-9, err_msg=s)
    np.testing.assert_array_equal(got["cartpole.phi"][1:5], got["cartpole.phi"][0])  # held
    assert not np.array_equal(want["phi"][1:5], want["phi"][0:4])  # the in-process plant moves


def test_the_fmus_own_errors_arrive_with_its_message_and_the_instance_is_freed(cartpole_fmu: Path) -> None:
    log: list[str] = []
    plant = bb.blocks.FMU(cartpole_fmu, inputs=["force"], outputs=SENSORS, parameters={"m": -1.0},
                          name="cartpole", fmi_call_logger=log.append)
    sim = bb.Simulation(plant, dt=1e-3)
    sim.close_loop(bb.blocks.PID(**GAINS))
    with pytest.raises(FMUError) as caught:
        sim.run(1.0)
    e = caught.value
    fmi = prefix(cartpole_fmu)
    assert (e.call, e.status, e.time) == (f"{fmi}ExitInitializationMode", "Error", 0.0)
    assert str(cartpole_fmu) in str(e) and "the plant rejects its parameters" in str(e)
    assert "[OK]" not in str(e)  # the error's own messages, not the FMU's chatter before it
    assert [line.split("(")[0] for line in log][-2:] == [f"{fmi}ExitInitializationMode", f"{fmi}FreeInstance"]


def test_a_communication_step_that_is_not_whole_base_steps_is_the_fmus_error(cartpole_fmu: Path) -> None:
    plant = bb.blocks.FMU(cartpole_fmu, inputs=["force"], outputs=SENSORS, step_size=1.5e-3, name="cartpole")
    sim = bb.Simulation(plant, dt=5e-4)
    sim.close_loop(bb.blocks.PID(**GAINS))
    fmi = prefix(cartpole_fmu)
    with pytest.raises(FMUError, match=fmi + r"DoStep returned Error at t = 0 s(.|\n)*not a whole number"):
        sim.run(1.0)


def test_an_instance_the_fmu_refuses_is_named_with_its_reason(cartpole_fmu: Path, tmp_path: Path) -> None:
    # A modelDescription.xml from another export: the GUID is not the binary's.
    zero = rb'\1="{00000000-0000-0000-0000-000000000000}"'
    token = rb'(guid|instantiationToken)="[^"]*"'
    other_path = tmp_path / "other_guid.fmu"
    other = with_model_description(cartpole_fmu, other_path, lambda xml: re.sub(token, zero, xml))
    log: list[str] = []
    sim = bb.Simulation(bb.blocks.FMU(other, inputs=["force"], name="cartpole", fmi_call_logger=log.append),
                        dt=1e-3)
    sim.close_loop(bb.blocks.PID(**GAINS))
    instantiate = "fmi2Instantiate" if prefix(other) == "fmi2" else "fmi3InstantiateCoSimulation"
    with pytest.raises(FMUError, match=rf"other_guid.fmu': {instantiate} failed at t = 0 s") as caught:
        sim.run(1.0)
    assert caught.value.status is None and "is not this FMU's" in str(caught.value)
    assert [line.split("(")[0] for line in log] == [instantiate]  # nothing to free: it made none
