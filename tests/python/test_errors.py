"""Errors: the original exception with a note, terminate on every block, the partial log."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

import blockbridge as bb
from recording import Recorder, calls


class CustomError(Exception):
    pass


@pytest.mark.parametrize("callback", ["initialize", "outputs", "update", "terminate"])
def test_exception_in_a_callback_keeps_its_type_and_names_where(callback: str) -> None:
    journal: list = []
    plant = bb.CartPole(phi0=0.05)
    sim = bb.Simulation(plant)
    sim.add(Recorder("watcher", journal, has_input=False))
    at = 0 if callback == "initialize" else (3 if callback != "terminate" else 5)
    ctrl = Recorder("ctrl", journal, fail_in=callback, fail_at=at, error=CustomError)
    sim.add(ctrl)
    sim.connect(plant.output("phi"), ctrl.input("u"))
    sim.connect(ctrl.output("y"), plant.input("force"))
    with pytest.raises(CustomError, match=f"planted failure in {callback}") as info:
        sim.run(0.005)
    err = info.value
    note = "\n".join(getattr(err, "__notes__", []))
    assert f"block 'ctrl', callback {callback}()" in note
    # terminate ran exactly once on every initialized block
    assert sum(1 for c in calls(journal, "watcher") if c.startswith("terminate")) == 1
    partial = err.partial_result
    expected_rows = {"initialize": 0, "outputs": 3, "update": 3, "terminate": 6}[callback]
    assert partial.steps == expected_rows and len(partial.t) == expected_rows
    assert partial.stop == "error" and partial.block == "ctrl"
    if expected_rows:
        assert partial["phi"][0] == pytest.approx(0.05)


def test_note_gives_the_simulation_time() -> None:
    plant = bb.CartPole(phi_limit=math.inf)  # the ramping force topples it before t = 0.25 s
    sim = bb.Simulation(plant)
    ctrl = sim.add(Recorder("ctrl", [], fail_in="outputs", fail_at=250))
    sim.connect(plant.output("phi"), ctrl.input("u"))
    sim.connect(ctrl.output("y"), plant.input("force"))
    with pytest.raises(ValueError) as info:
        sim.run(1.0)
    assert "at t = 0.25 s" in "\n".join(info.value.__notes__)
    assert info.value.partial_result.steps == 250


def test_non_finite_output_names_the_block_and_port() -> None:
    class Bad(bb.Block):
        def __init__(self) -> None:
            super().__init__(inputs={"phi": 1}, outputs={"force": 1})

        def outputs(self, ctx: bb.Context, u: dict, y: dict) -> None:
            y["force"][0] = math.nan if ctx.step == 4 else 1.0

    sim = bb.Simulation(bb.CartPole())
    sim.close_loop(Bad())
    expected = "block 'bad' wrote nan to output 'force' at t = 0.004"
    with pytest.raises(bb.NonFiniteSignalError, match=re.escape(expected)) as info:
        sim.run(1.0)
    assert info.value.block == "bad" and info.value.callback == "outputs"
    assert info.value.partial_result.steps == 4
    np.testing.assert_array_equal(info.value.partial_result["force"], [1.0] * 4)


def test_non_finite_force_from_a_native_block_is_rejected_by_the_plant() -> None:
    plant = bb.CartPole()
    sim = bb.Simulation(plant)
    ten = sim.add(bb.blocks.Constant([10.0]))
    huge = sim.add(bb.blocks.Gain(1e308))
    sim.connect(ten.output("y"), huge.input("u"))
    sim.connect(huge.output("y"), plant.input("force"))
    with pytest.raises(bb.NonFiniteSignalError, match="input 'force' is inf") as info:
        sim.run(1.0)
    assert info.value.block == "plant" and info.value.callback == "update"
    assert info.value.partial_result.steps == 0
    assert plant.state() == (0.0, 0.0, 0.0, 0.0)  # never fed to ODE


def test_bad_plant_parameters_say_which_and_why() -> None:
    for kwargs, needle in [
        ({"M": -1}, "'M (cart mass, kg)' = -1"),
        ({"m": 0}, "'m (pendulum mass, kg)'"),
        ({"l": 0}, "'l "),
        ({"I": -0.1}, "'I "),
        ({"dt": 0}, "'dt"),
        ({"sensors": {"theta": bb.Sensor(0.1)}}, "'theta' is not an output"),
    ]:
        with pytest.raises(bb.ParameterError, match=re.escape(needle)):
            bb.CartPole(**kwargs)
    with pytest.raises(bb.ParameterError, match="'kind'"):
        bb.Disturbance("wind", 1.0, 1.0)


def test_wrong_port_names_and_widths() -> None:
    plant = bb.CartPole()
    with pytest.raises(bb.DiagramError, match=r"has no output port named 'theta'.*'phi'"):
        plant.output("theta")

    class Wide(bb.Block):
        def __init__(self) -> None:
            super().__init__(inputs={"phi": 2}, outputs={"force": 1})

    sim = bb.Simulation(plant)
    wide = sim.add(Wide())
    with pytest.raises(bb.DiagramError, match=r"'plant.phi' has width 1 but 'wide.phi' expects 2"):
        sim.connect(plant.output("phi"), wide.input("phi"))
    with pytest.raises(bb.DiagramError, match="no input port named 'nope'"):
        wide.input("nope")
    with pytest.raises(bb.DiagramError, match="width 0"):
        bb.Block(inputs={"u": 0})
    with pytest.raises(bb.DiagramError, match="source must be an output"):
        sim.connect(wide.input("phi"), plant.input("force"))


def test_unconnected_input_is_named() -> None:
    sim = bb.Simulation(bb.CartPole())
    with pytest.raises(bb.DiagramError, match=r"'plant.force' is not connected"):
        sim.run(1.0)


def test_block_added_twice_or_to_two_simulations() -> None:
    block = Recorder("r", [], has_input=False)
    sim = bb.Simulation(dt=0.1)
    sim.add(block)
    with pytest.raises(bb.DiagramError, match="already in this simulation"):
        sim.add(block)
    other = bb.Simulation(dt=0.1)
    with pytest.raises(bb.DiagramError, match="belongs to another Simulation"):
        other.add(block)
    plant = bb.CartPole()
    first = bb.Simulation(plant)
    with pytest.raises(bb.DiagramError, match="'plant' already belongs to another Simulation"):
        bb.Simulation(plant)
    del first  # once the first simulation is gone the plant is free again
    assert bb.Simulation(plant).plant is plant


def test_connecting_ports_of_another_simulation() -> None:
    sim_a, sim_b = bb.Simulation(bb.CartPole(name="a")), bb.Simulation(bb.CartPole(name="b"))
    ctrl = sim_b.add(bb.blocks.PID(kp=1))
    with pytest.raises(bb.DiagramError, match="not in this simulation"):
        sim_a.connect(sim_a.plant.output("phi"), ctrl.input("phi"))


def test_missing_super_init_is_explained() -> None:
    class Forgot(bb.Block):
        def __init__(self) -> None:
            pass

    with pytest.raises(TypeError, match=r"super\(\).__init__"):
        bb.Simulation(dt=0.1).add(Forgot())


def test_bad_duration() -> None:
    sim = bb.Simulation(bb.CartPole())
    sim.close_loop(bb.blocks.PID(kp=1))
    with pytest.raises(bb.ParameterError, match="'duration'"):
        sim.run(-1.0)


# -- one family --------------------------------------------------------------------------------

FAMILY = {
    "ParameterError": ValueError,
    "ConfigError": ValueError,
    "DiagramError": ValueError,
    "CompileError": ValueError,
    "UrdfError": ValueError,
    "BlockError": RuntimeError,
    "NonFiniteSignalError": RuntimeError,
    "SimulationError": RuntimeError,
    "SimulationBusyError": RuntimeError,
    "ContextExpiredError": RuntimeError,
    "TransportError": RuntimeError,
    "DiagramRenderError": RuntimeError,
    "BlockReferenceError": ImportError,
}


@pytest.mark.parametrize(("name", "builtin"), FAMILY.items())
def test_every_blockbridge_error_is_a_bb_error_and_keeps_its_builtin(name: str, builtin: type) -> None:
    error = getattr(bb, name)
    assert issubclass(error, bb.Error) and issubclass(error, builtin)
    assert error.__module__ == "blockbridge" or error.__module__.startswith("blockbridge.")
    assert getattr(bb.errors, name) is error  # listed in the one module that registers them


def test_the_family_catches_errors_from_the_engine_the_config_and_the_transport() -> None:
    from blockbridge import config

    for raise_it in (
        lambda: bb.CartPole(M=-1.0),  # C++ ParameterError
        lambda: bb.Simulation(bb.CartPole()).connect(None, None),  # type: ignore[arg-type]
        lambda: config.parse({"run": {"dt": "fast"}}),
        lambda: bb.blocks.ShmController("a/b"),
    ):
        with pytest.raises(bb.Error):
            raise_it()


def test_a_transport_error_in_a_run_keeps_its_type_with_where_and_the_partial_log() -> None:
    # Before: it arrived as bb.BlockError, its own type lost.
    ctrl = bb.blocks.ShmController(f"bb_pytest_missing_{id(object())}", startup_timeout_ms=20)
    sim = bb.Simulation(bb.CartPole())
    sim.close_loop(ctrl)
    with pytest.raises(bb.TransportError, match="start it first") as info:
        sim.run(0.01)
    err = info.value
    assert type(err) is bb.TransportError and not isinstance(err, bb.BlockError)
    assert err.block == ctrl.name and err.callback in ("initialize", "outputs") and err.time == 0.0
    notes = getattr(err, "__notes__", [])
    assert any(f"raised in block '{ctrl.name}', callback {err.callback}(), at t = 0 s" in n for n in notes), (
        notes
    )
    assert err.partial_result.stop == "error"  # type: ignore[attr-defined]
