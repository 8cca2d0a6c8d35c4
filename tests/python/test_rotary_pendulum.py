"""The rotary pendulum (QUBE-Servo 2) preset against the workbook's model.

The references are the workbook's nonlinear equations (furuta_reference.py,
integrated by scipy here, never by the plant) and its published linear model.
"""

from __future__ import annotations

import dataclasses
import math
import pydoc
import re

import control
import furuta_reference as ref
import numpy as np
import pytest
from furuta_reference import PUBLISHED_A21, PUBLISHED_A31, PUBLISHED_B, FurutaParams
from plant_protocol import linearize_by_steps

import blockbridge as bb
from blockbridge import _core, plants

STATE = ("theta", "alpha", "theta_dot", "alpha_dot")


# -- the references themselves -------------------------------------------------
def test_the_workbook_equations_linearize_to_the_published_model() -> None:
    a, b = ref.linearize(FurutaParams())
    np.testing.assert_allclose([a[2, 1], a[3, 1]], [PUBLISHED_A21, PUBLISHED_A31], rtol=2e-6)
    np.testing.assert_allclose(b, PUBLISHED_B, rtol=2e-6, atol=1e-12)


@pytest.mark.parametrize("rigid_body", [False, True])
def test_the_reference_equations_conserve_energy_without_losses(rigid_body: bool) -> None:
    """No damping and no motor (km = 0): Lagrange's equations keep T + V."""
    p = dataclasses.replace(FurutaParams(), Dr=0.0, Dp=0.0, km=0.0)
    t = np.linspace(0.0, 1.0, 201)
    y = ref.simulate(p, (0.0, math.pi - 0.5, 2.0, 0.0), t, rigid_body=rigid_body, axial=3e-8)
    e = [ref.energy(p, y[:, i], rigid_body=rigid_body, axial=3e-8) for i in range(len(t))]
    assert max(e) - min(e) < 1e-9 * (1.0 + abs(e[0]))


# -- the plant -----------------------------------------------------------------
def test_ports_names_and_the_shipped_urdf() -> None:
    plant = bb.RotaryPendulum()
    assert tuple(plant.state_names) == STATE
    assert tuple(plant.input_names) == ("voltage",)
    assert [name for name, _ in plant.outputs] == list(STATE)
    assert "voltage_applied" in plant.probes
    assert plant.urdf == plants.urdf_path("qube_servo2").read_text(), (
        "python/blockbridge/plants/qube_servo2.urdf is not the generator's output for the defaults"
    )


def test_help_shows_every_keyword_with_its_default_from_the_schema() -> None:
    schema = _core.rotary_pendulum_schema()
    assert [row["name"] for row in schema] == [*FurutaParams.__dataclass_fields__, "voltage_limit"]
    signature = (bb.RotaryPendulum.__init__.__doc__ or "").splitlines()[0]
    text = pydoc.render_doc(bb.RotaryPendulum, renderer=pydoc.plaintext)
    for row in schema:
        assert f"{row['name']}: float = {row['default']!r}" in signature, row["name"]
        assert re.search(rf"^[\s|]+{row['name']} = .*{re.escape(str(row['unit']))}", text, re.M), row["name"]
    # The test's own reference carries the values; the schema must too.
    assert {row["name"]: row["default"] for row in schema} == {
        **dataclasses.asdict(FurutaParams()),
        "voltage_limit": 10.0,
    }
    for key in (
        "dt",
        "substeps",
        "alpha_limit",
        "theta0",
        "alpha0",
        "theta_dot0",
        "alpha_dot0",
        "sensors",
        "seed",
    ):
        assert re.search(rf"\b{key}: \w", signature), key
    assert "'voltage_applied'" in text and "counterclockwise seen from above" in text


def test_parameters_are_checked_and_named() -> None:
    with pytest.raises(bb.ParameterError, match=r"Rm \(motor armature resistance, ohm\).*-1"):
        bb.RotaryPendulum(Rm=-1.0)
    with pytest.raises(bb.ParameterError, match=r"parameter 'Lq': is not a parameter \(known: Rm, km"):
        bb.RotaryPendulum(Lq=0.1)
    other = bb.RotaryPendulum(Lr=0.1, mp=0.03)
    assert other.params["Lr"] == 0.1 and other.params["mp"] == 0.03
    assert bb.RotaryPendulum().params["Rm"] == 8.4


def test_numerical_linearization_gives_the_workbook_numbers_within_one_percent() -> None:
    a, b = linearize_by_steps(lambda h: bb.RotaryPendulum(dt=h, substeps=1), [0.0] * 4, [0.0])
    np.testing.assert_allclose([a[2, 1], a[3, 1]], [PUBLISHED_A21, PUBLISHED_A31], rtol=0.01)
    np.testing.assert_allclose(b[:, 0], PUBLISHED_B, rtol=0.01, atol=1e-4)  # one step: B[0..1] ~ B[2..3] h
    # The rest of A too: the damping and the motor's back-emf (km^2/Rm) on the velocities.
    want, _ = ref.linearize(FurutaParams())
    np.testing.assert_allclose(a, want, rtol=0.01, atol=1e-3)


def _free_response(x0: tuple[float, float, float, float], seconds: float, substeps: int) -> np.ndarray:
    plant = bb.RotaryPendulum(substeps=substeps)
    plant.set_state(list(x0))
    rows = [plant.state()]
    for _ in range(round(seconds / plant.dt)):
        plant.step(0.0)
        rows.append(plant.state())
    return np.asarray(rows).T


# Hanging down and swinging (alpha 0.31 rad peak to peak), which turns the
# arm (theta 0.18 rad) through the coupling, for the whole second; the
# upright would fall over within 0.3 s, where a run stops.
SWING = (0.0, math.pi - 0.2, 0.0, 2.0)


def test_free_response_matches_the_workbook_equations_over_one_second() -> None:
    t = np.arange(0.0, 1.0 + 5e-4, 1e-3)
    got = _free_response(SWING, 1.0, substeps=bb.RotaryPendulum().substeps)
    want = ref.simulate(FurutaParams(), SWING, t)
    assert np.ptp(want[0]) > 0.15 and np.ptp(want[1]) > 0.3  # both joints really move
    err = np.abs(got[:2] - want[:2]).max()
    assert err < 2e-3, f"max |theta, alpha| error {err:.2e} rad"  # measured: 1.6e-4
    # The workbook leaves out the pendulum's own inertia about the vertical
    # as it leans (Jp sin^2(alpha) theta_dot^2 / 2 in T) and about its axis;
    # the rigid-body equations with them are what the plant integrates.
    full = ref.simulate(FurutaParams(), SWING, t, rigid_body=True, axial=1e-3 * FurutaParams().Jp)
    assert np.abs(got[:2] - full[:2]).max() < 5e-4  # measured: 1.7e-4
    assert np.abs(full[:2] - want[:2]).max() < 5e-4  # what it omits here: 1.7e-4 rad
    # A bigger swing shows it: from pi - 0.4 with theta_dot = 3 rad/s the
    # two sets of equations part by 9e-3 rad within the second.
    big = (0.0, math.pi - 0.4, 3.0, 0.0)
    apart = ref.simulate(FurutaParams(), big, t) - ref.simulate(FurutaParams(), big, t, rigid_body=True)
    assert 5e-3 < np.abs(apart[:2]).max() < 2e-2


def _lqr_gain() -> np.ndarray:
    """LQR on the workbook's linear model, Q = diag(5, 1, 1, 1), R = 1 (the workbook's weights)."""
    a, b = ref.linearize(FurutaParams())
    k, _, _ = control.lqr(a, b.reshape(4, 1), np.diag([5.0, 1.0, 1.0, 1.0]), 1.0)
    return np.asarray(k).ravel()


def _balance(
    controller: bb.Block | bb.NativeBlock,
    inputs: tuple[str, ...],
    plant: bb.RotaryPendulum,
    seconds: float = 3.0,
) -> bb.Result:
    sim = bb.Simulation(plant, dt=1e-3)
    sim.add(controller)
    for name in inputs:
        sim.connect(plant.output(name), controller.input(name))  # type: ignore[attr-defined]
    sim.connect(controller.output("voltage"), plant.input("voltage"))  # type: ignore[attr-defined]
    return sim.run(seconds, log=["alpha", "theta", f"{plant.name}.voltage_applied"])


def test_lqr_on_the_linear_model_balances_the_ode_plant_from_a_tenth_of_a_radian() -> None:
    k = _lqr_gain()
    lqr = bb.blocks.StateFeedback(k=k.tolist(), states=list(STATE), output="voltage")
    result = _balance(lqr, STATE, bb.RotaryPendulum(alpha0=0.1))
    t, alpha = result.t, result["alpha"]
    assert result.stop == "completed", result.reason
    assert np.abs(alpha[t >= 2.0]).max() < 0.01
    assert np.abs(result["plant.voltage_applied"]).max() <= 10.0


class EncoderPD(bb.Block):
    """PD on alpha and theta from the encoder angles alone, at 1 kHz.

    V = kp_a alpha + kd_a alpha' + kp_t theta + kd_t theta', the rates by
    backward differences through a first-order filter (wc rad/s).
    """

    def __init__(self, kp_a: float, kd_a: float, kp_t: float, kd_t: float, wc: float = 200.0) -> None:
        super().__init__(inputs={"theta": 1, "alpha": 1}, outputs={"voltage": 1}, sample_time=1e-3)
        self.gains = (kp_a, kd_a, kp_t, kd_t)
        self.wc = wc

    def initialize(self, ctx: bb.Context) -> None:
        self.prev: tuple[float, float] | None = None
        self.rates = [0.0, 0.0]
        self.blend = ctx.sample_period * self.wc / (1.0 + ctx.sample_period * self.wc)
        self.ts = ctx.sample_period

    def outputs(self, ctx: bb.Context, u: bb.Ports, y: bb.Ports) -> None:
        kp_a, kd_a, kp_t, kd_t = self.gains
        y.voltage = kp_a * u.alpha + kd_a * self.rates[1] + kp_t * u.theta + kd_t * self.rates[0]

    def update(self, ctx: bb.Context, u: bb.Ports) -> None:
        now = (u.theta, u.alpha)
        if self.prev is not None:
            for i in range(2):
                raw = (now[i] - self.prev[i]) / self.ts
                self.rates[i] += self.blend * (raw - self.rates[i])
        self.prev = now


def test_a_pd_at_one_kilohertz_balances_it_too() -> None:
    # Gains by hand, with the LQR's signs (V = -K x): alpha's push the arm
    # under the pendulum, theta's pull the arm back to zero. Measured:
    # |alpha| <= 1.5e-4 rad after 2 s, at most 3.5 V.
    pd = EncoderPD(kp_a=-35.0, kd_a=-3.0, kp_t=3.0, kd_t=2.0)
    result = _balance(pd, ("theta", "alpha"), bb.RotaryPendulum(alpha0=0.1))
    t, alpha = result.t, result["alpha"]
    assert result.stop == "completed", result.reason
    assert np.abs(alpha[t >= 2.0]).max() < 0.01
    assert np.abs(result["plant.voltage_applied"]).max() <= 10.0


def test_the_voltage_is_clamped_and_a_fall_stops_the_run() -> None:
    """A controller asking 50 V gets 10; with no feedback the pendulum falls past alpha_limit."""
    plant = bb.RotaryPendulum(alpha0=0.05)
    sim = bb.Simulation(plant, dt=1e-3)
    push = sim.add(bb.blocks.Constant([50.0]))
    sim.connect(push.output("y"), plant.input("voltage"))
    result = sim.run(2.0, log=["alpha", f"{plant.name}.voltage_applied"])
    assert np.all(result["plant.voltage_applied"] == 10.0)
    assert result.stop == "stop condition" and "alpha limit" in result.reason, result.reason
    assert abs(result["alpha"][-1]) > plant.alpha_limit * 0.99


def test_the_motor_turns_the_arm_at_its_steady_speed() -> None:
    """Hanging, at a constant voltage: km (V - km w) / Rm = Dr w, so w = km V / (km^2 + Dr Rm)
    whatever the inertias (2.92 rad/s per volt at the defaults)."""
    p = FurutaParams()
    plant = bb.RotaryPendulum()
    plant.set_state([0.0, math.pi, 0.0, 0.0])
    for _ in range(round(3.0 / plant.dt)):
        plant.step(1.5)
    theta_dot = plant.state()[2]
    assert theta_dot == pytest.approx(p.km * 1.5 / (p.km**2 + p.Dr * p.Rm), rel=1e-3)
    assert abs(plant.state()[1] - math.pi) < 1e-3  # still hanging


def test_an_impulse_at_the_tip_jumps_the_rates_by_the_inverse_mass_matrix() -> None:
    """Hanging at rest, a tap P along +y (the arm tip's way for theta > 0) at the pendulum's
    far end: generalized impulses (Lr P, Lp P) on (theta, alpha), rates M(pi)^-1 of them."""
    p = FurutaParams()
    tap = 1e-4  # N s
    kick = bb.impulse(0.05, tap, at="tip", direction=(0, 1, 0))
    plant = bb.RotaryPendulum(alpha0=math.pi, alpha_limit=math.inf, disturbances=[kick])
    sim = bb.Simulation(plant, dt=1e-3)
    zero = sim.add(bb.blocks.Constant([0.0]))
    sim.connect(zero.output("y"), plant.input("voltage"))
    result = sim.run(0.06, log=["theta_dot", "alpha_dot"])
    after = np.searchsorted(result.t, 0.051 - 1e-9)  # the first row after the step that holds the tap
    # At alpha = pi the coupling changes sign (cos(pi) = -1); the own-axis inertia adds to theta's.
    mass = np.array(
        [
            [p.mp * p.Lr**2 + p.Jr + 1e-3 * p.Jp, p.mp * p.Lp * p.Lr / 2.0],
            [p.mp * p.Lp * p.Lr / 2.0, p.Jp + p.mp * p.Lp**2 / 4.0],
        ]
    )
    want = np.linalg.solve(mass, [p.Lr * tap, p.Lp * tap])
    got = [result["theta_dot"][after], result["alpha_dot"][after]]
    assert abs(result["theta_dot"][after - 1]) < 1e-12 and abs(result["alpha_dot"][after - 1]) < 1e-12
    np.testing.assert_allclose(got, want, rtol=0.02)


def test_sensors_are_keyed_by_output_name() -> None:
    """The QUBE's encoders: 2048 counts per turn on alpha quantizes alpha's output, and only it."""
    quantum = 2 * math.pi / 2048
    plant = bb.RotaryPendulum(alpha0=0.1, sensors={"alpha": bb.Sensor(quantum=quantum)})
    lqr = bb.blocks.StateFeedback(k=_lqr_gain().tolist(), states=list(STATE), output="voltage")
    result = _balance(lqr, STATE, plant, seconds=0.5)
    counts = result["alpha"] / quantum
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-9)
    assert len(np.unique(np.round(result["theta"] / quantum, 6))) > 0.9 * len(result.t)  # theta stays exact
