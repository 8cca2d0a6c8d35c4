"""What the plant never lets through, and the defaults every entry point shares.

A run that diverges or asks for an absurd force ends as a "diverged" stop
condition (log kept, terminate run); absurd parameters are errors that name
them; phi_limit and substeps have one default for bb.CartPole, the config
and cartpole_sim, and at that default the ODE plant is within 1e-3 rad of
the exact equations over the case study.
"""

from __future__ import annotations

import math
import subprocess
import warnings
from pathlib import Path

import numpy as np
import pytest
import tomllib

import blockbridge as bb
from blockbridge import case_study, config, design, models


def run_sim(exe: Path, *args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([str(exe), *args], capture_output=True, text=True, timeout=120)


def case_config(**tables: dict) -> config.CaseConfig:
    """The built-in case study with some tables overridden, as `blockbridge run FILE` reads it."""
    return config.parse(config.overlay(tomllib.loads(config.default_text()), tables))


# -- cartpole_sim: each of these used to abort the process (SIGABRT in ODE, exit 134, an empty CSV)
@pytest.mark.parametrize(
    ("args", "status", "message", "rows"),
    [
        # An absurd controller force: the run stops at once, the row of t = 0 kept.
        (("--kp", "1e200"), 1, "stopped: diverged: |force| = 1e+199 N exceeds", 1),
        # Negative damping (u = +10 x_dot) and no phi limit: the cart runs away past the bound.
        (
            ("--controller", "lqr", "--k", "0,-10,0,0", "--phi-limit", "inf"),
            1,
            "stopped: diverged: |x_dot| = ",
            1214,
        ),
        # Impulses and parameters the physics cannot represent are bad arguments.
        (("--impulse", "1:1e300"), 2, "parameter 'disturbances[0].value' = 1e+300 is invalid", 0),
        (("--M", "1e308"), 2, "parameter 'M (cart mass, kg)' = 1e+308 is invalid", 0),
    ],
)
def test_cartpole_sim_ends_absurd_runs_cleanly(
    cartpole_sim: Path, tmp_path: Path, args: tuple[str, ...], status: int, message: str, rows: int
) -> None:
    csv = tmp_path / "log.csv"
    proc = run_sim(cartpole_sim, *args, "--csv", str(csv))
    assert proc.returncode == status, (proc.returncode, proc.stdout, proc.stderr)
    assert message in proc.stdout + proc.stderr, proc.stdout + proc.stderr
    assert "ODE INTERNAL ERROR" not in proc.stderr
    if rows:
        lines = csv.read_text().splitlines()
        assert lines[0] == "t,x,x_dot,phi,phi_dot,force"
        data = np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2)
        assert data.shape == (rows, 6) and np.isfinite(data[:, :5]).all()


# -- Python: the LQR that loses the pendulum used to end "completed" with |x| = 1.1e137 m
def losing_lqr(**plant: float) -> bb.Result:
    sim = bb.Simulation(bb.CartPole(phi0=0.1, disturbances=[bb.impulse(2.0, 0.3)], **plant))
    sim.close_loop(design.lqr().block())
    return sim.run(8.0)


def test_a_lost_pendulum_stops_at_the_default_phi_limit() -> None:
    r = losing_lqr()
    assert r.stop == "stop condition" and r.block == "plant"
    assert r.reason.startswith("phi limit: |phi| = ") and "> 1.5708 rad" in r.reason, r.reason
    assert abs(r["phi"][-1]) > math.pi / 2 >= abs(r["phi"][-2])


def test_without_limits_a_diverging_run_stops_as_diverged() -> None:
    r = losing_lqr(phi_limit=math.inf, track_limit=math.inf)
    assert r.stop == "stop condition" and r.block == "plant"
    assert r.reason.startswith("diverged: ") and f"at t = {r.t[-1]:.6g} s" in r.reason, r.reason
    for name in ("x", "x_dot", "phi", "phi_dot"):
        assert np.isfinite(r[name]).all() and np.abs(r[name]).max() <= 1e6 * 1.01, name


def test_a_python_block_asking_for_an_absurd_force_stops_the_run() -> None:
    class Absurd(bb.Block):
        def __init__(self) -> None:
            super().__init__(inputs={"phi": 1}, outputs={"force": 1})
            self.terminated = 0

        def outputs(self, ctx: bb.Context, u: dict, y: dict) -> None:
            y["force"][0] = 1e200 if ctx.step >= 5 else 0.0

        def terminate(self, ctx: bb.Context) -> None:
            self.terminated += 1

    plant = bb.CartPole(phi0=0.1)
    sim = bb.Simulation(plant)
    block = Absurd()
    sim.close_loop(block)
    r = sim.run(1.0)
    assert r.stop == "stop condition"
    assert r.reason.startswith("diverged: |force| = 1e+200 N exceeds ") and "at t = 0.005 s" in r.reason
    assert r.steps == 6 and r["force"][-1] == 1e200 and block.terminated == 1
    assert np.isfinite(plant.state()).all()


def test_a_udp_peer_replying_an_absurd_force_stops_the_run() -> None:
    from test_transport import HostilePeer  # a framed peer in a thread, answering `force`

    peer = HostilePeer(lambda seq, k: [], force=1e300)
    try:
        sim = bb.Simulation(bb.CartPole(phi0=0.01))
        sim.close_loop(bb.blocks.UdpController(peer.at))
        r = sim.run(0.1)
    finally:
        peer.close()
    assert r.stop == "stop condition" and r.steps == 1
    assert r.reason.startswith("diverged: |force| = 1e+300 N exceeds "), r.reason


# -- the config: kp = 1e300 and M = 1e308 used to abort `blockbridge run`
def test_config_with_an_absurd_gain_stops_as_diverged() -> None:
    # Without the rig's force limit (which would clamp it), the absurd force reaches the plant.
    absurd = {"type": "pid", "kp": 1e300, "ki": 0.0, "kd": 0.0}
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the summary of an absurd force must not overflow (RMS inf)
        run = case_study.run(case_config(controller=absurd, plant={"force_limit": math.inf}))
    assert math.isfinite(run.summary["rms_force_n"]) and run.summary["rms_force_n"] > 1e100
    assert run.result.stop == "stop condition"
    assert run.result.reason.startswith("diverged: |force| = "), run.result.reason


def test_config_with_an_absurd_mass_is_a_parameter_error() -> None:
    with pytest.raises(bb.ParameterError, match=r"M = 1e\+308: expected a value in \[1e-06, 1e\+06\] kg"):
        case_study.build(case_config(plant={"M": 1e308}))


# -- one phi_limit default: bb.CartPole, the config and cartpole_sim stop a falling pendulum alike
def test_every_entry_point_has_the_same_phi_limit(cartpole_sim: Path, tmp_path: Path) -> None:
    sim = bb.Simulation(bb.CartPole(phi0=0.1))
    zero = sim.add(bb.blocks.Constant([0.0]))
    sim.connect(zero.output("y"), sim.plant.input("force"))
    python = sim.run(10.0)

    zero_pid = {"type": "pid", "kp": 0.0, "ki": 0.0, "kd": 0.0}
    from_config = case_study.run(case_config(controller=zero_pid, actuator={"lpf_hz": 0.0})).result

    csv = tmp_path / "log.csv"
    proc = run_sim(cartpole_sim, "--controller", "none", "--csv", str(csv))
    assert proc.returncode == 1, proc.stderr
    executable = np.loadtxt(csv, delimiter=",", skiprows=1, ndmin=2)

    for r in (python, from_config):
        assert r.stop == "stop condition" and "> 1.5708 rad" in r.reason, r.reason
    assert "> 1.5708 rad" in proc.stdout
    assert len(python.t) == len(from_config.t) == executable.shape[0]
    np.testing.assert_allclose(executable[:, 3], python["phi"], rtol=0, atol=1e-12)
    assert abs(python["phi"][-1]) > math.pi / 2 >= abs(python["phi"][-2])


# -- the default substeps: integration error under 1e-3 rad over the case study
def test_at_the_default_substeps_the_ode_plant_follows_the_exact_equations() -> None:
    """The case study's closed loop (the rig's cascade, the 20 Hz low-pass, the tip taps) on the
    ODE plant at the defaults, against the nonlinear model by RK4 at 1 ms / 64."""
    case = config.load()
    params = models.CartPoleParams()
    factory, _ = case_study.controller_factory(case, params)  # designed once
    kicks = [bb.impulse(d.time, d.value, at=d.at) for d in case.disturbances]
    limits = {k: case.plant[k] for k in ("force_limit", "track_limit", "phi0")}
    run = dict(duration=case.duration, dt=case.dt, lpf_hz=case.lpf_hz, **limits)
    ode = bb.compare(factory, params, kicks, plants=("ode",), **run)["ode"]
    exact = bb.compare(factory, params, kicks, plants=("nonlinear",), substeps=64, **run)
    reference = exact["nonlinear"]
    assert ode.completed and reference.completed
    assert np.abs(reference["phi"]).max() > 0.2  # the taps really swing it
    error = np.abs(ode["phi"] - reference["phi"]).max()
    assert error < 1e-3 / 2, error  # with a margin
    # ... and one sub-step, the old default, is past the bound: the check can fail.
    coarse = bb.compare(factory, params, kicks, plants=("ode",), substeps=1, **run)
    assert np.abs(coarse["ode"]["phi"] - reference["phi"]).max() > 1e-3
