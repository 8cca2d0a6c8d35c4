"""blockbridge.design against independent references: the Control Tutorials' (CTMS) numbers,
closed loops assembled here with numpy/scipy (matrix exponentials, not python-control), and
the returned blocks running on the ODE plant."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pytest
import scipy.linalg

import blockbridge as bb
from blockbridge import design, models

CTMS_K = np.array([-70.7107, -37.8345, 105.5298, 20.9238])
CTMS_NBAR = -70.7107
DT = 1e-3
PARAMS = models.CartPoleParams()


# -- independent references --------------------------------------------------------------------


def plant_matrices(params: models.CartPoleParams = PARAMS) -> tuple[np.ndarray, np.ndarray]:
    """A, B of the 4-state model, written out from the equations (docs/model.md, CTMS)."""
    p = params
    q = p.I * (p.M + p.m) + p.M * p.m * p.l**2
    j = p.I + p.m * p.l**2
    a = np.array(
        [
            [0, 1, 0, 0],
            [0, -j * p.b / q, p.m**2 * p.g * p.l**2 / q, 0],
            [0, 0, 0, 1],
            [0, -p.m * p.l * p.b / q, p.m * p.g * p.l * (p.M + p.m) / q, 0],
        ]
    )
    return a, np.array([[0.0], [j / q], [0.0], [p.m * p.l / q]])


def zoh(a: np.ndarray, b: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact ZOH discretization by one matrix exponential (Van Loan)."""
    n, m = b.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n], block[:n, n:] = a, b
    e = scipy.linalg.expm(block * dt)
    return e[:n, :n], e[:n, n:]


def pid_closed_loop(kp: float, ki: float, kd: float, n: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The CTMS loop on the full 4-state plant with C(s) = kp + ki/s + kd n s/(s+n), e = -phi.

    States (x, x_dot, phi, phi_dot, z, w): z' = e (integral), w' = -n w + e (filter), so
    u = kp e + ki z + kd n (e - n w). Returns A_cl, the force row F (u = F s) and the
    disturbance input (the plant's B).
    """
    a, b = plant_matrices()
    e_row = np.array([0.0, 0.0, -1.0, 0.0, 0.0, 0.0])
    force = (kp + kd * n) * e_row + np.array([0, 0, 0, 0, ki, -kd * n * n])
    a_cl = np.zeros((6, 6))
    a_cl[:4, :4] = a
    a_cl[:4] += b @ force[None, :]
    a_cl[4] = e_row
    a_cl[5] = e_row + np.array([0, 0, 0, 0, 0, -n])
    return a_cl, force, np.vstack([b, [[0.0], [0.0]]])


def pid_impulse(
    kp: float, ki: float, kd: float, n: float = 100.0, horizon: float = 10.0, impulse: float = 1.0
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """t, phi, force after `impulse` N*s on the cart at t = 0 (state jumps by B*impulse)."""
    a_cl, force, b = pid_closed_loop(kp, ki, kd, n)
    step = scipy.linalg.expm(a_cl * DT)
    steps = round(horizon / DT) + 1
    states = np.empty((steps, 6))
    states[0] = b[:, 0] * impulse
    for k in range(1, steps):
        states[k] = step @ states[k - 1]
    return np.arange(steps) * DT, states[:, 2], states @ force


def pid_loop_poles(kp: float, ki: float, kd: float, n: float = 100.0) -> np.ndarray:
    """The closed loop's poles less its two modes at s = 0 (the cart position, and the
    integrator that P_pend's zero at the origin hides), which neither phi nor u sees."""
    full = sorted(np.linalg.eigvals(pid_closed_loop(kp, ki, kd, n)[0]), key=abs)
    assert np.all(np.abs(full[:2]) < 1e-9)
    return np.array(full[2:])


def pid_loop_poles_lpf(scale: float, kp: float, ki: float, kd: float, n: float, tau: float) -> np.ndarray:
    """Poles of the CTMS loop with the loop gain scaled and a low-pass 1/(tau s + 1) before the plant,
    less the two modes at the origin."""
    a, force, b = pid_closed_loop(scale * kp, scale * ki, scale * kd, n)
    size = a.shape[0] + 1
    a_f = np.zeros((size, size))
    a_f[:-1, :-1] = a - b @ force[None, :]  # the plant now gets the filter's output f, not u
    a_f[:4, -1] = b[:4, 0]
    a_f[-1, :-1] = force / tau
    a_f[-1, -1] = -1.0 / tau
    full = sorted(np.linalg.eigvals(a_f), key=abs)
    return np.array(full[2:])


def settling(t: np.ndarray, phi: np.ndarray, band: float = design.DEFAULT_SETTLE_BAND) -> float:
    outside = np.flatnonzero(np.abs(phi) > band)
    return float(t[outside[-1]]) if outside.size else 0.0


def loop_at(w: float, kp: float, ki: float, kd: float, n: float) -> complex:
    """L(jw) = P_pend(jw) C(jw) from the 4-state model: C_phi (jwI - A)^-1 B."""
    a, b = plant_matrices()
    s = 1j * w
    p = np.linalg.solve(s * np.eye(4) - a, b)[2, 0]
    return complex(p * (kp + ki / s + kd * n * s / (s + n)))


class ReferenceStateSpace(bb.Block):
    """A Python discrete state-space block with the Python signature of bb.blocks.StateSpace:
    x[k+1] = A x + B u, y = C x + D u, u ordered as `inputs`, each port scalar."""

    def __init__(
        self,
        A: Any,
        B: Any,
        C: Any,
        D: Any,
        inputs: Sequence[str],
        outputs: Sequence[str],
        x0: Sequence[float] | None = None,
        sample_time: float | None = None,
        name: str = "state_space",
    ) -> None:
        self.a, self.b, self.c, self.d = (np.array(m, dtype=float) for m in (A, B, C, D))
        self.in_names, self.out_names = list(inputs), list(outputs)
        self.x0 = np.zeros(self.a.shape[0]) if x0 is None else np.array(x0, dtype=float)
        super().__init__(
            inputs=dict.fromkeys(inputs, 1),
            outputs=dict.fromkeys(outputs, 1),
            sample_time=sample_time,
            direct_feedthrough=bool(np.any(self.d)),
            name=name,
        )

    def initialize(self, ctx: bb.Context) -> None:
        self.x = self.x0.copy()

    def _u(self, u: dict) -> np.ndarray:
        return np.array([u[name].item() for name in self.in_names])

    def outputs(self, ctx: bb.Context, u: dict, y: dict) -> None:
        out = self.c @ self.x + (self.d @ self._u(u) if np.any(self.d) else 0.0)
        for name, value in zip(self.out_names, out, strict=True):
            y[name][0] = value

    def update(self, ctx: bb.Context, u: dict) -> None:
        self.x = self.a @ self.x + self.b @ self._u(u)


STATE_SPACE_FACTORIES: list[Any] = [
    pytest.param(ReferenceStateSpace, id="python-reference"),
    pytest.param(bb.blocks.StateSpace, id="cpp"),
]


# -- PID ----------------------------------------------------------------------------------------


def test_ctms_gains_with_an_ideal_derivative_give_the_tutorials_response() -> None:
    # CTMS uses pid(100, 1, 20), an unfiltered derivative: n = 1e4 rad/s is that, for this loop.
    d = design.pid_metrics(None, 100.0, 1.0, 20.0, n=1e4)
    assert d.stable
    assert d.peak_phi == pytest.approx(0.044, rel=0.03)  # the tutorial's figure
    assert d.settling_time < 1.5  # "settles well under" their 5 s goal


def test_ctms_gains_with_the_blocks_filter_match_an_independent_simulation() -> None:
    d = design.pid_metrics(None, 100.0, 1.0, 20.0)  # n = 100, bb.blocks.PID's default
    t, phi, force = pid_impulse(100.0, 1.0, 20.0)
    assert d.peak_phi == pytest.approx(np.abs(phi).max(), rel=1e-6)
    assert d.peak_force == pytest.approx(np.abs(force).max(), rel=1e-6)
    assert d.settling_time == pytest.approx(settling(t, phi), abs=1.5 * DT)
    # the derivative filter costs the tutorial's gains their 0.05 rad goal: 0.0595 rad
    assert d.peak_phi == pytest.approx(0.0595, abs=5e-4) and d.peak_phi > 0.05
    assert d.block().name == "pid"


def test_closed_loop_poles_are_the_loops_own_less_the_two_modes_at_the_origin() -> None:
    d = design.pid_metrics(None, 100.0, 1.0, 20.0)
    expected = pid_loop_poles(100.0, 1.0, 20.0)
    np.testing.assert_allclose(np.sort_complex(d.closed_loop_poles), np.sort_complex(expected), rtol=1e-6)


def test_margins_are_those_of_the_loop_evaluated_independently() -> None:
    kp, ki, kd, n = 100.0, 1.0, 20.0, 100.0
    d = design.pid_metrics(None, kp, ki, kd, n=n)
    m = d.margins
    at_crossover = loop_at(m.phase_rad_s, kp, ki, kd, n)
    assert abs(at_crossover) == pytest.approx(1.0, rel=1e-6)
    assert np.degrees(np.angle(at_crossover)) + 180.0 == pytest.approx(m.phase_deg, abs=1e-6)
    # the binding crossing is at DC: L(0) = -ki/(b g), a lower gain margin b g/ki = 0.98
    assert m.lower_rad_s == 0.0
    assert m.lower == pytest.approx(PARAMS.b * PARAMS.g / ki, rel=1e-6)
    assert m.lower_db == pytest.approx(20 * math.log10(PARAMS.b * PARAMS.g / ki), rel=1e-6)


def test_both_gain_margins_are_reported_where_the_loop_gain_may_fall_and_rise() -> None:
    # With the 20 Hz actuator low-pass the loop also has an upper limit: the case study's loop.
    kp, ki, kd, n, tau = 100.0, 20.0, 20.0, 100.0, 1 / (2 * math.pi * 20.0)
    m = design.pid_metrics(None, kp, ki, kd, n=n, lpf_hz=20.0).margins
    assert 0.0 < m.lower < 1.0 < m.upper < math.inf
    for factor, w in ((m.lower, m.lower_rad_s), (m.upper, m.upper_rad_s)):
        at = loop_at(w, kp, ki, kd, n) / (1j * w * tau + 1)  # L(jw) with the low-pass
        assert at.real == pytest.approx(-1.0 / factor, rel=1e-5)  # -180 deg, |L| = 1/factor
        assert abs(at.imag) < 1e-5 * abs(at.real)
        # the definition itself: the loop goes unstable just beyond each margin, not just inside
        assert np.max(pid_loop_poles_lpf(factor * 1.01 ** np.sign(factor - 1), kp, ki, kd, n, tau).real) > 0
        assert np.max(pid_loop_poles_lpf(factor / 1.01 ** np.sign(factor - 1), kp, ki, kd, n, tau).real) < 0
    text = m.describe()
    assert (
        f"down x{m.lower:.3g} ({m.lower_db:+.1f} dB)" in text
        and f"up x{m.upper:.3g} ({m.upper_db:+.1f} dB)" in text
    )
    assert "phase margin" in text and "rad/s" in text


def test_one_settling_band_everywhere() -> None:
    from blockbridge import config, settling

    assert design.DEFAULT_SETTLE_BAND == settling.SETTLE_BAND_RAD == config.load().settle_band
    assert design.tune_pid.__kwdefaults__["settle_band"] == settling.SETTLE_BAND_RAD


def test_an_integral_gain_below_b_g_leaves_the_loop_unstable() -> None:
    d = design.pid_metrics(None, 100.0, 0.5, 20.0)  # ki < b g = 0.98
    assert not d.stable and d.settling_time == math.inf
    assert np.max(pid_loop_poles(100.0, 0.5, 20.0).real) > 0


def test_response_scales_with_the_impulse() -> None:
    one = design.pid_metrics(None, 100.0, 1.0, 20.0)
    two = design.pid_metrics(None, 100.0, 1.0, 20.0, impulse=2.0)
    assert two.peak_phi == pytest.approx(2 * one.peak_phi)
    assert two.peak_force == pytest.approx(2 * one.peak_force)
    assert two.settling_time > one.settling_time  # the band is absolute


@pytest.fixture(scope="module")
def tuned() -> design.PidDesign:
    return design.tune_pid(peak_phi=0.05, settling_time=2.0)


def test_tuned_gains_meet_the_goals_in_an_independent_simulation(tuned: design.PidDesign) -> None:
    t, phi, _ = pid_impulse(tuned.kp, tuned.ki, tuned.kd, tuned.n)
    assert tuned.stable
    assert np.abs(phi).max() <= 0.05
    assert settling(t, phi) <= 2.0
    assert tuned.peak_phi == pytest.approx(np.abs(phi).max(), rel=1e-6)


def test_tuned_gains_have_the_default_margins(tuned: design.PidDesign) -> None:
    for scale in (0.5, 0.6, 0.75, 1.0, 1.3, 1.6, 2.0):  # +-6 dB of loop gain
        gains = scale * np.array([tuned.kp, tuned.ki, tuned.kd])
        assert np.max(pid_loop_poles(*gains, tuned.n).real) < 0, scale
    at_crossover = loop_at(tuned.margins.phase_rad_s, tuned.kp, tuned.ki, tuned.kd, tuned.n)
    assert abs(at_crossover) == pytest.approx(1.0, rel=1e-6)
    assert np.degrees(np.angle(at_crossover)) + 180.0 >= 30.0


def test_tuned_block_meets_the_goals_on_the_ode_plant(tuned: design.PidDesign) -> None:
    plant = bb.CartPole(disturbances=[bb.impulse(0.0, 1.0, at="cart")])
    sim = bb.Simulation(plant)
    sim.close_loop(tuned.block())
    result = sim.run(10.0)
    assert result.completed
    # the discrete PID and the impulse held over one 1 ms step add about 5 % to the
    # continuous design's peak (the ZOH-discretized linear plant gives the same 0.0483)
    assert np.abs(result["phi"]).max() == pytest.approx(tuned.peak_phi, rel=0.06)
    assert np.abs(result["phi"]).max() <= 0.05
    assert settling(result.t, result["phi"]) == pytest.approx(tuned.settling_time, abs=0.02)


@pytest.mark.parametrize("factory", STATE_SPACE_FACTORIES)
def test_tuned_block_on_the_linear_model_block(tuned: design.PidDesign, factory: Callable[..., Any]) -> None:
    a, b = plant_matrices()
    ad, bd = zoh(a, b, DT)
    # the impulse response is the free response from x(0+) = B * 1 N*s
    model = factory(
        ad,
        bd,
        np.eye(4),
        np.zeros((4, 1)),
        inputs=["force"],
        outputs=list(models.STATE_NAMES),
        x0=list(b[:, 0]),
        sample_time=DT,
        name="linear_plant",
    )
    sim = bb.Simulation(dt=DT)
    sim.add(model)
    pid = sim.add(tuned.block())
    sim.connect(model.output("phi"), pid.input("phi"))
    sim.connect(pid.output("force"), model.input("force"))
    result = sim.run(10.0, log=[model.output("phi")])
    phi = result["linear_plant.phi"]
    # The block is the discrete PID at 1 ms (backward-Euler filter, n dt = 0.1) on the exact ZOH
    # model: about 5 % above the continuous design's peak, still inside the goal.
    assert np.abs(phi).max() == pytest.approx(tuned.peak_phi, rel=0.07)
    assert np.abs(phi).max() <= 0.05
    assert settling(result.t, phi) == pytest.approx(tuned.settling_time, abs=0.1)


def test_tighter_goals_give_gains_that_meet_them(tuned: design.PidDesign) -> None:
    d = design.tune_pid(peak_phi=0.04, settling_time=1.0)
    t, phi, _ = pid_impulse(d.kp, d.ki, d.kd, d.n)
    assert np.abs(phi).max() <= 0.04 and settling(t, phi) <= 1.0
    assert d.peak_force > tuned.peak_force  # a smaller swing costs more force


def test_unreachable_goals_name_the_goal() -> None:
    with pytest.raises(ValueError, match=r"could not meet peak_phi <= 0\.0001"):
        design.tune_pid(peak_phi=1e-4, settling_time=5.0)


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: design.pid_metrics(None, 100.0, 1.0, 20.0, n=0.0), "n"),
        (lambda: design.pid_metrics(None, math.nan, 1.0, 20.0), "kp"),
        (lambda: design.pid_metrics(None, 100.0, 1.0, 20.0, settle_band=-1.0), "settle_band"),
        (lambda: design.tune_pid(peak_phi=0.0), "peak_phi"),
        (lambda: design.tune_pid(settling_time=-1.0), "settling_time"),
        (lambda: design.tune_pid(gain_margin_db=-3.0), "gain_margin_db"),
        (lambda: design.tune_pid(phase_margin_deg=90.0), "phase_margin_deg"),
    ],
)
def test_bad_pid_arguments_are_named(call: Callable[[], Any], name: str) -> None:
    with pytest.raises(bb.ParameterError, match=rf"\b{name} = "):
        call()


def test_params_from_a_plant_are_used() -> None:
    heavy = design.pid_metrics(bb.CartPole(M=2.0), 100.0, 1.0, 20.0)
    assert heavy.peak_phi != pytest.approx(design.pid_metrics(None, 100.0, 1.0, 20.0).peak_phi, rel=1e-3)


# -- LQR ----------------------------------------------------------------------------------------


def test_lqr_gives_the_tutorials_gain_and_nbar() -> None:
    d = design.lqr()
    np.testing.assert_allclose(d.K, CTMS_K, atol=1e-3)
    assert d.nbar == pytest.approx(CTMS_NBAR, abs=1e-3)
    assert not d.discrete and d.dt is None


def test_lqr_solves_the_riccati_equation_and_places_the_poles() -> None:
    d = design.lqr()
    a, b = plant_matrices()
    q, r = np.diag([5000.0, 0.0, 100.0, 0.0]), 1.0
    residual = a.T @ d.S + d.S @ a - d.S @ b @ b.T @ d.S / r + q
    assert np.abs(residual).max() < 1e-6 * np.abs(q).max()
    np.testing.assert_allclose(d.K, (b.T @ d.S / r).ravel(), rtol=1e-9)
    np.testing.assert_allclose(
        np.sort_complex(d.closed_loop_poles),
        np.sort_complex(np.linalg.eigvals(a - b @ d.K[None, :])),
        rtol=1e-9,
    )


def test_lqr_block_tracks_a_cart_reference_on_the_ode_plant() -> None:
    d = design.lqr()
    sim = bb.Simulation(bb.CartPole(phi0=0.05))
    sim.close_loop(d.block(reference=0.2))
    result = sim.run(8.0)
    assert result["x"][-1] == pytest.approx(0.2, abs=1e-3)  # nbar makes x -> r
    assert abs(result["phi"][-1]) < 1e-3


def test_dlqr_converges_to_the_continuous_gain_as_dt_shrinks() -> None:
    k = design.lqr().K
    err_1ms = np.abs(design.dlqr(dt=1e-3).K - k) / np.abs(k)
    err_01ms = np.abs(design.dlqr(dt=1e-4).K - k) / np.abs(k)
    assert err_1ms.max() < 0.015  # the weights are per sample: K_d = K + O(dt)
    assert err_01ms.max() < 0.0015 and err_01ms.max() < err_1ms.max() / 5


def test_dlqr_is_stable_and_its_nbar_tracks_in_the_discrete_loop() -> None:
    d = design.dlqr(dt=0.01)
    ad, bd = zoh(*plant_matrices(), 0.01)
    a_cl = ad - bd @ d.K[None, :]
    np.testing.assert_allclose(
        np.sort_complex(d.closed_loop_poles), np.sort_complex(np.linalg.eigvals(a_cl)), rtol=1e-9, atol=1e-12
    )
    assert np.all(np.abs(d.closed_loop_poles) < 1.0)
    x = np.zeros(4)
    for _ in range(2000):  # 20 s
        x = a_cl @ x + bd[:, 0] * d.nbar * 0.3
    assert x[0] == pytest.approx(0.3, abs=1e-6)


def test_dlqr_block_runs_at_its_sample_time_and_balances_the_ode_plant() -> None:
    d = design.dlqr(dt=0.01)
    sim = bb.Simulation(bb.CartPole(phi0=0.1))
    sim.close_loop(d.block())
    result = sim.run(6.0)
    assert np.all(result["force"][1:10] == result["force"][0])  # held between samples
    assert abs(result["phi"][-1]) < 1e-3 and abs(result["x"][-1]) < 1e-2


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"Q": np.eye(3)}, "Q"),
        ({"Q": [[1, 2, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]}, "Q"),  # not symmetric
        ({"Q": np.diag([1.0, -1.0, 1.0, 1.0])}, "Q"),  # not semidefinite
        ({"R": 0.0}, "R"),
        ({"R": -1.0}, "R"),
        ({"R": [1.0, 2.0]}, "R"),
    ],
)
def test_bad_lqr_weights_are_named(kwargs: dict[str, Any], name: str) -> None:
    for fn in (design.lqr, design.dlqr):
        with pytest.raises(bb.ParameterError, match=rf"\b{name}\b"):
            fn(**kwargs)


def test_dlqr_rejects_a_bad_dt() -> None:
    for dt in (0.0, -1e-3, math.inf):
        with pytest.raises(bb.ParameterError, match=r"\bdt = "):
            design.dlqr(dt=dt)


def test_diagonal_weights_may_be_given_as_a_vector() -> None:
    np.testing.assert_allclose(design.lqr(Q=[5000, 0, 100, 0]).K, CTMS_K, atol=1e-3)


# -- observer -----------------------------------------------------------------------------------


def test_default_observer_poles_are_real_distinct_and_4_to_6_times_the_lqrs() -> None:
    obs = design.observer()
    lqr_rates = -design.lqr().closed_loop_poles.real
    rates = -obs.poles.real
    assert np.all(np.abs(obs.poles.imag) < 1e-9) and len(np.unique(np.round(rates, 6))) == 4
    assert rates.min() >= 4 * lqr_rates.min() - 1e-9 and rates.max() <= 6 * lqr_rates.max() + 1e-9
    a, _ = plant_matrices()
    c = np.array([[1.0, 0, 0, 0], [0, 0, 1.0, 0]])
    np.testing.assert_allclose(
        np.sort(np.linalg.eigvals(a - obs.L @ c).real), np.sort(obs.poles.real), rtol=1e-8
    )
    # the discrete gain puts the error's poles at exp(p dt)
    np.testing.assert_allclose(
        np.sort(obs.discrete_poles.real), np.sort(np.exp(obs.poles.real * DT)), rtol=1e-9
    )


def observe_in_numpy(obs: design.ObserverDesign, seconds: float) -> tuple[np.ndarray, np.ndarray]:
    """The discretized plant under LQR on the estimate, and the observer as its block matrices."""
    ad, bd = zoh(*plant_matrices(), obs.dt)
    k = design.lqr().K
    x, xhat = np.array([0.0, 0.0, 0.1, 0.0]), np.zeros(4)  # the estimate starts wrong
    errors, states = [], []
    for _ in range(round(seconds / obs.dt)):
        u = -k @ xhat
        y = obs.C @ xhat  # = xhat: C = I, D = 0
        errors.append(np.linalg.norm(y - x))
        states.append(x)
        xhat = obs.A @ xhat + obs.B @ np.array([u, x[0], x[2]])
        x = ad @ x + bd[:, 0] * u
    return np.array(errors), np.array(states)


KALMAN = (np.diag([1.0, 100.0, 1.0, 100.0]), np.diag([1e-4, 1e-4]))  # poles about -10 and -100 rad/s


@pytest.mark.parametrize("kwargs", [{}, {"kalman": KALMAN}], ids=["place", "kalman"])
def test_observer_estimate_converges_to_the_linear_plants_state(kwargs: dict[str, Any]) -> None:
    obs = design.observer(**kwargs)
    errors, states = observe_in_numpy(obs, 2.0)
    assert errors[-1] < 1e-3 * errors[0]
    assert np.abs(states[-1]).max() < 1e-2  # and LQR on the estimate balanced it


def test_kalman_observer_discretizes_its_continuous_counterpart() -> None:
    obs = design.observer(kalman=KALMAN)
    assert obs.method == "kalman"
    continuous = np.sort_complex(obs.poles)
    sampled = np.sort_complex(np.log(obs.discrete_poles) / DT)
    np.testing.assert_allclose(sampled, continuous, rtol=0.01)
    assert np.all(continuous.real < 0)


def test_observer_block_matrices_have_the_state_space_layout() -> None:
    obs = design.observer(name="est", outputs=["a", "b", "c", "d"])
    ad, bd = zoh(*plant_matrices(), DT)
    c = np.array([[1.0, 0, 0, 0], [0, 0, 1.0, 0]])
    np.testing.assert_allclose(obs.A, ad - obs.Ld @ c, atol=1e-12)
    np.testing.assert_allclose(obs.B, np.hstack([bd, obs.Ld]), atol=1e-12)
    assert obs.C.shape == (4, 4) and np.all(obs.D == 0) and obs.D.shape == (4, 3)
    assert obs.inputs == ("force", "x", "phi") and obs.outputs == ("a", "b", "c", "d") and obs.name == "est"


@pytest.mark.parametrize("factory", STATE_SPACE_FACTORIES)
def test_observer_and_lqr_balance_the_ode_plant_on_x_and_phi_only(factory: Callable[..., Any]) -> None:
    obs = design.observer()
    hats = list(obs.outputs)
    if factory is ReferenceStateSpace:
        block = factory(
            obs.A,
            obs.B,
            obs.C,
            obs.D,
            inputs=obs.inputs,
            outputs=obs.outputs,
            sample_time=obs.dt,
            name=obs.name,
        )
    else:
        block = obs.block()
    plant = bb.CartPole(phi0=0.1)
    sim = bb.Simulation(plant)
    observer_block = sim.add(block)
    feedback = sim.add(design.lqr().block(states=hats))
    for name in ("x", "phi"):
        sim.connect(plant.output(name), observer_block.input(name))
    sim.connect(feedback.output("force"), plant.input("force"))
    sim.connect(feedback.output("force"), observer_block.input("force"))
    for name in hats:
        sim.connect(observer_block.output(name), feedback.input(name))
        sim.log(observer_block.output(name), name)
    result = sim.run(6.0)
    assert result.completed
    late = result.t >= 1.0
    for true, hat in zip(models.STATE_NAMES, hats, strict=True):
        assert np.abs(result[hat][late] - result[true][late]).max() < 1e-3, true
    assert abs(result["phi"][-1]) < 1e-3 and abs(result["x"][-1]) < 1e-2


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"dt": 0.0}, r"\bdt = "),
        ({"poles": [-10, -20, -30]}, "poles"),
        ({"poles": [-10, -20, -30, 5]}, "poles"),
        ({"poles": [-10 + 1j, -10 + 1j, -20, -30]}, "conjugate"),
        ({"poles": [-10, -10, -10, -20]}, "poles"),  # thrice: more than the 2 outputs allow
        ({"poles": [-10, -20, -30, -40], "kalman": (1.0, np.eye(2))}, "not both"),
        ({"kalman": (np.eye(3), np.eye(2))}, "Qn"),
        ({"kalman": (1.0, np.eye(3))}, "Rn"),
        ({"kalman": (1.0, np.zeros((2, 2)))}, "Rn"),
        ({"outputs": ["a", "a", "b", "c"]}, "outputs"),
        ({"name": ""}, "name"),
    ],
)
def test_bad_observer_arguments_are_named(kwargs: dict[str, Any], match: str) -> None:
    with pytest.raises(bb.ParameterError, match=match):
        design.observer(**kwargs)


# -- the disturbance designed for, and the cascade ---------------------------------------------


def test_a_tip_impulse_is_designed_for_as_applied() -> None:
    # The case study kicks the pendulum tip; the tuner must predict that, not a cart impulse.
    d = design.pid_metrics(None, 100.0, 20.0, 20.0, impulse=0.05, disturbance="tip")
    cart = design.pid_metrics(None, 100.0, 20.0, 20.0, impulse=0.05, disturbance="cart")
    plant = bb.CartPole(disturbances=[bb.impulse(0.0, 0.05, at="tip")])
    sim = bb.Simulation(plant)
    sim.close_loop(bb.blocks.PID(kp=100.0, ki=20.0, kd=20.0))
    result = sim.run(3.0)
    measured = np.abs(result["phi"]).max()
    # The prediction is the continuous-time loop; the plant runs the discrete PID (backward-Euler
    # derivative filter at 1 ms) and a 1 ms pulse: 3.8 % apart here, on the ODE plant and the
    # linear plant block alike (0.01858 vs 0.01860 rad).
    assert d.peak_phi == pytest.approx(measured, rel=0.05)
    assert abs(cart.peak_phi - measured) > 0.2 * measured  # the cart impulse is another disturbance
    assert "0.05 N*s impulse at the pendulum tip" in d.disturbance()


@pytest.fixture(scope="module")
def rig_cascade() -> design.CascadeDesign:
    return design.tune_cascade(
        impulse=0.05, disturbance="tip", force_limit=15.0, track_limit=0.4, lpf_hz=20.0
    )


def test_the_cascade_keeps_the_rig_within_its_limits_on_the_ode_plant(
    rig_cascade: design.CascadeDesign,
) -> None:
    d = rig_cascade
    assert d.stable and d.peak_force <= 0.8 * 15.0 and d.peak_x <= 0.8 * 0.4 and d.settling_time <= 3.0
    assert d.inner.c == 0.0 and d.inner.ki > 0.0  # the angle PID, derivative on measurement
    assert d.outer.kp < 0.0 and d.outer.kd < 0.0  # to bring the cart back, lean the pendulum first
    assert d.margins.lower <= 0.5 and d.margins.upper >= 2.0 and d.margins.phase_deg >= 30.0
    plant = bb.CartPole(force_limit=15.0, track_limit=0.4, disturbances=[bb.impulse(0.0, 0.05, at="tip")])
    sim = bb.Simulation(plant)
    outer, inner = d.blocks(u_min=-15.0, u_max=15.0)
    sim.add(outer)
    sim.add(inner)
    low_pass = sim.add(bb.blocks.LowPass(20.0))
    sim.connect(plant.output("x"), outer.input("x"))
    sim.connect(outer.output("phi_ref"), inner.input("setpoint"))
    sim.connect(plant.output("phi"), inner.input("phi"))
    sim.connect(inner.output("force"), low_pass.input("u"))
    sim.connect(low_pass.output("y"), plant.input("force"))
    result = sim.run(5.0)
    assert result.completed
    x, phi = result["x"], result["phi"]
    # the linear design predicts the ODE run (the nonlinear terms add a few %)
    assert np.abs(x).max() == pytest.approx(d.peak_x, rel=0.05)
    assert np.abs(phi).max() == pytest.approx(d.peak_phi, rel=0.05)
    assert np.abs(result["force"]).max() == pytest.approx(d.peak_force, rel=0.05)
    assert np.all(np.abs(phi[result.t > 3.0]) < 0.01) and np.all(
        np.abs(x[result.t > 4.0]) < 0.02
    )  # recovered


def test_a_disturbance_the_rig_cannot_take_is_named() -> None:
    with pytest.raises(bb.ParameterError, match=r"no cascade keeps a 0\.2 N\*s impulse at the pendulum tip"):
        design.tune_cascade(impulse=0.2, disturbance="tip", force_limit=15.0, track_limit=0.4, lpf_hz=20.0)
