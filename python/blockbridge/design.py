"""Controller design: PID tuning, LQR and observers, from linear models.

Everything numerical comes from python-control (impulse responses, feedback,
margins, Riccati equations, pole placement, ZOH discretization); this module
only sets up the problems, checks the arguments and packs the results, each
with a ``block()`` that builds the matching ``bb.blocks`` controller::

    from blockbridge import design
    pid = design.tune_pid(peak_phi=0.05, settling_time=2.0)
    sim.close_loop(pid.block())
    lqr = design.lqr()                 # the Control Tutorials' K and Nbar
    obs = design.observer()            # estimates x_dot, phi_dot from x and phi
    mpc = design.mpc(None, 0.02, 50, R=0.1, u_min=-15, u_max=15)  # an OSQP MPC block (blockbridge.mpc)

``tune_pid``, ``pid_metrics``, ``lqr``, ``dlqr`` and ``observer`` take a
linear system, any ``control.StateSpace`` (e.g. ``models.linearize_plant(plant)``
of any plant; its state, input and output names name the blocks' ports), or,
as a convenience for the cart-pole, ``params``: a ``models.CartPoleParams``, a
``bb.CartPole`` (its parameters are read) or None (the defaults), which means
``models.linearize(params)`` with the cart-pole's defaults (the Control
Tutorials' Q, the cart and tip disturbances). The cascade is the cart-pole's
own. Sign convention on the cart-pole: the plant's, i.e. the Control
Tutorials' (phi = 0 upright, phi > 0 leaning to -x), so their numbers hold
unchanged.
"""

from __future__ import annotations

import itertools
import math
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, TypeAlias

import control
import numpy as np

from . import _core, blocks, closed_loop, models, siso_loop
from ._core import ParameterError
from .closed_loop import DISTURBANCE_INPUTS, PidGains
from .compare import Comparison, compare  # noqa: F401 - re-exported: design.compare(...)
from .linearization import port_names
from .margins import LoopMargins, loop_margins
from .models import ParamsLike
from .settling import SETTLE_BAND_RAD, settling_time
from .siso_loop import SisoPlant

# What a design is made for: a linear system, or the cart-pole's parameters (a convenience).
Designable: TypeAlias = "ParamsLike | control.StateSpace"

RESPONSE_DT = 1e-3  # s: the time grid of the impulse responses (the plant's base step)
DEFAULT_SETTLE_BAND = SETTLE_BAND_RAD  # rad: the one settling band (blockbridge.settling)
DEFAULT_Q = np.diag([5000.0, 0.0, 100.0, 0.0])  # the Control Tutorials' LQR weights
OBSERVER_INPUTS = ("force", "x", "phi")  # the cart-pole's: its input, then the measured outputs
OBSERVER_OUTPUTS = ("x_hat", "x_dot_hat", "phi_hat", "phi_dot_hat")  # each state's name + "_hat"
SYSTEM_DISTURBANCE = "input"  # a system's PID disturbance: an impulse at its (single) input


# ---------------------------------------------------------------------------------------------
# PID on P_pend (force -> phi), the Control Tutorials' "Inverted Pendulum: PID Controller Design"
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class PidDesign:
    """A PID on phi and how the CTMS loop T = P_pend / (1 + P_pend C) behaves with it.

    C(s) = kp + ki/s + kd n s/(s + n), the form of ``bb.blocks.PID``; the
    disturbance is an impulse of ``impulse`` N*s at ``at``: on the cart (the
    Control Tutorials' disturbance) or at the pendulum tip (the case study's).
    Designed on a system (a ``control.StateSpace``), "phi" stands for its
    measured output y and "force" for its input u: ``peak_phi`` is max |y|,
    ``peak_force`` max |u|, ``settling_time`` that of y, ``at`` is "input"
    (the impulse, in u's units times s, enters with u) and ``peak_x`` is nan.

    Attributes:
        kp, ki, kd, n: the gains and the derivative filter coefficient (rad/s).
        closed_loop_poles: poles of T after cancelling exact pole/zero pairs:
            P_pend's zero at s = 0 cancels the PID's integrator. That mode is
            invisible from the force disturbance to phi, but it leaves the
            loop only marginally stable inside (a constant bias on the phi
            reading ramps the force), one reason a PID on phi alone cannot
            hold the cart.
        stable: every pole of ``closed_loop_poles`` has a negative real part.
        margins: the lower and upper gain margins and the phase margin of the
            loop broken at the actuator (see blockbridge.margins; for the
            tutorials' gains the lower one is b*g/ki at 0 rad/s).
        peak_phi: max |phi| (rad) of the impulse response.
        settling_time: the last time (s) |phi| exceeds ``settle_band``; inf if
            unstable or still outside the band at the end of the horizon.
        peak_force: max |controller force| (N) during the response.
        peak_x: max |x| (m) during the response (the angle-only loop lets the cart drift).
        impulse, at, settle_band: the disturbance (N*s, "cart" or "tip") and band (rad) used.
    """

    kp: float
    ki: float
    kd: float
    n: float
    closed_loop_poles: np.ndarray
    stable: bool
    margins: LoopMargins
    peak_phi: float
    settling_time: float
    peak_force: float
    peak_x: float
    impulse: float
    at: str
    settle_band: float

    measured: str = "phi"
    actuated: str = "force"

    def disturbance(self) -> str:
        """The disturbance designed for, in words."""
        if self.at == SYSTEM_DISTURBANCE:
            return f"an impulse of {self.impulse:g} at the input {self.actuated!r}"
        return f"a {self.impulse:g} N*s impulse at the {'pendulum tip' if self.at == 'tip' else 'cart'}"

    def block(self, **kwargs: Any) -> _core.PID:
        """``bb.blocks.PID`` with these gains, reading the measured output and writing the input
        designed for; kwargs (u_min, sample_time, name, input, output, ...) pass through."""
        ports = {"input": self.measured, "output": self.actuated, **kwargs}
        return blocks.PID(kp=self.kp, ki=self.ki, kd=self.kd, n=self.n, **ports)


@dataclass(frozen=True)
class _PidPlant:
    """What the PID tuner needs of what it designs for: the cart-pole's CTMS loop
    (``params``) or a system's single-input loop (``siso``)."""

    params: models.CartPoleParams | None = None
    siso: SisoPlant | None = None

    @classmethod
    def of(cls, owner: str, target: Designable, output: str | None) -> _PidPlant:
        if isinstance(target, control.StateSpace):
            try:
                return cls(siso=SisoPlant.of(target, output))
            except ParameterError as err:
                raise ParameterError(f"{owner}: {err}") from None
        if output is not None:
            raise ParameterError(f"{owner}: output= is for a system; the cart-pole's PID measures phi")
        return cls(params=_cartpole_params(owner, target))

    @property
    def ports(self) -> tuple[str, str]:
        """(measured output, actuated input)."""
        return ("phi", "force") if self.siso is None else (self.siso.output, self.siso.input)

    def default_at(self) -> str:
        return "cart" if self.siso is None else SYSTEM_DISTURBANCE

    def check_at(self, owner: str, at: object) -> None:
        if self.siso is None:
            _check_at(owner, at)
        elif at != SYSTEM_DISTURBANCE:
            raise ParameterError(
                f"{owner}: at = {at!r} is invalid for a system: its disturbance enters at its input "
                f"({SYSTEM_DISTURBANCE!r})"
            )

    def transfer(self, lpf_hz: float) -> control.TransferFunction:
        return _pendulum(self.params, lpf_hz) if self.siso is None else self.siso.transfer(lpf_hz)

    def response(
        self, gains: PidGains, lpf_hz: float, impulse: float, at: str, t: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(y, controller u, x) of the impulse response; x is nan for a system."""
        if self.siso is None:
            r = closed_loop.impulse_response(
                closed_loop.closed_loop(self.params, gains, lpf_hz=lpf_hz), impulse, at, t
            )
            return r.phi, r.controller_force, r.x
        y = siso_loop.impulse_response(siso_loop.closed_loop(self.siso, gains, lpf_hz=lpf_hz), impulse, t)
        return y[0], y[1], np.full_like(t, math.nan)

    def actuator(self, gains: PidGains, lpf_hz: float) -> control.StateSpace:
        if self.siso is None:
            return closed_loop.actuator_loop(self.params, gains, lpf_hz=lpf_hz)
        return siso_loop.actuator_loop(self.siso, gains, lpf_hz=lpf_hz)


def pid_metrics(
    params: Designable,
    kp: float,
    ki: float,
    kd: float,
    *,
    n: float = 100.0,
    impulse: float = 1.0,
    at: str | None = None,
    settle_band: float = DEFAULT_SETTLE_BAND,
    horizon: float = 10.0,
    lpf_hz: float = 0.0,
    output: str | None = None,
) -> PidDesign:
    """Evaluates given PID gains on the CTMS loop, or a system's loop (see :class:`PidDesign`).

    Args:
        params: a ``control.StateSpace`` with one input (the PID's u), or
            CartPoleParams, a bb.CartPole, or None (the cart-pole's defaults).
        kp, ki, kd: the gains; n: derivative filter coefficient, rad/s.
        impulse: the disturbance impulse, N*s (> 0; the response scales with it).
        at: where it strikes: on the cart-pole "cart" (the Control Tutorials',
            the default) or "tip" (of the pendulum); on a system "input" (the default).
        settle_band: |phi| (|y|) band for the settling time, rad (> 0).
        horizon: simulated time, s, on a 1 ms grid.
        lpf_hz: the cutoff of a first-order low-pass between the PID and the
            plant (the case study's actuator filter), Hz; 0 = none.
        output: a system's measured output y (default: its only output).
    """
    plant = _PidPlant.of("pid_metrics", params, output)
    at = plant.default_at() if at is None else at
    _check_gains(kp=kp, ki=ki, kd=kd)
    _check_positive("pid_metrics", n=n, impulse=impulse, settle_band=settle_band, horizon=horizon)
    plant.check_at("pid_metrics", at)
    loop = control.minreal(plant.transfer(lpf_hz) * _pid_tf(kp, ki, kd, n), verbose=False)
    t = _time_grid(horizon, RESPONSE_DT)
    return _design(plant, loop, t, PidGains(kp, ki, kd, n), lpf_hz, impulse, at, settle_band)


def tune_pid(
    params: Designable = None,
    *,
    peak_phi: float = 0.05,
    settling_time: float = 5.0,
    impulse: float = 1.0,
    at: str | None = None,
    output: str | None = None,
    n: float = 100.0,
    settle_band: float = DEFAULT_SETTLE_BAND,
    gain_margin_db: float = 6.0,
    phase_margin_deg: float = 30.0,
    horizon: float = 10.0,
    lpf_hz: float = 0.0,
) -> PidDesign:
    """PID gains from design goals, like Simulink's PID Tuner (defaults: the CTMS goals).

    Finds kp, ki, kd such that the CTMS loop is stable, stays stable when the
    loop gain is scaled anywhere in [1/g, g] (g = 10^(gain_margin_db/20): the
    loop is conditionally stable, so margin is needed both ways), has at
    least ``phase_margin_deg`` of phase margin (room for the block's sampling
    delay and derivative discretization, which the continuous loop lacks), and after
    an ``impulse`` N*s kick at ``at`` ("cart" or "tip": design for the disturbance the
    run applies) peak |phi| <= peak_phi and settling_time (band
    ``settle_band``) <= settling_time. Among those it returns the one asking
    the least peak force of the actuator. ``lpf_hz`` > 0 puts the actuator's
    first-order low-pass into the loop, so the gains allow for its lag.

    ``params`` may be any ``control.StateSpace`` with one input: the PID
    measures its output ``output`` (default: its only one) and drives its
    input; ``peak_phi`` and ``settle_band`` then bound that output, and the
    impulse enters at the input (``at = "input"``, the default there).

    The search is deterministic: a log grid (kp 1..3162, ki and kd 0.1..316,
    half-decade steps), then three rounds of a 3x3x3 grid around the best,
    halving the step each round.

    Raises:
        ValueError (bb.ParameterError): naming the goal(s) no gains met, with
            the closest gains found and what they reach.
    """
    plant = _PidPlant.of("tune_pid", params, output)
    at = plant.default_at() if at is None else at
    _check_positive(
        "tune_pid",
        peak_phi=peak_phi,
        settling_time=settling_time,
        impulse=impulse,
        n=n,
        settle_band=settle_band,
        horizon=horizon,
    )
    plant.check_at("tune_pid", at)
    if not (_is_number(gain_margin_db) and gain_margin_db >= 0.0):
        raise ParameterError(f"tune_pid: gain_margin_db = {gain_margin_db!r} is invalid: expected >= 0 dB")
    if not (_is_number(phase_margin_deg) and 0.0 <= phase_margin_deg < 90.0):
        raise ParameterError(f"tune_pid: phase_margin_deg = {phase_margin_deg!r} is invalid: expected 0..90")
    pend = plant.transfer(lpf_hz)
    # The search runs on a 2 ms grid (the response costs its length); the result is
    # re-evaluated on the 1 ms grid and must meet the goals there too.
    t_search = _time_grid(horizon, 2 * RESPONSE_DT)
    scales = np.geomspace(10 ** (-gain_margin_db / 20), 10 ** (gain_margin_db / 20), 5)
    goals = {"peak_phi": peak_phi, "settling_time": settling_time}
    margins = (scales, phase_margin_deg)
    cache: dict[tuple[float, ...], tuple[tuple[int, float], PidDesign | None]] = {}

    def score(logs: tuple[float, ...]) -> tuple[int, float]:
        key = tuple(round(v, 9) for v in logs)
        if key not in cache:
            gains = 10.0 ** np.array(key)
            cache[key] = _score(
                plant, pend, t_search, gains, (n, lpf_hz, impulse, at, settle_band), margins, goals
            )
        return cache[key][0]

    grid = [float(v) for v in np.arange(-1.0, 2.51, 0.5)]
    # (log10 kp, log10 ki, log10 kd): a coarse grid, then three finer neighbourhoods.
    best: tuple[float, ...] = min(itertools.product([v + 1.0 for v in grid], grid, grid), key=score)
    for step in (0.25, 0.125, 0.0625):
        best = min(itertools.product(*[(v - step, v, v + step) for v in best]), key=score)
    return _confirm(
        params,
        cache,
        goals,
        output=output,
        n=n,
        impulse=impulse,
        at=at,
        settle_band=settle_band,
        horizon=horizon,
        lpf_hz=lpf_hz,
        margins=(gain_margin_db, phase_margin_deg),
    )


def _confirm(
    params: Designable,
    cache: dict[tuple[float, ...], tuple[tuple[int, float], PidDesign | None]],
    goals: dict[str, float],
    *,
    margins: tuple[float, float],
    **options: Any,
) -> PidDesign:
    """The best searched gains that also meet the goals on the 1 ms grid."""
    for key in sorted(cache, key=lambda k: cache[k][0]):  # best first
        rank, coarse = cache[key]
        if rank[0] != 0:
            raise ParameterError(_unmet_message(coarse, goals, margins))
        kp, ki, kd = (float(v) for v in 10.0 ** np.array(key))
        found = pid_metrics(params, kp, ki, kd, **options)
        if _rank(found, goals)[0] == 0:
            return found
    raise ParameterError(_unmet_message(None, goals, margins))


def _score(
    plant: _PidPlant,
    pend: control.TransferFunction,
    t: np.ndarray,
    gains: np.ndarray,
    case: tuple[float, float, float, str, float],
    margins: tuple[np.ndarray, float],
    goals: dict[str, float],
) -> tuple[tuple[int, float], PidDesign | None]:
    """Ranks gains: (0, peak force) if they meet the goals, (1, worst goal ratio) if not,
    (2, inf) without the margins; min() of the ranks is the best design.
    ``case``: (n, lpf_hz, impulse, at, settle_band)."""
    n, lpf_hz, impulse, at, settle_band = case
    kp, ki, kd = (float(g) for g in gains)
    loop = control.minreal(pend * _pid_tf(kp, ki, kd, n), verbose=False)
    scales, phase_margin = margins
    if not all(_stable(_loop_poles(scale * loop)) for scale in scales) or _phase_margin(loop) < phase_margin:
        return (2, math.inf), None
    found = _design(plant, loop, t, PidGains(kp, ki, kd, n), lpf_hz, impulse, at, settle_band)
    return _rank(found, goals), found


def _rank(found: PidDesign, goals: dict[str, float]) -> tuple[int, float]:
    worst = max(found.peak_phi / goals["peak_phi"], found.settling_time / goals["settling_time"])
    return (0, found.peak_force) if worst <= 1.0 else (1, worst)


def _unmet_message(found: PidDesign | None, goals: dict[str, float], margins: tuple[float, float]) -> str:
    if found is None:
        return (
            f"tune_pid: found no PID that meets the goals with +-{margins[0]:g} dB of gain margin "
            f"(gain_margin_db) and {margins[1]:g} deg of phase margin (phase_margin_deg); relax them "
            "or check the plant"
        )
    reached = {"peak_phi": found.peak_phi, "settling_time": found.settling_time}
    unmet = [f"{name} <= {goal:g}" for name, goal in goals.items() if reached[name] > goal]
    return (
        f"tune_pid: could not meet {' and '.join(unmet)}: the closest PID found (kp={found.kp:.4g}, "
        f"ki={found.ki:.4g}, kd={found.kd:.4g}, n={found.n:g}) reaches peak |phi| = "
        f"{found.peak_phi:.4g} rad and settling_time = {found.settling_time:.4g} s; relax the goal(s)"
    )


def _pendulum(params: ParamsLike, lpf_hz: float = 0.0) -> control.TransferFunction:
    """P_pend, behind the actuator's first-order low-pass when lpf_hz > 0 (its lag costs phase margin)."""
    pend = models.transfer_functions(models.params_of(params))[0]
    if lpf_hz > 0.0:
        tau = 1.0 / (2.0 * math.pi * lpf_hz)
        pend = pend * control.tf([1.0], [tau, 1.0])
    return pend


def _pid_tf(kp: float, ki: float, kd: float, n: float) -> control.TransferFunction:
    s = control.tf("s")
    return control.minreal(kp + ki / s + kd * n * s / (s + n), verbose=False)


def _loop_poles(loop: control.TransferFunction) -> np.ndarray:
    return np.asarray(control.poles(control.feedback(loop, 1)))


def _stable(poles: np.ndarray) -> bool:
    return bool(np.all(poles.real < 0.0))


def _design(
    plant: _PidPlant,
    loop: control.TransferFunction,
    t: np.ndarray,
    gains: PidGains,
    lpf_hz: float,
    impulse: float,
    at: str,
    settle_band: float,
) -> PidDesign:
    """The angle-only loop's metrics: poles of ``loop`` (P_pend C, origin pairs cancelled), margins
    at the actuator, and the response to the impulse on the full linear plant."""
    poles = _loop_poles(loop)
    stable = _stable(poles)
    y, controller_u, x = plant.response(gains, lpf_hz, impulse, at, t)
    measured, actuated = plant.ports
    return PidDesign(
        kp=gains.kp,
        ki=gains.ki,
        kd=gains.kd,
        n=gains.n,
        closed_loop_poles=poles,
        stable=stable,
        margins=loop_margins(plant.actuator(gains, lpf_hz)),
        peak_phi=_peak(y),
        settling_time=settling_time(t, y, settle_band) if stable else math.inf,
        peak_force=_peak(controller_u),
        peak_x=_peak(x) if plant.siso is None else math.nan,
        impulse=float(impulse),
        at=at,
        settle_band=float(settle_band),
        measured=measured,
        actuated=actuated,
    )


def _peak(signal: np.ndarray) -> float:
    return float(np.nanmax(np.abs(signal))) if np.isfinite(signal).any() else math.inf


def _phase_margin(loop: control.TransferFunction) -> float:
    return loop_margins(loop).phase_deg


def _time_grid(horizon: float, step: float) -> np.ndarray:
    return np.arange(round(horizon / step) + 1) * step


# ---------------------------------------------------------------------------------------------
# Cascade: an outer position loop around the angle PID, so the cart stays on a finite track
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class CascadeDesign:
    """An outer PD on the cart position x making the angle reference r of the inner angle PID.

    outer: r = kp_o (0 - x) + kd_o n s/(s+n) (0 - x), a ``bb.blocks.PID`` on x whose output
    is the inner PID's setpoint; both its gains are negative (to bring the cart back towards
    -x the pendulum must first lean that way: phi > 0). inner: the seed paper's PID on phi,
    u = kp (r - phi) + ki int(r - phi) - kd n s/(s+n) phi, i.e. with derivative on measurement
    (c = 0): r carries the cart velocity, and differentiating it asks for spikes of force.

    The gains come from an LQR on the linear model (Q = diag(q_x, 0, 0, 0), R = 1): with
    u = -K s, the inner kp = K3, kd = K4 and the outer kp_o = K1/K3, kd_o = K2/K3 make the
    same feedback; ``ki`` adds the angle PID's integral. Every candidate is then evaluated on
    the exact loop (filtered derivatives, the actuator low-pass) for the disturbance the run
    applies.

    Attributes:
        outer, inner: the two PIDs' gains (closed_loop.PidGains).
        q_x: the LQR position weight the gains came from.
        closed_loop_poles, stable: of the whole loop.
        margins: of the loop broken at the actuator (blockbridge.margins).
        peak_phi, peak_x, peak_force, settling_time: the response to ``impulse`` N*s at
            ``at``, in rad, m, N (applied) and s (until |phi| < settle_band).
        force_limit, track_limit: the rig's, designed against (N, m).
    """

    outer: PidGains
    inner: PidGains
    q_x: float
    closed_loop_poles: np.ndarray
    stable: bool
    margins: LoopMargins
    peak_phi: float
    peak_x: float
    peak_force: float
    settling_time: float
    impulse: float
    at: str
    settle_band: float
    force_limit: float
    track_limit: float

    def disturbance(self) -> str:
        """The disturbance designed for, in words."""
        return f"a {self.impulse:g} N*s impulse at the {'pendulum tip' if self.at == 'tip' else 'cart'}"

    def blocks(
        self, *, u_min: float = -math.inf, u_max: float = math.inf, sample_time: float | None = None
    ) -> tuple[_core.PID, _core.PID]:
        """(outer, inner) ``bb.blocks.PID``: the outer reads "x" and writes "phi_ref"; the inner
        reads "phi" and "setpoint" (wire phi_ref to it) and writes "force" within [u_min, u_max]."""
        o, i = self.outer, self.inner
        outer = blocks.PID(
            kp=o.kp,
            ki=o.ki,
            kd=o.kd,
            n=o.n,
            input="x",
            output="phi_ref",
            name="position",
            sample_time=sample_time,
        )
        inner = blocks.PID(
            kp=i.kp,
            ki=i.ki,
            kd=i.kd,
            n=i.n,
            b=i.b,
            c=i.c,
            setpoint_input=True,
            u_min=u_min,
            u_max=u_max,
            sample_time=sample_time,
        )
        return outer, inner


def cascade_metrics(
    params: ParamsLike,
    outer: PidGains,
    inner: PidGains,
    *,
    impulse: float,
    at: str = "tip",
    lpf_hz: float = 0.0,
    settle_band: float = DEFAULT_SETTLE_BAND,
    horizon: float = 10.0,
    force_limit: float = math.inf,
    track_limit: float = math.inf,
    q_x: float = math.nan,
    step: float = RESPONSE_DT,
) -> CascadeDesign:
    """Evaluates given cascade gains on the linear loop (see :class:`CascadeDesign`): the
    response on a grid of ``step`` s over ``horizon`` s; the limits are only recorded."""
    _check_positive("cascade_metrics", impulse=impulse, settle_band=settle_band, horizon=horizon)
    _check_at("cascade_metrics", at)
    loop = closed_loop.closed_loop(params, inner, outer, lpf_hz=lpf_hz)
    poles = closed_loop.poles(loop)
    stable = _stable(poles)
    t = _time_grid(horizon, step)
    r = closed_loop.impulse_response(loop, impulse, at, t)
    return CascadeDesign(
        outer=outer,
        inner=inner,
        q_x=float(q_x),
        closed_loop_poles=poles,
        stable=stable,
        margins=loop_margins(closed_loop.actuator_loop(params, inner, outer, lpf_hz=lpf_hz)),
        peak_phi=_peak(r.phi),
        peak_x=_peak(r.x),
        peak_force=_peak(r.force),
        settling_time=settling_time(t, r.phi, settle_band) if stable else math.inf,
        impulse=float(impulse),
        at=at,
        settle_band=float(settle_band),
        force_limit=float(force_limit),
        track_limit=float(track_limit),
    )


CASCADE_Q_X = tuple(float(q) for q in np.geomspace(0.1, 1e4, 21))  # the LQR position weights searched
# inner ki / kp searched, 1/s: the angle loop keeps the paper's integral (ki > 0)
CASCADE_KI_RATIOS = (0.05, 0.1, 0.25, 0.5)


def tune_cascade(
    params: ParamsLike = None,
    *,
    impulse: float,
    at: str = "tip",
    force_limit: float,
    track_limit: float,
    settling_time: float = 3.0,
    headroom: float = 0.8,
    lpf_hz: float = 0.0,
    n: float = 100.0,
    settle_band: float = DEFAULT_SETTLE_BAND,
    gain_margin_db: float = 6.0,
    phase_margin_deg: float = 30.0,
    horizon: float = 10.0,
) -> CascadeDesign:
    """Cascade gains for a rig: the least track used after the disturbance, within its limits.

    Candidates: the LQR-derived gains (see :class:`CascadeDesign`) for each q_x in
    ``CASCADE_Q_X`` and inner integral ki = ratio * kp for each ratio in
    ``CASCADE_KI_RATIOS``. Kept: stable, gain margins of at least ``gain_margin_db`` down and
    up and ``phase_margin_deg`` (at the actuator), and after ``impulse`` N*s at ``at`` a peak
    force <= headroom * force_limit, peak |x| <= headroom * track_limit and |phi| settled
    (``settle_band``) within ``settling_time`` s; the headroom leaves room for what the
    linear model leaves out. Returned: the kept design with the smallest peak |x|.

    Raises:
        bb.ParameterError: when no candidate meets them, with the closest one's figures.
    """
    _check_positive(
        "tune_cascade",
        impulse=impulse,
        force_limit=force_limit,
        track_limit=track_limit,
        settling_time=settling_time,
        headroom=headroom,
        n=n,
        settle_band=settle_band,
        horizon=horizon,
    )
    _check_at("tune_cascade", at)
    gm = 10 ** (gain_margin_db / 20)
    limits = {"force_limit": force_limit, "track_limit": track_limit}
    options: dict[str, Any] = {
        "impulse": impulse,
        "at": at,
        "lpf_hz": lpf_hz,
        "settle_band": settle_band,
        **limits,
    }
    best: CascadeDesign | None = None
    closest: tuple[float, CascadeDesign] | None = None
    for q_x in CASCADE_Q_X:
        k = lqr(params, Q=[q_x, 0.0, 0.0, 0.0], R=1.0).K
        outer = PidGains(k[0] / k[2], 0.0, k[1] / k[2], n)
        for ratio in CASCADE_KI_RATIOS:
            inner = PidGains(k[2], ratio * k[2], k[3], n, b=1.0, c=0.0)
            # the search runs on a 2 ms grid (a response costs its length); the result is
            # evaluated again on the 1 ms grid below
            d = cascade_metrics(
                params, outer, inner, q_x=q_x, horizon=horizon, **options, step=2 * RESPONSE_DT
            )
            m = d.margins
            if not (d.stable and m.lower <= 1 / gm and m.upper >= gm and m.phase_deg >= phase_margin_deg):
                continue
            worst = max(
                d.peak_force / (headroom * force_limit),
                d.peak_x / (headroom * track_limit),
                d.settling_time / settling_time,
            )
            if worst <= 1.0 and (best is None or d.peak_x < best.peak_x):
                best = d
            if closest is None or worst < closest[0]:
                closest = (worst, d)
    if best is not None:
        return cascade_metrics(params, best.outer, best.inner, q_x=best.q_x, horizon=horizon, **options)
    if closest is None:
        raise ParameterError(
            f"tune_cascade: no cascade gains with +-{gain_margin_db:g} dB of gain margin and "
            f"{phase_margin_deg:g} deg of phase margin; check the plant"
        )
    c = closest[1]
    raise ParameterError(
        f"tune_cascade: no cascade keeps {c.disturbance()} within the rig: the closest reaches peak force "
        f"{c.peak_force:.3g} N (limit {headroom:g} x {force_limit:g} N), peak |x| {c.peak_x:.3g} m "
        f"(limit {headroom:g} x {track_limit:g} m), settling {c.settling_time:.3g} s (goal "
        f"{settling_time:g} s); use a smaller disturbance (impulse) or a bigger rig"
    )


# ---------------------------------------------------------------------------------------------
# LQR state feedback
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class LqrDesign:
    """State feedback u = nbar r - K x (x = (x, x_dot, phi, phi_dot), r: a cart-position reference).

    Designed on a system: x its states (``states``), u its input(s)
    (``inputs``), and r a reference for its first output.

    Attributes:
        K: gains, shape (n,) for one input (the cart-pole: (4,)), (inputs, n) for more.
        nbar: reference scaling, so that the first output -> r in steady state (the
            cart-pole: x; CTMS "rscale"); nan for more than one input.
        closed_loop_poles: eig(A - B K) (continuous) or eig(A_d - B_d K) (discrete).
        S: the Riccati solution.
        discrete: whether designed on the ZOH-discretized model.
        dt: its sample time (s), or None for a continuous design.
        states, inputs: the names of the states and inputs (the block's ports).
    """

    K: np.ndarray
    nbar: float
    closed_loop_poles: np.ndarray
    S: np.ndarray
    discrete: bool
    dt: float | None
    states: tuple[str, ...] = models.STATE_NAMES
    inputs: tuple[str, ...] = ("force",)

    def block(self, reference: float = 0.0, **kwargs: Any) -> _core.StateFeedback:
        """``bb.blocks.StateFeedback`` with K, nbar and (discrete designs) sample_time = dt,
        reading the states by name and writing the input; kwargs (states, output,
        reference_input, name, ...) pass through. One input only."""
        if self.K.ndim != 1:
            raise ParameterError(
                f"LqrDesign.block: bb.blocks.StateFeedback drives one input; this design has "
                f"{len(self.inputs)} ({list(self.inputs)}): use K directly"
            )
        ports: dict[str, Any] = {"states": list(self.states), "output": self.inputs[0], **kwargs}
        return blocks.StateFeedback(
            [float(k) for k in self.K], nbar=self.nbar, reference=reference, sample_time=self.dt, **ports
        )


def lqr(params: Designable = None, Q: Any = None, R: Any = 1.0) -> LqrDesign:  # noqa: N803
    """Continuous LQR via control.lqr, on a system or on linearize(params).

    Args:
        params: a continuous ``control.StateSpace``, or CartPoleParams, a
            bb.CartPole, or None (the cart-pole's defaults).
        Q: state weight, n x n symmetric positive semidefinite, or n diagonal
            entries; None: the Control Tutorials' diag(5000, 0, 100, 0) for the
            cart-pole, the identity for a system.
        R: input weight: > 0 for one input; m x m positive definite or m
            diagonal entries for m inputs.

    For the cart-pole's defaults K = [-70.7107, -37.8345, 105.5298, 20.9238] and
    nbar = -70.7107, the Control Tutorials' numbers.
    """
    sys = _linear_system("lqr", params, continuous=True)
    q, r = _weights("lqr", Q, R, params)
    a, b = np.asarray(sys.A), np.asarray(sys.B)
    k, s, poles = control.lqr(a, b, q, r)
    # Nbar = -1 / (C_r (A - B K)^-1 B): the DC gain from r to the first output made 1.
    nbar = _nbar(sys, lambda c_r: c_r @ np.linalg.solve(a - b @ k, b))
    return _lqr_design(sys, k, nbar, s, poles, None)


def dlqr(params: Designable = None, Q: Any = None, R: Any = 1.0, dt: float | None = None) -> LqrDesign:  # noqa: N803
    """Discrete LQR via control.dlqr: a continuous system (or linearize(params)) ZOH-discretized
    at dt (control.sample_system; default 1 ms), or a discrete system at its own dt.

    Same Q and R as :func:`lqr`, applied per sample; dt > 0 in s. K tends
    to lqr's K as dt -> 0, to first order in dt (about 1.3 % off at 1 ms for
    the cart-pole's defaults). The block it makes runs at sample_time = dt.
    nbar = -1 / (C_r (A_d - B_d K - I)^-1 B_d), so the first output -> r in the discrete loop.
    """
    if dt is not None:
        _check_positive("dlqr", dt=dt)
    sys = _linear_system("dlqr", params, continuous=False)
    if control.isctime(sys, strict=True):
        period = RESPONSE_DT if dt is None else float(dt)
        sysd = control.sample_system(sys, period, method="zoh")
    else:
        period = float(sys.dt)
        if dt is not None and abs(float(dt) - period) > 1e-15:
            raise ParameterError(f"dlqr: dt = {dt!r} differs from the discrete system's own dt = {period!r}")
        sysd = sys
    q, r = _weights("dlqr", Q, R, params)
    ad, bd = np.asarray(sysd.A), np.asarray(sysd.B)
    k, s, poles = control.dlqr(ad, bd, q, r)
    nbar = _nbar(sys, lambda c_r: c_r @ np.linalg.solve(ad - bd @ k - np.eye(len(ad)), bd))
    return _lqr_design(sys, k, nbar, s, poles, period)


# ---------------------------------------------------------------------------------------------
# Model predictive control (blockbridge.mpc: the QP, its OSQP solver, the block)
# ---------------------------------------------------------------------------------------------

# The soft state bounds' penalty per unit (and per unit squared) of violation: large against the
# cost of the case study's states (an exact penalty above the bounds' multipliers), small enough
# to keep OSQP's iterations few (1e6 doubles them on the cart-pole's track limit).
MPC_SLACK_WEIGHT = 1e4


def mpc(
    sys: Designable,
    dt: float,
    horizon: int,
    Q: Any = None,  # noqa: N803
    R: Any = 1.0,  # noqa: N803
    QN: Any = None,  # noqa: N803
    *,
    u_min: Any = -math.inf,
    u_max: Any = math.inf,
    x_min: Any = None,
    x_max: Any = None,
    soft_state: bool = True,
    slack_weight: float = MPC_SLACK_WEIGHT,
    solver_settings: Mapping[str, Any] | None = None,
    states: Sequence[str] | None = None,
    name: str = "mpc",
) -> Any:
    """A constrained linear MPC block (``blockbridge.mpc.MpcController``), solved by OSQP every dt.

    Each sample it minimizes sum x_k' Q x_k + u_k' R u_k (k < horizon) + x_N' QN x_N over the
    horizon, subject to the model, u_min <= u <= u_max and x_min <= x <= x_max, from the
    measured state, and applies the first move. The QP is assembled once (sparse, the states
    as variables), warm-started, and only the initial state's bounds change per sample.

    Args:
        sys: any ``control.StateSpace``: continuous (ZOH-discretized at dt here) or discrete
            with its own dt; or the cart-pole's parameters (CartPoleParams, a bb.CartPole or
            None), meaning ``models.linearize(params)``. Its state names name the block's
            inputs and its input names the outputs.
        dt: the sample period (s), a whole multiple of the simulation's base step.
        horizon: N, the number of moves predicted (>= 1).
        Q, R: the weights, as for :func:`lqr` (Q defaults to the Control Tutorials' on the
            cart-pole, the identity for a system).
        QN: the terminal weight, n x n or n diagonal entries; default the discrete
            algebraic Riccati solution of (Q, R), so that without active constraints the
            MPC is exactly the discrete LQR of the same weights.
        u_min, u_max: input bounds, a number (every input) or one per input; +-inf: none.
        x_min, x_max: state bounds, one per state (+-inf for none) or a mapping of state
            name -> bound; None: no bound.
        soft_state: the state bounds soft (a slack with penalty ``slack_weight``), so the QP
            stays feasible from any state; False: hard (an infeasible QP falls back to LQR).
        solver_settings: OSQP settings over ``blockbridge.mpc.DEFAULT_SETTINGS`` (e.g.
            max_iter, the cap on the iterations per sample; eps_abs, eps_rel, polishing).
        states: the input port names (default the system's state names); an observer's
            estimates, e.g. ``design.OBSERVER_OUTPUTS``, to control from them.
        name: the block's name.

    When OSQP does not solve a sample (not "solved"/"solved inaccurate" within max_iter),
    the block applies clip(-K x, u_min, u_max), K the discrete LQR gain of (Q, R) (the
    block's ``K``), and counts it (``block.fallbacks``, ``block.statistics()``).
    """
    from . import mpc as mpc_package

    owner = "mpc"
    _check_positive(owner, dt=dt)
    if isinstance(horizon, bool) or not isinstance(horizon, numbers.Integral) or horizon < 1:
        raise ParameterError(f"{owner}: horizon = {horizon!r} is invalid: expected a whole number >= 1")
    if not isinstance(soft_state, bool):
        raise ParameterError(f"{owner}: soft_state = {soft_state!r} is invalid: expected True or False")
    _check_positive(owner, slack_weight=slack_weight)
    system = _linear_system(owner, sys, continuous=False)
    if control.isctime(system, strict=True):
        sysd = control.sample_system(system, float(dt), method="zoh")
    elif abs(float(system.dt) - float(dt)) > 1e-12 * max(1.0, float(dt)):
        raise ParameterError(
            f"{owner}: dt = {dt!r} differs from the discrete system's own dt = {system.dt!r}"
        )
    else:
        sysd = system
    q, r = _weights(owner, Q, R, sys)
    ad, bd = np.asarray(sysd.A, dtype=float), np.asarray(sysd.B, dtype=float)
    n = bd.shape[0]
    try:
        k, s, _ = control.dlqr(ad, bd, q, r)
    except (ValueError, np.linalg.LinAlgError) as err:
        raise ParameterError(
            f"{owner}: no LQR (so no default QN, no fallback) for this model: {err}"
        ) from None
    qn = np.asarray(s, dtype=float) if QN is None else _terminal_weight(owner, QN, n)
    state_names = port_names(system, "states")
    lo_u, hi_u = _bounds(owner, "u", u_min, u_max, port_names(system, "inputs"))
    lo_x, hi_x = _bounds(owner, "x", x_min, x_max, state_names)
    qp = mpc_package.build_qp(
        ad,
        bd,
        q,
        r,
        qn,
        np.asarray(k),
        int(horizon),
        lo_u,
        hi_u,
        lo_x,
        hi_x,
        soft=soft_state,
        slack_weight=slack_weight,
    )
    ports = state_names if states is None else tuple(states)
    if len(ports) != n or len(set(ports)) != n or not all(isinstance(v, str) and v for v in ports):
        raise ParameterError(f"{owner}: states must be {n} distinct non-empty port names, got {states!r}")
    return mpc_package.MpcController(
        qp,
        np.asarray(k),
        lo_u,
        hi_u,
        lo_x,
        hi_x,
        float(dt),
        states=ports,
        inputs=port_names(system, "inputs"),
        settings=mpc_package.solver.settings_with(solver_settings),
        name=name,
    )


def _terminal_weight(owner: str, qn_in: Any, n: int) -> np.ndarray:
    qn = np.array(qn_in, dtype=float)
    if qn.shape == (n,):
        qn = np.diag(qn)
    if qn.shape != (n, n) or not np.isfinite(qn).all() or not _symmetric_psd(qn):
        raise ParameterError(
            f"{owner}: QN must be a finite symmetric positive semidefinite {n}x{n} matrix or {n} "
            f"diagonal weights, got {qn_in!r}"
        )
    return qn


def _bounds(
    owner: str, kind: str, lower: Any, upper: Any, names: Sequence[str]
) -> tuple[np.ndarray, np.ndarray]:
    """(lower, upper) per state or input: from a number, a sequence, a name -> bound mapping or None."""
    out = []
    for side, value, default in (("min", lower, -math.inf), ("max", upper, math.inf)):
        key = f"{kind}_{side}"
        bound = np.full(len(names), default)
        if isinstance(value, Mapping):
            unknown = sorted(set(value) - set(names))
            if unknown:
                raise ParameterError(f"{owner}: {key} names {unknown[0]!r}, not one of {list(names)}")
            for i, label in enumerate(names):
                bound[i] = value.get(label, default)
        elif value is not None:
            given = np.array(value, dtype=float).reshape(-1)
            if given.size == 1 and kind == "u":
                given = np.repeat(given, len(names))
            if given.size != len(names):
                raise ParameterError(
                    f"{owner}: {key} = {value!r} is invalid: expected {len(names)} bounds, one per "
                    f"{'input' if kind == 'u' else 'state'} {list(names)}"
                )
            bound = given
        if np.isnan(bound).any():
            raise ParameterError(f"{owner}: {key} = {value!r} is invalid: nan is not a bound")
        out.append(bound.astype(float))
    lo, hi = out
    if (lo == math.inf).any() or (hi == -math.inf).any():
        i = int(np.flatnonzero((lo == math.inf) | (hi == -math.inf))[0])
        raise ParameterError(
            f"{owner}: the bounds on {names[i]!r} ({lo[i]:g}, {hi[i]:g}) admit no value: a lower bound of "
            "+inf or an upper bound of -inf"
        )
    if (lo > hi).any():
        i = int(np.flatnonzero(lo > hi)[0])
        raise ParameterError(f"{owner}: {kind}_min > {kind}_max for {names[i]!r} ({lo[i]:g} > {hi[i]:g})")
    return lo, hi


def _linear_system(owner: str, target: Designable, *, continuous: bool) -> control.StateSpace:
    """The system designed on: `target` itself, or the cart-pole's linearize(params)."""
    if isinstance(target, control.StateSpace):
        if continuous and not control.isctime(target, strict=True):
            raise ParameterError(
                f"{owner}: expected a continuous-time system, got one with dt = {target.dt!r}"
            )
        if target.dt is True:
            raise ParameterError(f"{owner}: the system is discrete with an unspecified dt; give it its dt")
        return target
    if isinstance(target, control.LTI):
        raise ParameterError(
            f"{owner}: expected a control.StateSpace, got {type(target).__name__} (control.ss(...))"
        )
    return models.linearize(_cartpole_params(owner, target))


def _cartpole_params(owner: str, target: Any) -> models.CartPoleParams:
    """The cart-pole's parameters of `target`; another plant is told to pass its linear model."""
    if isinstance(target, _core.Plant) and not isinstance(target, _core.CartPoleBase):
        raise ParameterError(
            f"{owner}: a {type(target).__name__} is not the cart-pole; design on its linear model: "
            f"design.{owner}(models.linearize_plant(plant), ...)"
        )
    return models.params_of(target)


def _nbar(sys: control.StateSpace, dc_gain: Any) -> float:
    """-1 / dc_gain(C_r) for the first output's row C_r; nan if there is no single input or output."""
    b, c = np.asarray(sys.B), np.asarray(sys.C)
    if b.shape[1] != 1 or c.shape[0] == 0:
        return math.nan
    with np.errstate(all="ignore"):
        gain = float(np.asarray(dc_gain(c[:1])).item())
    return -1.0 / gain if gain != 0.0 and math.isfinite(gain) else math.nan


def _lqr_design(
    sys: control.StateSpace, k: Any, nbar: float, s: Any, poles: Any, dt: float | None
) -> LqrDesign:
    gains = np.asarray(k)
    return LqrDesign(
        K=gains.reshape(-1) if gains.shape[0] == 1 else gains,
        nbar=nbar,
        closed_loop_poles=np.asarray(poles),
        S=np.asarray(s),
        discrete=dt is not None,
        dt=dt,
        states=port_names(sys, "states"),
        inputs=port_names(sys, "inputs"),
    )


def _weights(owner: str, q_in: Any, r_in: Any, target: Designable) -> tuple[np.ndarray, np.ndarray]:
    """Q and R checked against the system's sizes; Q defaults to the identity for a system,
    to the Control Tutorials' weights for the cart-pole."""
    sys = _linear_system(owner, target, continuous=False)
    n, m = np.asarray(sys.B).shape
    q: np.ndarray
    if q_in is None:
        q = np.eye(n) if isinstance(target, control.StateSpace) else DEFAULT_Q.copy()
    else:
        q = np.array(q_in, dtype=float)
    if q.shape == (n,):
        q = np.diag(q)
    if q.shape != (n, n) or not np.isfinite(q).all():
        raise ParameterError(
            f"{owner}: Q must be a finite {n}x{n} matrix or {n} diagonal weights, got shape {np.shape(q_in)}"
        )
    if not _symmetric_psd(q):
        raise ParameterError(f"{owner}: Q must be symmetric positive semidefinite, got {q.tolist()}")
    r = np.array(r_in, dtype=float)
    if r.size == m and r.ndim <= 1:
        r = np.diag(r.reshape(-1))
    if (
        r.shape != (m, m)
        or not np.isfinite(r).all()
        or not _symmetric_psd(r)
        or np.linalg.eigvalsh(r).min() <= 0
    ):
        expected = (
            "one finite weight > 0" if m == 1 else f"{m} weights > 0 or an {m}x{m} positive definite matrix"
        )
        raise ParameterError(f"{owner}: R = {r_in!r} is invalid: expected {expected}")
    return q, r


# ---------------------------------------------------------------------------------------------
# Observer: the full state from the measured outputs (the cart-pole: x and phi)
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class ObserverDesign:
    """A discrete predictor observer x_hat[k+1] = A_d x_hat + B_d u + L_d (y - C x_hat), y = (x, phi).

    As a block (``bb.blocks.StateSpace``): state x_hat, inputs (force, x,
    phi), outputs the four estimates; A = A_d - L_d C, B = [B_d, L_d],
    C = I, D = 0 (no direct feedthrough, so a state feedback on the estimates
    closes no algebraic loop). Designed on a system with n states, m inputs
    and p outputs: inputs (its inputs, then its outputs), outputs the n
    estimates, L n x p.

    Attributes:
        L: the continuous gain (4x2): eig(A - L C) = ``poles``.
        Ld: the discrete gain (4x2) the block uses.
        poles: continuous observer poles (rad/s).
        discrete_poles: eig(A_d - L_d C).
        A, B, C, D: the block's matrices (4x4, 4x3, 4x4, 4x3; n x n, n x (m+p), n x n, n x (m+p)).
        dt: sample time, s. inputs, outputs, name: the block's port names and name.
        method: "place" or "kalman".
    """

    L: np.ndarray
    Ld: np.ndarray
    poles: np.ndarray
    discrete_poles: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt: float
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    name: str
    method: str

    def block(self, x0: Sequence[float] | None = None, **kwargs: Any) -> Any:
        """``bb.blocks.StateSpace`` of this observer; x0: the initial estimate (default zeros)."""
        options = {
            "x0": None if x0 is None else [float(v) for v in x0],
            "sample_time": self.dt,
            "name": self.name,
            **kwargs,
        }
        return blocks.StateSpace(
            self.A.tolist(),
            self.B.tolist(),
            self.C.tolist(),
            self.D.tolist(),
            inputs=list(self.inputs),
            outputs=list(self.outputs),
            **options,
        )


def observer(
    params: Designable = None,
    *,
    poles: Sequence[complex] | None = None,
    kalman: tuple[Any, Any] | None = None,
    dt: float = 1e-3,
    name: str = "observer",
    outputs: Sequence[str] | None = None,
) -> ObserverDesign:
    """An observer of the state from the measured outputs (see :class:`ObserverDesign`):
    on the cart-pole, of (x, x_dot, phi, phi_dot) from x and phi; on a continuous
    ``control.StateSpace``, of its states from its outputs (C) and inputs.

    Pole placement (the default): continuous poles ``poles`` (n, Re < 0,
    complex ones in conjugate pairs, none repeated more often than there are
    outputs); default: 4x and 6x the real parts of the default LQR's
    closed-loop poles (:func:`lqr` with its default Q), i.e. 4-6 times faster
    than the loop they serve (about -19, -29, -34, -51 rad/s for the default
    cart-pole). L by control.place on (A, C); L_d by control.place on
    (A_d, C) with the poles mapped to exp(p dt), so the estimation error
    decays as designed, sample by sample.

    Kalman (``kalman=(Qn, Rn)``): steady-state gains. Qn is the process-noise
    intensity, m x m (noise on the inputs, G = B; the cart-pole: 1x1, on the
    force) or n x n (on each state, G = I); Rn the p x p intensity of the
    sensor noise (the cart-pole: 2x2, x and phi). L by control.lqe; L_d by
    control.dlqe on the discretized model with the usual sampled
    covariances Qn dt and Rn / dt.

    Args:
        params: a continuous ``control.StateSpace``, or CartPoleParams, a
            bb.CartPole, or None (the cart-pole's defaults).
        dt: the observer's sample time, s (> 0).
        name, outputs: the block's name and its n output port names (default:
            each state's name + "_hat", "x_hat", ... so they do not collide
            with the plant's in logs).
    """
    _check_positive("observer", dt=dt)
    if poles is not None and kalman is not None:
        raise ParameterError("observer: give poles or kalman, not both")
    sys = _linear_system("observer", params, continuous=True)
    states = port_names(sys, "states")
    out_names = _port_names(tuple(f"{s}_hat" for s in states) if outputs is None else outputs, len(states))
    if not isinstance(name, str) or not name:
        raise ParameterError(f"observer: name must be a non-empty string, got {name!r}")
    a, b, c = (np.asarray(m) for m in (sys.A, sys.B, sys.C))
    sysd = control.sample_system(sys, dt, method="zoh")
    ad, bd = np.asarray(sysd.A), np.asarray(sysd.B)
    if kalman is None:
        want = _observer_poles(params, poles, len(states))
        gain = _place(a, c, want, "poles")
        gain_d = _place(ad, c, np.exp(want * dt), "poles (mapped to exp(p dt))")
        method = "place"
    else:
        gain, gain_d = _kalman(a, b, c, ad, kalman, dt)
        method = "kalman"
    return ObserverDesign(
        L=gain,
        Ld=gain_d,
        poles=np.linalg.eigvals(a - gain @ c),
        discrete_poles=np.linalg.eigvals(ad - gain_d @ c),
        A=ad - gain_d @ c,
        B=np.hstack([bd, gain_d]),
        C=np.eye(len(states)),
        D=np.zeros((len(states), b.shape[1] + c.shape[0])),
        dt=float(dt),
        inputs=(*port_names(sys, "inputs"), *port_names(sys, "outputs")),
        outputs=out_names,
        name=name,
        method=method,
    )


def _observer_poles(params: Designable, poles: Sequence[complex] | None, n: int) -> np.ndarray:
    if poles is None:
        # sorted, a conjugate pair's two equal real parts are neighbours: 4x and 6x them keeps
        # the observer poles real and distinct
        sigma = np.sort(lqr(params).closed_loop_poles.real)
        return (sigma * np.resize([4.0, 6.0], n)).astype(complex)
    want = np.asarray(poles, dtype=complex).reshape(-1)
    if want.size != n or not np.isfinite(want).all() or not np.all(want.real < 0.0):
        raise ParameterError(f"observer: poles = {poles!r} is invalid: expected {n} finite poles with Re < 0")
    if not np.allclose(np.sort_complex(want), np.sort_complex(want.conj())):
        raise ParameterError(f"observer: poles = {poles!r}: complex poles must come in conjugate pairs")
    return want


def _place(a: np.ndarray, c: np.ndarray, poles: np.ndarray, what: str) -> np.ndarray:
    """Observer gain by duality: place(A^T, C^T, poles)^T."""
    try:
        return np.asarray(control.place(a.T, c.T, poles)).T
    except ValueError as err:  # e.g. a pole repeated more often than there are outputs
        raise ParameterError(f"observer: cannot place {what} {np.round(poles, 6).tolist()}: {err}") from err


def _kalman(
    a: np.ndarray, b: np.ndarray, c: np.ndarray, ad: np.ndarray, kalman: tuple[Any, Any], dt: float
) -> tuple[np.ndarray, np.ndarray]:
    try:
        qn_in, rn_in = kalman
    except (TypeError, ValueError) as err:
        raise ParameterError(f"observer: kalman must be a pair (Qn, Rn), got {kalman!r}") from err
    n, m, p = a.shape[0], b.shape[1], c.shape[0]
    qn, rn = np.array(qn_in, dtype=float), np.array(rn_in, dtype=float)
    if m != n and qn.size == m * m:  # noise on the inputs (the cart-pole: the force): G = B
        qn = qn.reshape(m, m)
        if not (np.isfinite(qn).all() and _symmetric_psd(qn)):
            raise ParameterError(
                f"observer: kalman Qn = {qn_in!r} must be >= 0 (symmetric positive semidefinite)"
            )
        qn = b @ qn @ b.T
    elif qn.shape != (n, n):
        raise ParameterError(
            f"observer: kalman Qn must be {m}x{m} (input noise) or {n}x{n} (state noise), "
            f"got shape {qn.shape}"
        )
    if rn.shape != (p, p):
        raise ParameterError(
            f"observer: kalman Rn must be {p}x{p} (the measured outputs' noise), got shape {rn.shape}"
        )
    for label, m in (("Qn", qn), ("Rn", rn)):
        if not (np.isfinite(m).all() and _symmetric_psd(m)):
            raise ParameterError(f"observer: kalman {label} must be symmetric positive semidefinite")
    if np.linalg.eigvalsh(rn).min() <= 0.0:
        raise ParameterError("observer: kalman Rn must be positive definite")
    # python-control wants exactly symmetric matrices (G Q G^T rounds asymmetrically): noise on
    # the states with G = I and the symmetrized covariance, the same filter.
    qn, rn, g = (qn + qn.T) / 2, (rn + rn.T) / 2, np.eye(n)
    gain = np.asarray(control.lqe(a, g, c, qn, rn)[0])
    # w held over a sample adds about Qn dt of covariance; v averaged over one, Rn / dt
    gain_d = np.asarray(control.dlqe(ad, g, c, qn * dt, rn / dt)[0])
    return gain, gain_d


def _port_names(names: Sequence[str], n: int) -> tuple[str, ...]:
    out = tuple(names) if not isinstance(names, str) else (names,)
    if len(out) != n or len(set(out)) != n or not all(isinstance(v, str) and v for v in out):
        raise ParameterError(f"observer: outputs must be {n} distinct non-empty names, got {names!r}")
    return out


# ---------------------------------------------------------------------------------------------
# argument checks
# ---------------------------------------------------------------------------------------------


def _symmetric_psd(m: np.ndarray) -> bool:
    """Symmetric and positive semidefinite, up to round-off."""
    return bool(np.allclose(m, m.T) and np.linalg.eigvalsh(m).min() >= -1e-9 * max(1.0, np.abs(m).max()))


def _is_number(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)


def _check_positive(owner: str, **values: float) -> None:
    for key, value in values.items():
        if not (_is_number(value) and value > 0):
            raise ParameterError(f"{owner}: {key} = {value!r} is invalid: expected a finite value > 0")


def _check_at(owner: str, at: object) -> None:
    if at not in DISTURBANCE_INPUTS:
        raise ParameterError(f"{owner}: at = {at!r} is invalid: expected 'cart' or 'tip'")


def _check_gains(**gains: float) -> None:
    for key, value in gains.items():
        if not _is_number(value):
            raise ParameterError(f"pid_metrics: {key} = {value!r} is invalid: expected a finite number")
