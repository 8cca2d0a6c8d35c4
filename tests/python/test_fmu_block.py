"""bb.blocks.FMU: FMI 2.0 and 3.0 co-simulation FMUs as blocks, through fmpy.

The fixtures are FMUs built here, in the test, from tests/python/fmu_block_fixtures/:
a discrete PID exported by pythonfmu (FMI 2.0) and by pythonfmu3 (FMI 3.0), and a gain
whose output follows its input within a communication point. Their binaries embed
Python and run in this process (the symbols come from the running interpreter).
"""

from __future__ import annotations

import gc
import os
import re
import shutil
import subprocess
import sys
import tempfile
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from fmu_rewrite import with_model_description

import blockbridge as bb
from recording import Recorder

pytest.importorskip("fmpy")
pythonfmu = pytest.importorskip("pythonfmu")
pythonfmu3 = pytest.importorskip("pythonfmu3")

from blockbridge.fmi.fmu_error import FMUError  # noqa: E402 (needs fmpy, skipped above without it)

FIXTURES = Path(__file__).parent / "fmu_block_fixtures"
GAINS = {"kp": 100.0, "ki": 1.0, "kd": 20.0, "n": 100.0}


@pytest.fixture(scope="module")
def fmus(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The fixture FMUs, built once for this module (pythonfmu takes ~0.1 s each)."""
    out = tmp_path_factory.mktemp("fmus")
    law = [str(FIXTURES / "pid_law.py")]
    built = {
        "pid2": pythonfmu.FmuBuilder.build_FMU(FIXTURES / "pid_controller.py", dest=out, project_files=law),
        "pid3": pythonfmu3.FmuBuilder.build_FMU(FIXTURES / "pid_controller3.py", dest=out, project_files=law),
        "gain": pythonfmu.FmuBuilder.build_FMU(FIXTURES / "feedthrough_gain.py", dest=out),
        "gain3": pythonfmu3.FmuBuilder.build_FMU(FIXTURES / "feedthrough_gain3.py", dest=out),
    }
    fixed = out / "fixed"
    fixed.mkdir()
    built["pid2_fixed_step"] = pythonfmu.FmuBuilder.build_FMU(
        FIXTURES / "pid_controller.py",
        dest=fixed,
        project_files=law,
        canHandleVariableCommunicationStepSize=False,
    )
    return {k: Path(v) for k, v in built.items()}


class UnitDelay(bb.Block):
    """y[k] = u[k-1], y[0] = 0: the co-simulation's one-step relation, in process."""

    def __init__(self, period: float) -> None:
        super().__init__(inputs={"u": 1}, outputs={"force": 1}, sample_time=period,
                         direct_feedthrough=False, state=1)

    def outputs(self, ctx: bb.Context, u: bb.Ports, y: bb.Ports) -> None:
        y.force = ctx.state[0]

    def update(self, ctx: bb.Context, u: bb.Ports) -> None:
        ctx.state[0] = u.u


def in_process_pid_one_step_late(period: float, T: float) -> bb.Result:
    """bb.blocks.PID (C++) followed by a unit delay, driving the same cart-pole."""
    sim = bb.Simulation(bb.CartPole(phi0=0.1))
    pid = sim.add(bb.blocks.PID(**GAINS, sample_time=period, output="u"))
    delay = sim.add(UnitDelay(period))
    sim.connect(sim.plant.output("phi"), pid.input("phi"))
    sim.connect(pid.output("u"), delay.input("u"))
    sim.connect(delay.output("force"), sim.plant.input("force"))
    return sim.run(T)


def fmu_pid(fmu: Path, period: float, T: float) -> bb.Result:
    sim = bb.Simulation(bb.CartPole(phi0=0.1))
    sim.close_loop(bb.blocks.FMU(fmu, inputs=["phi"], outputs=["force"], parameters=GAINS, step_size=period))
    return sim.run(T)


# -- the closed loop: equal to the in-process PID, to the bit ------------------
@pytest.mark.parametrize("version", ["pid2", "pid3"])
@pytest.mark.parametrize("steps_per_sample", [1, 5])
def test_a_pid_fmu_drives_the_cartpole_as_the_in_process_pid_one_step_later(
    fmus: dict[str, Path], version: str, steps_per_sample: int
) -> None:
    # Bit-equal, not merely close: the FMU's PID (Python floats) does the C++ PID's
    # operations in the same order on the same doubles (IEEE 754, no fused multiply-add
    # on x86-64's baseline), and both see the same h; any difference in which step's
    # output is read would change phi by far more than 1e-12 within a step.
    period = 1e-3 * steps_per_sample
    got = fmu_pid(fmus[version], period, 3.0)
    want = in_process_pid_one_step_late(period, 3.0)
    assert got.completed and want.completed
    assert got["force"][0] == 0.0 and got["force"][steps_per_sample] == -100.0 * 0.1
    np.testing.assert_array_equal(got["force"], want["force"])
    np.testing.assert_array_equal(got["phi"], want["phi"])
    assert abs(got["phi"][-1]) < 1e-3  # and it balances: the loop is a real one


def test_without_the_delay_the_in_process_pid_differs(fmus: dict[str, Path]) -> None:
    # The reference above is not trivially met: the same PID without the one-step
    # delay gives another trajectory.
    sim = bb.Simulation(bb.CartPole(phi0=0.1))
    sim.close_loop(bb.blocks.PID(**GAINS))
    undelayed = sim.run(3.0)
    got = fmu_pid(fmus["pid2"], 1e-3, 3.0)
    assert np.max(np.abs(got["phi"] - undelayed["phi"])) > 1e-5


def test_instances_are_independent_and_each_run_starts_afresh(fmus: dict[str, Path]) -> None:
    # Two blocks of one FMU file, stepped in turn: each its own unpacked copy, library and
    # instance; a second run of a block is a new instance, so it repeats the first.
    alone = fmu_pid(fmus["pid2"], 1e-3, 1.0)
    sims = []
    for _ in range(2):
        sim = bb.Simulation(bb.CartPole(phi0=0.1))
        sim.close_loop(bb.blocks.FMU(fmus["pid2"], parameters=GAINS))
        sims.append(sim)
    first, second = sims[0].run(1.0), sims[1].run(1.0)
    again = sims[0].run(1.0)
    for r in (first, second, again):
        np.testing.assert_array_equal(r["phi"], alone["phi"])


def test_without_fmpy_the_block_says_what_to_install(
    fmus: dict[str, Path], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(sys.modules, "fmpy", None)  # import fmpy now raises ImportError
    with pytest.raises(ImportError, match=r"bb.blocks.FMU needs fmpy: pip install 'blockbridge-ode\[fmi\]'"):
        bb.blocks.FMU(fmus["pid2"])
    # and blockbridge itself imports without it
    code = "import sys; sys.modules['fmpy'] = None; import blockbridge as bb; print(bb.blocks.FMU.__name__)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and done.stdout.strip() == "FMU", done.stderr


# -- which step's outputs a block sees ---------------------------------------
class Ramp(bb.Block):
    """u(t_k) = k + 1."""

    def __init__(self) -> None:
        super().__init__(outputs={"u": 1})

    def outputs(self, ctx: bb.Context, u: bb.Ports, y: bb.Ports) -> None:
        y.u = ctx.step + 1.0


def gain_run(fmu: Path, *, feedthrough: bool, period: float = 1e-3, T: float = 0.01) -> bb.Result:
    sim = bb.Simulation(dt=1e-3)
    ramp = sim.add(Ramp())
    gain = sim.add(bb.blocks.FMU(fmu, inputs={"u": "u"}, outputs=["y", "steps"], parameters={"k": 3.0},
                                 step_size=period, direct_feedthrough=feedthrough, name="gain"))
    sim.connect(ramp.output("u"), gain.input("u"))
    return sim.run(T, log=[ramp.output("u"), gain.output("y"), gain.output("steps")])


def test_outputs_are_those_of_the_last_communication_point_by_default(fmus: dict[str, Path]) -> None:
    r = gain_run(fmus["gain"], feedthrough=False)
    u, y = r["ramp.u"], r["gain.y"]
    assert y[0] == 0.0  # after initialization: k times the input's start value 0
    np.testing.assert_array_equal(y[1:], 3.0 * u[:-1])  # y(t_k) from u(t_k-1)
    np.testing.assert_array_equal(r["gain.steps"], np.arange(len(u)))  # one doStep per sample


def test_direct_feedthrough_sets_the_inputs_before_reading(fmus: dict[str, Path]) -> None:
    r = gain_run(fmus["gain"], feedthrough=True)
    np.testing.assert_array_equal(r["gain.y"], 3.0 * r["ramp.u"])  # y(t_k) from u(t_k)


def test_direct_feedthrough_does_not_hide_a_do_step_delay(fmus: dict[str, Path]) -> None:
    # The PID's output changes only in doStep: reading after setting shows nothing new.
    sim = bb.Simulation(dt=1e-3)
    ramp = sim.add(Ramp())
    pid = sim.add(bb.blocks.FMU(fmus["pid2"], inputs={"u": "phi"}, outputs=["force"],
                                parameters={"kp": 2.0}, direct_feedthrough=True))
    sim.connect(ramp.output("u"), pid.input("u"))
    r = sim.run(0.01, log=[ramp.output("u"), pid.output("force")])
    force, u = r["pid_controller.force"], r["ramp.u"]
    assert force[0] == 0.0
    np.testing.assert_array_equal(force[1:], -2.0 * u[:-1])


@pytest.mark.parametrize("version", ["gain", "gain3"])
@pytest.mark.parametrize(
    ("parameters", "gain"),
    [({"k": 3.0}, 3.0), ({"k": 3.0, "sign": -1}, -3.0), ({"k": 3.0, "enabled": False}, 0.0)],
)
def test_real_integer_and_boolean_parameters_are_set_by_name(
    fmus: dict[str, Path], version: str, parameters: dict, gain: float
) -> None:
    sim = bb.Simulation(dt=1e-3)
    ramp = sim.add(Ramp())
    fmu = sim.add(bb.blocks.FMU(fmus[version], outputs=["y"], parameters=parameters, step_size=1e-3,
                                direct_feedthrough=True, name="gain"))
    sim.connect(ramp.output("u"), fmu.input("u"))
    r = sim.run(0.005, log=[ramp.output("u"), fmu.output("y")])
    np.testing.assert_array_equal(r["gain.y"], gain * r["ramp.u"])


def test_a_communication_step_of_k_base_steps_holds_between_hits(fmus: dict[str, Path]) -> None:
    r = gain_run(fmus["gain"], feedthrough=False, period=3e-3, T=0.012)
    u, y = r["ramp.u"], r["gain.y"]
    # hits at steps 0, 3, 6, 9, 12; y at hit k*3 comes from u at hit (k-1)*3, held between
    want = np.repeat([0.0, 3.0 * u[0], 3.0 * u[3], 3.0 * u[6], 3.0 * u[9]], 3)[: len(u)]
    np.testing.assert_array_equal(y, want)
    np.testing.assert_array_equal(r["gain.steps"], np.repeat([0.0, 1.0, 2.0, 3.0, 4.0], 3)[: len(u)])


# -- the FMI calls, recorded ---------------------------------------------------
def calls_of(log: list[str]) -> list[str]:
    return [line.split("(", 1)[0] for line in log]


def test_the_lifecycle_calls_and_their_times(fmus: dict[str, Path]) -> None:
    log: list[str] = []
    sim = bb.Simulation(bb.CartPole(phi0=0.1))
    sim.close_loop(bb.blocks.FMU(fmus["pid2"], parameters={"kp": 5.0}, fmi_call_logger=log.append))
    sim.run(0.002)  # rows 0, 1, 2; the FMU steps to 0.002 and no further, as the plant does
    step = ["fmi2GetReal", "fmi2SetReal", "fmi2DoStep"]
    assert calls_of(log) == [
        "fmi2Instantiate", "fmi2SetReal", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
        "fmi2ExitInitializationMode", *step, *step, "fmi2GetReal", "fmi2Terminate", "fmi2FreeInstance",
    ]
    assert "vr=[0], nvr=1, value=[5.0]" in log[1]  # kp (value reference 0) before initialization
    assert "startTime=0.0" in log[2]
    do_steps = [line for line in log if line.startswith("fmi2DoStep")]
    points = [float(re.search(r"currentCommunicationPoint=([^,]+)", s).group(1)) for s in do_steps]
    assert points == pytest.approx([0.0, 0.001], abs=1e-15)  # the last doStep ends at t = T
    assert all("communicationStepSize=0.001" in s for s in do_steps)
    log.clear()
    sim.run(0.0)  # a new run: a new instance
    assert calls_of(log)[0] == "fmi2Instantiate" and calls_of(log)[-1] == "fmi2FreeInstance"


@pytest.mark.parametrize("version", ["pid2", "pid3"])
def test_fmu_logging_is_the_instances_logging_on(fmus: dict[str, Path], version: str) -> None:
    for on in (True, False):
        log: list[str] = []
        sim = bb.Simulation(bb.CartPole(phi0=0.1))
        fmu = bb.blocks.FMU(fmus[version], step_size=1e-3, fmu_logging=on, fmi_call_logger=log.append)
        sim.close_loop(fmu)
        sim.run(0.0)
        assert f"loggingOn={on})" in log[0] or f"loggingOn={on}," in log[0], log[0]


def test_a_run_with_an_fmu_block_cannot_be_resumed(fmus: dict[str, Path]) -> None:
    # Its instance was freed when the run ended: resume says so rather than call into it.
    sim = bb.Simulation(bb.CartPole(phi0=0.1))
    sim.close_loop(bb.blocks.FMU(fmus["pid2"], parameters={"kp": 5.0}))
    sim.run(0.002)
    with pytest.raises(bb.ParameterError, match=r"instance is freed when its run ends.*run without resume"):
        sim.run(0.002, resume=True)


def test_fmi3_lifecycle_calls(fmus: dict[str, Path]) -> None:
    log: list[str] = []
    sim = bb.Simulation(bb.CartPole(phi0=0.1))
    fmu = bb.blocks.FMU(fmus["pid3"], parameters={"kp": 5.0}, step_size=1e-3, fmi_call_logger=log.append)
    sim.close_loop(fmu)
    sim.run(0.001)  # rows 0 and 1: one doStep, ending at t = T
    step = ["fmi3GetFloat64", "fmi3SetFloat64", "fmi3DoStep"]
    assert calls_of(log) == [
        "fmi3InstantiateCoSimulation", "fmi3SetFloat64", "fmi3EnterInitializationMode",
        "fmi3ExitInitializationMode", *step, "fmi3GetFloat64", "fmi3Terminate", "fmi3FreeInstance",
    ]


def test_another_blocks_error_still_frees_the_instance(fmus: dict[str, Path]) -> None:
    log: list[str] = []
    sim = bb.Simulation(dt=1e-3)
    fmu = sim.add(bb.blocks.FMU(fmus["pid2"], fmi_call_logger=log.append))
    bad = sim.add(Recorder("bad", [], fail_in="update", fail_at=2))
    sim.connect(fmu.output("force"), bad.input("u"))
    sim.connect(bad.output("y"), fmu.input("phi"))
    with pytest.raises(ValueError, match="planted failure"):
        sim.run(1.0)
    assert calls_of(log)[-2:] == ["fmi2Terminate", "fmi2FreeInstance"]


# -- an FMU's error ------------------------------------------------------------
def test_an_fmu_error_names_the_fmu_the_call_the_time_and_its_message(fmus: dict[str, Path]) -> None:
    log: list[str] = []
    sim = bb.Simulation(bb.CartPole(phi0=0.1))
    sim.close_loop(bb.blocks.FMU(fmus["pid2"], parameters={"kp": 100.0, "fail_at": 0.25},
                                 fmi_call_logger=log.append))
    with pytest.raises(FMUError) as caught:
        sim.run(1.0)
    e = caught.value
    assert isinstance(e, bb.Error) and isinstance(e, RuntimeError)
    assert e.call == "fmi2DoStep" and e.status == "Discard" and e.time == pytest.approx(0.25)
    assert e.fmu == str(fmus["pid2"])
    text = str(e)
    assert str(fmus["pid2"]) in text and "fmi2DoStep returned Discard at t = 0.25 s" in text
    assert "fail_at = 0.25 reached at t = 0.25" in text  # the FMU's own logged message
    assert e.partial_result.t[-1] == pytest.approx(0.249)  # the log up to the failure survives
    # after an error status: freed, not terminated (the standard allows no Terminate then)
    assert calls_of(log)[-2:] == ["fmi2DoStep", "fmi2FreeInstance"]
    # the process and the block survive: the next run makes a new instance and fails alike
    with pytest.raises(FMUError, match=r"at t = 0\.25 s"):
        sim.run(1.0)


def test_after_fatal_no_call_is_made_and_the_block_refuses_to_run_again(fmus: dict[str, Path]) -> None:
    # pythonfmu3 answers a Python exception in doStep with fmi3Fatal. The standard then
    # allows no call at all, not even fmi3FreeInstance, for any instance of the FMU.
    log: list[str] = []
    sim = bb.Simulation(bb.CartPole(phi0=0.1))
    sim.close_loop(bb.blocks.FMU(fmus["pid3"], parameters={"kp": 100.0, "raise_at": 0.1}, step_size=1e-3,
                                 fmi_call_logger=log.append))
    with pytest.raises(FMUError) as caught:
        sim.run(1.0)
    e = caught.value
    assert (e.call, e.status, e.time) == ("fmi3DoStep", "Fatal", pytest.approx(0.1))
    assert "Fatal py exception encountered: [doStep]" in str(e)
    assert log[-1].startswith("fmi3DoStep") and log[-1].endswith("-> FATAL")  # nothing after it
    log.clear()
    with pytest.raises(FMUError, match=r"an earlier call returned Fatal"):
        sim.run(1.0)
    assert log == []


def test_an_fmi3_fmu_asking_to_terminate_stops_the_run(fmus: dict[str, Path]) -> None:
    sim = bb.Simulation(bb.CartPole(phi0=0.1))
    sim.close_loop(bb.blocks.FMU(fmus["pid3"], parameters={**GAINS, "stop_at": 0.5}, step_size=1e-3))
    r = sim.run(2.0)
    assert r.stop == "stop condition" and "asked to terminate at t = 0.5 s" in r.reason
    assert r.t[-1] == pytest.approx(0.5)


# -- checks at construction: FMU file and variable named ----------------------
@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"inputs": ["theta"]}, bb.DiagramError, r"has no variable named 'theta' \(its inputs: 'phi'\)"),
        ({"outputs": ["phi"]}, bb.DiagramError, r"'phi' has causality 'input'; a block output must map"),
        ({"inputs": ["kp"]}, bb.DiagramError, r"'kp' has causality 'parameter'; a block input must map"),
        ({"inputs": "phi"}, bb.DiagramError, r"inputs = 'phi' is a string"),
        ({"parameters": {"kq": 1.0}}, bb.ParameterError, r"no parameter named 'kq' \(its parameters: 'fail"),
        ({"parameters": {"phi": 1.0}}, bb.ParameterError, r"'phi' has causality 'input'"),
        ({"parameters": {"kp": "1"}}, bb.ParameterError, r"parameter 'kp' = '1' is not valid: expected a"),
        ({"parameters": {"kp": float("nan")}}, bb.ParameterError, r"parameter 'kp' = nan is not valid"),
        ({"step_size": 0.0}, bb.ParameterError, r"step_size = 0.0 is not valid"),
        ({"parameters": {"kp": True}}, bb.ParameterError, r"parameter 'kp' = True is not valid"),
        ({"direct_feedthrough": 1}, bb.ParameterError, r"direct_feedthrough = 1 is invalid"),
        ({"fmu_logging": "no"}, bb.ParameterError, r"fmu_logging = 'no' is invalid"),
    ],
)
def test_a_bad_mapping_names_the_fmu_and_the_variable(
    fmus: dict[str, Path], kwargs: dict, error: type[Exception], message: str
) -> None:
    with pytest.raises(error, match=message) as caught:
        bb.blocks.FMU(fmus["pid2"], **kwargs)
    assert str(fmus["pid2"]) in str(caught.value)


def test_a_non_real_variable_is_refused(fmus: dict[str, Path]) -> None:
    with pytest.raises(bb.DiagramError, match=r"output 'mode' is of type Integer; a block port carries"):
        bb.blocks.FMU(fmus["gain"], outputs=["mode"], step_size=1e-3)
    # by default only the Real outputs become ports
    assert bb.blocks.FMU(fmus["gain"], step_size=1e-3).output_widths == {"y": 1, "steps": 1}


def test_integer_and_boolean_parameters_take_their_own_types(fmus: dict[str, Path]) -> None:
    with pytest.raises(bb.ParameterError, match=r"'sign' = 1.5 is not valid: expected an integer"):
        bb.blocks.FMU(fmus["gain"], parameters={"sign": 1.5}, step_size=1e-3)
    with pytest.raises(bb.ParameterError, match=r"'enabled' = 1 is not valid: expected True or False"):
        bb.blocks.FMU(fmus["gain"], parameters={"enabled": 1}, step_size=1e-3)
    with pytest.raises(bb.ParameterError, match=r"'label' is of type String; only scalar Real, Integer"):
        bb.blocks.FMU(fmus["gain"], parameters={"label": "x"}, step_size=1e-3)


def test_the_default_name_is_the_files_stem(fmus: dict[str, Path], tmp_path: Path) -> None:
    assert bb.blocks.FMU(fmus["pid2"]).name == "pid_controller"
    odd = tmp_path / "my pid.v2.fmu"
    odd.write_bytes(fmus["pid2"].read_bytes())
    block = bb.blocks.FMU(odd)
    assert block.name == "my_pid_v2"
    sim = bb.Simulation(bb.CartPole(phi0=0.1))
    sim.close_loop(block)
    assert sim.run(0.01, log=["my_pid_v2.force"])["my_pid_v2.force"][1] == 0.0  # kp = 0: its start value


def test_the_files_that_are_not_fmus(tmp_path: Path) -> None:
    with pytest.raises(bb.ParameterError, match=r"nothere.fmu': no such file"):
        bb.blocks.FMU(tmp_path / "nothere.fmu")
    text = tmp_path / "text.fmu"
    text.write_text("not a zip")
    with pytest.raises(bb.ParameterError, match=r"text.fmu' cannot be read: File is not a zip file"):
        bb.blocks.FMU(text)


def test_an_fmu_without_a_binary_for_this_machine(fmus: dict[str, Path], tmp_path: Path) -> None:
    stripped = tmp_path / "windows_only.fmu"
    with zipfile.ZipFile(fmus["pid3"]) as src, zipfile.ZipFile(stripped, "w") as out:
        for item in src.infolist():
            if "x86_64-linux" not in item.filename:
                out.writestr(item, src.read(item))
    with pytest.raises(bb.ParameterError, match=r"windows_only.fmu' has no binary for this platform: no "
                       r"binaries/x86_64-linux/PidController3.so \(binaries for: x86_64-windows"):
        bb.blocks.FMU(stripped, step_size=1e-3)


def test_a_model_exchange_only_fmu_is_refused(fmus: dict[str, Path], tmp_path: Path) -> None:
    me = b'<ModelExchange modelIdentifier="PidController"/>'
    me_only = with_model_description(
        fmus["pid2"], tmp_path / "me_only.fmu", lambda xml: re.sub(rb"<CoSimulation [^>]*/>", me, xml)
    )
    with pytest.raises(bb.ParameterError, match=r"me_only.fmu' has no co-simulation interface \(Model"):
        bb.blocks.FMU(me_only)


def test_the_communication_step_is_checked(fmus: dict[str, Path]) -> None:
    assert bb.blocks.FMU(fmus["pid2"]).interface.step_size == 0.001  # DefaultExperiment stepSize
    assert bb.blocks.FMU(fmus["pid2"], step_size=0.004).interface.step_size == 0.004
    with pytest.raises(bb.ParameterError, match=r"PidController3.fmu' has no DefaultExperiment stepSize"):
        bb.blocks.FMU(fmus["pid3"])
    fixed = fmus["pid2_fixed_step"]
    with pytest.raises(bb.ParameterError, match=r"0\.002 s differs from its DefaultExperiment stepSize"):
        bb.blocks.FMU(fixed, step_size=0.002)
    assert bb.blocks.FMU(fixed, step_size=0.001).interface.step_size == 0.001
    sim = bb.Simulation(bb.CartPole())
    sim.close_loop(bb.blocks.FMU(fmus["pid2"], step_size=0.0015))
    with pytest.raises(bb.DiagramError, match=r"'pid_controller': sample period 0\.0015 s is not a whole"):
        sim.run(0.01)


# -- a bad FMU leaves the process as it was ----------------------------------------
def _with_library(fmu: Path, out: Path, edit: Callable[[bytes], bytes]) -> Path:
    """`out`: `fmu` with edit(its Linux shared library's bytes) in place of the library."""
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            is_library = item.filename.startswith("binaries/linux64/") and item.filename.endswith(".so")
            dst.writestr(item, edit(data) if is_library else data)
    return out


def _other_architecture(elf: bytes) -> bytes:
    return elf[:18] + (183).to_bytes(2, "little") + elf[20:]  # e_machine: AArch64, not x86-64


@pytest.mark.parametrize(
    "edit", [lambda _: b"not a shared library\n" * 64, _other_architecture], ids=["garbage", "aarch64"]
)
def test_a_binary_that_fails_to_load_leaves_the_working_directory_and_later_fmus_alone(
    fmus: dict[str, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch, edit: Callable[[bytes], bytes]
) -> None:
    monkeypatch.chdir(tmp_path)
    bad = _with_library(fmus["pid2"], tmp_path / "bad.fmu", edit)
    block = bb.blocks.FMU(bad, inputs=["phi"], outputs=["force"], parameters=GAINS, step_size=1e-3)
    unpacked = block._instance._unzip_dir
    sim = bb.Simulation(bb.CartPole(phi0=0.1))
    sim.close_loop(block)
    loads = r"(?s)load failed .*cannot load the FMU's shared library .*PidController\.so: "
    with pytest.raises(FMUError, match=loads):
        sim.run(0.01)
    assert os.getcwd() == str(tmp_path)
    del sim, block
    gc.collect()
    assert not unpacked.exists()  # the block's files are gone, and the process does not stand in them
    assert Path.cwd() == tmp_path
    Path("relative.txt").write_text("written")
    assert (tmp_path / "relative.txt").read_text() == "written"
    assert fmu_pid(fmus["pid2"], 1e-3, 0.1).completed  # a good FMU still loads and runs


def test_the_unpacked_fmu_is_not_deleted_while_the_process_stands_in_it(
    fmus: dict[str, Path], monkeypatch: pytest.MonkeyPatch
) -> None:
    block = bb.blocks.FMU(fmus["pid2"], inputs=["phi"], outputs=["force"], step_size=1e-3)
    binaries = block._instance._unzip_dir / "binaries"
    monkeypatch.chdir(binaries)
    del block
    gc.collect()
    try:
        assert Path.cwd() == binaries.resolve()  # raises FileNotFoundError were it deleted
    finally:
        monkeypatch.undo()
        shutil.rmtree(binaries.parent, ignore_errors=True)


# -- unpacking is bounded --------------------------------------------------------
def _with_entries(fmu: Path, out: Path, entries: dict[str, bytes]) -> Path:
    """`out`: `fmu` with `entries` (name -> bytes) added, deflated."""
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as dst:
        for item in src.infolist():
            dst.writestr(item, src.read(item))
        for name, data in entries.items():
            dst.writestr(name, data)
    return out


def _claiming(fmu: Path, name: str, size: int) -> Path:
    """`fmu` with its central directory rewritten so that entry `name` claims `size` bytes unpacked."""
    data = bytearray(fmu.read_bytes())
    at = data.find(b"PK\x01\x02")
    while at >= 0:  # each central directory header: size at +24, name length at +28, name at +46
        length = int.from_bytes(data[at + 28 : at + 30], "little")
        if data[at + 46 : at + 46 + length] == name.encode():
            data[at + 24 : at + 28] = size.to_bytes(4, "little")
        at = data.find(b"PK\x01\x02", at + 4)
    fmu.write_bytes(bytes(data))
    return fmu


def _unpacked_folders(tmp: Path) -> list[Path]:
    return sorted(tmp.glob("bb-fmu-*"))


def test_an_fmu_that_unpacks_past_the_limit_is_refused_before_anything_is_unpacked(
    fmus: dict[str, Path], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from blockbridge.fmi import fmu_archive

    monkeypatch.setattr(fmu_archive, "MAX_UNPACKED_BYTES", 2**20)
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    bomb = _with_entries(fmus["pid2"], tmp_path / "bomb.fmu", {"resources/zeros.bin": bytes(2 * 2**20)})
    assert bomb.stat().st_size < fmus["pid2"].stat().st_size + 2**16  # 2 MiB unpacked, a few kB packed
    with pytest.raises(bb.ParameterError, match=r"bomb.fmu' unpacks to \d+ bytes \('resources/zeros.bin' "
                       r"alone 2097152\); at most 1048576 are unpacked \(blockbridge.fmi.fmu_archive"):
        bb.blocks.FMU(bomb, inputs=["phi"], outputs=["force"], step_size=1e-3)
    assert _unpacked_folders(tmp_path) == []


def test_an_fmu_claiming_a_gigabyte_is_refused_unread(fmus: dict[str, Path], tmp_path: Path) -> None:
    # What a 2 MB archive of 1 GiB of zeros says in its directory, at the default limits.
    bomb = _claiming(
        _with_entries(fmus["pid2"], tmp_path / "gigabyte.fmu", {"resources/zeros.bin": bytes(1024)}),
        "resources/zeros.bin",
        2**30,
    )
    claim = r"\('resources/zeros.bin' alone 1073741824\); at most 268435456 "
    with pytest.raises(bb.ParameterError, match=claim):
        bb.blocks.FMU(bomb, inputs=["phi"], outputs=["force"], step_size=1e-3)


def test_an_fmu_of_too_many_files_or_a_path_outside_is_refused(fmus: dict[str, Path], tmp_path: Path) -> None:
    files = {f"resources/{i}.txt": b"" for i in range(10_000)}
    many = _with_entries(fmus["pid2"], tmp_path / "many.fmu", files)
    with pytest.raises(bb.ParameterError, match=r"many.fmu' holds 100\d\d files; at most 10000 are unpacked"):
        bb.blocks.FMU(many, inputs=["phi"], outputs=["force"], step_size=1e-3)
    outside = _with_entries(fmus["pid2"], tmp_path / "outside.fmu", {"resources/../../evil.txt": b"x"})
    with pytest.raises(bb.ParameterError, match=r"outside.fmu' holds the path 'resources/../../evil.txt': "):
        bb.blocks.FMU(outside, inputs=["phi"], outputs=["force"], step_size=1e-3)
