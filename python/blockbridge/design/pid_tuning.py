"""PID on P_pend (force -> phi): the Control Tutorials' "Inverted Pendulum: PID Controller
Design", and a PID on any single-input system; tuned to goals (``tune_pid``)."""

from __future__ import annotations

import dataclasses
import itertools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import control
import numpy as np

from .. import _core, blocks, closed_loop, models, siso_loop
from .._core import ParameterError
from ..closed_loop import PidGains
from ..margins import LoopMargins, loop_margins
from ..models import ParamsLike
from ..settling import settling_time
from ..siso_loop import SisoPlant
from .generated import GeneratesC
from .targets import (
    DEFAULT_SETTLE_BAND,
    RESPONSE_DT,
    SYSTEM_DISTURBANCE,
    Designable,
    cartpole_params,
    check_at,
    check_gains,
    check_positive,
    check_upright,
    is_cartpole,
    is_number,
    linear_system,
    operating_offsets,
)

if TYPE_CHECKING:
    from ..operating_point import OperatingPoint

# ---------------------------------------------------------------------------------------------
# PID on P_pend (force -> phi), the Control Tutorials' "Inverted Pendulum: PID Controller Design"
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class PidDesign(GeneratesC):
    """A PID on phi and how the CTMS loop T = P_pend / (1 + P_pend C) behaves with it.

    C(s) = kp + ki/s + kd n s/(s + n), the form of ``bb.blocks.PID``; the
    disturbance is an impulse of ``impulse`` N*s at ``disturbance_at``: on the cart (the
    Control Tutorials' disturbance) or at the pendulum tip (the case study's).
    Designed on a system (a ``control.StateSpace``, or a plant linearized at ``at``), "phi"
    stands for its measured output y and "force" for its input u: ``peak_phi`` is max |y|,
    ``peak_force`` max |u|, ``settling_time`` that of y, ``disturbance_at`` is "input"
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
        impulse, disturbance_at, settle_band: the disturbance (N*s, "cart", "tip" or "input")
            and band (rad) used.
        at: the operating point designed at (None: the system's origin, the cart-pole's
            upright); the block's setpoint is the measured output's value there and its
            output offset the input there, u = u* + PID(y* - y).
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
    disturbance_at: str
    settle_band: float

    measured: str = "phi"
    actuated: str = "force"
    at: OperatingPoint | None = None

    @property
    def setpoint(self) -> float:
        """The block's setpoint: the measured output's value at the operating point (0 without one)."""
        return 0.0 if self.at is None else float(self.at.x.get(self.measured, 0.0))

    @property
    def u_op(self) -> float:
        """The input at the operating point, u*, the block's output offset (0 without one)."""
        return 0.0 if self.at is None else float(self.at.u.get(self.actuated, 0.0))

    def disturbance(self) -> str:
        """The disturbance designed for, in words."""
        if self.disturbance_at == SYSTEM_DISTURBANCE:
            return f"an impulse of {self.impulse:g} at the input {self.actuated!r}"
        where = "pendulum tip" if self.disturbance_at == "tip" else "cart"
        return f"a {self.impulse:g} N*s impulse at the {where}"

    def block(self, **kwargs: Any) -> _core.PID:
        """``bb.blocks.PID`` with these gains, reading the measured output and writing the input
        designed for, about the operating point when designed at one; kwargs (u_min,
        sample_time, name, input, output, setpoint, ...) pass through."""
        ports: dict[str, Any] = {"input": self.measured, "output": self.actuated}
        if self.at is not None:
            ports["setpoint"], ports["u_offset"] = self.setpoint, self.u_op
        ports.update(kwargs)
        return blocks.PID(kp=self.kp, ki=self.ki, kd=self.kd, n=self.n, **ports)



@dataclass(frozen=True)
class _PidPlant:
    """What the PID tuner needs of what it designs for: the cart-pole's CTMS loop
    (``params``) or a system's single-input loop (``siso``)."""

    params: models.CartPoleParams | None = None
    siso: SisoPlant | None = None

    @classmethod
    def of(cls, owner: str, target: Designable, output: str | None, at: OperatingPoint | None) -> _PidPlant:
        if not is_cartpole(target):  # a system, or a plant linearized at its operating point
            system = linear_system(owner, target, continuous=True, at=at)
            if at is not None:
                operating_offsets(owner, system, at)  # names what does not match
            try:
                return cls(siso=SisoPlant.of(system, output))
            except ParameterError as err:
                raise ParameterError(f"{owner}: {err}") from None
        if output is not None:
            raise ParameterError(f"{owner}: output= is for a system; the cart-pole's PID measures phi")
        check_upright(owner, at)
        return cls(params=cartpole_params(owner, target))

    @property
    def ports(self) -> tuple[str, str]:
        """(measured output, actuated input)."""
        return ("phi", "force") if self.siso is None else (self.siso.output, self.siso.input)

    def default_at(self) -> str:
        return "cart" if self.siso is None else SYSTEM_DISTURBANCE

    def check_at(self, owner: str, disturbance_at: object) -> None:
        if self.siso is None:
            check_at(owner, disturbance_at)
        elif disturbance_at != SYSTEM_DISTURBANCE:
            raise ParameterError(
                f"{owner}: disturbance = {disturbance_at!r} is invalid for a system: its disturbance "
                f"enters at its input ({SYSTEM_DISTURBANCE!r})"
            )

    def transfer(self, lpf_hz: float) -> control.TransferFunction:
        return _pendulum(self.params, lpf_hz) if self.siso is None else self.siso.transfer(lpf_hz)

    def response(
        self, gains: PidGains, lpf_hz: float, impulse: float, disturbance_at: str, t: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(y, controller u, x) of the impulse response; x is nan for a system."""
        if self.siso is None:
            r = closed_loop.impulse_response(
                closed_loop.closed_loop(self.params, gains, lpf_hz=lpf_hz), impulse, disturbance_at, t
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
    disturbance: str | None = None,
    settle_band: float = DEFAULT_SETTLE_BAND,
    horizon: float = 10.0,
    lpf_hz: float = 0.0,
    output: str | None = None,
    at: OperatingPoint | None = None,
) -> PidDesign:
    """Evaluates given PID gains on the CTMS loop, or a system's loop (see :class:`PidDesign`).

    Args:
        params: a ``control.StateSpace`` with one input (the PID's u), any plant with one
            input (linearized at ``at``), or CartPoleParams, a bb.CartPole, or None (the
            cart-pole's defaults).
        kp, ki, kd: the gains; n: derivative filter coefficient, rad/s.
        impulse: the disturbance impulse, N*s (> 0; the response scales with it).
        disturbance: where it strikes: on the cart-pole "cart" (the Control Tutorials',
            the default) or "tip" (of the pendulum); on a system "input" (the default).
        settle_band: |phi| (|y|) band for the settling time, rad (> 0).
        horizon: simulated time, s, on a 1 ms grid.
        lpf_hz: the cutoff of a first-order low-pass between the PID and the
            plant (the case study's actuator filter), Hz; 0 = none.
        output: a system's measured output y (default: its only output).
        at: the operating point (``plant.equilibrium(...)``): linearized there; the block
            holds the measured output at its value there, from the input there.
    """
    plant = _PidPlant.of("pid_metrics", params, output, at)
    disturbance_at = plant.default_at() if disturbance is None else disturbance
    check_gains(kp=kp, ki=ki, kd=kd)
    check_positive("pid_metrics", n=n, impulse=impulse, settle_band=settle_band, horizon=horizon)
    plant.check_at("pid_metrics", disturbance_at)
    loop = control.minreal(plant.transfer(lpf_hz) * _pid_tf(kp, ki, kd, n), verbose=False)
    t = time_grid(horizon, RESPONSE_DT)
    found = _design(plant, loop, t, PidGains(kp, ki, kd, n), lpf_hz, impulse, disturbance_at, settle_band)
    return found if at is None else dataclasses.replace(found, at=at)


def tune_pid(
    params: Designable = None,
    *,
    peak_phi: float = 0.05,
    settling_time: float = 5.0,
    impulse: float = 1.0,
    disturbance: str | None = None,
    output: str | None = None,
    n: float = 100.0,
    settle_band: float = DEFAULT_SETTLE_BAND,
    gain_margin_db: float = 6.0,
    phase_margin_deg: float = 30.0,
    horizon: float = 10.0,
    lpf_hz: float = 0.0,
    at: OperatingPoint | None = None,
) -> PidDesign:
    """PID gains from design goals, like Simulink's PID Tuner (defaults: the CTMS goals).

    Finds kp, ki, kd such that the CTMS loop is stable, stays stable when the
    loop gain is scaled anywhere in [1/g, g] (g = 10^(gain_margin_db/20): the
    loop is conditionally stable, so margin is needed both ways), has at
    least ``phase_margin_deg`` of phase margin (room for the block's sampling
    delay and derivative discretization, which the continuous loop lacks), and after
    an ``impulse`` N*s kick at ``disturbance`` ("cart" or "tip": design for the disturbance the
    run applies) peak |phi| <= peak_phi and settling_time (band
    ``settle_band``) <= settling_time. Among those it returns the one asking
    the least peak force of the actuator. ``lpf_hz`` > 0 puts the actuator's
    first-order low-pass into the loop, so the gains allow for its lag.

    ``params`` may be any ``control.StateSpace`` with one input, or any plant with one
    input linearized at ``at`` (an operating point, ``plant.equilibrium(...)``): the PID
    measures its output ``output`` (default: its only one) and drives its
    input; ``peak_phi`` and ``settle_band`` then bound that output, and the
    impulse enters at the input (``disturbance = "input"``, the default there). Designed at
    ``at``, the block holds the output at its value there, from the input there.

    The search is deterministic: a log grid (kp 1..3162, ki and kd 0.1..316,
    half-decade steps), then three rounds of a 3x3x3 grid around the best,
    halving the step each round.

    Raises:
        ValueError (bb.ParameterError): naming the goal(s) no gains met, with
            the closest gains found and what they reach.
    """
    plant = _PidPlant.of("tune_pid", params, output, at)
    disturbance_at = plant.default_at() if disturbance is None else disturbance
    check_positive(
        "tune_pid",
        peak_phi=peak_phi,
        settling_time=settling_time,
        impulse=impulse,
        n=n,
        settle_band=settle_band,
        horizon=horizon,
    )
    plant.check_at("tune_pid", disturbance_at)
    if not (is_number(gain_margin_db) and gain_margin_db >= 0.0):
        raise ParameterError(f"tune_pid: gain_margin_db = {gain_margin_db!r} is invalid: expected >= 0 dB")
    if not (is_number(phase_margin_deg) and 0.0 <= phase_margin_deg < 90.0):
        raise ParameterError(f"tune_pid: phase_margin_deg = {phase_margin_deg!r} is invalid: expected 0..90")
    pend = plant.transfer(lpf_hz)
    # The search runs on a 2 ms grid (the response costs its length); the result is
    # re-evaluated on the 1 ms grid and must meet the goals there too.
    t_search = time_grid(horizon, 2 * RESPONSE_DT)
    scales = np.geomspace(10 ** (-gain_margin_db / 20), 10 ** (gain_margin_db / 20), 5)
    goals = {"peak_phi": peak_phi, "settling_time": settling_time}
    margins = (scales, phase_margin_deg)
    cache: dict[tuple[float, ...], tuple[tuple[int, float], PidDesign | None]] = {}

    def score(logs: tuple[float, ...]) -> tuple[int, float]:
        key = tuple(round(v, 9) for v in logs)
        if key not in cache:
            gains = 10.0 ** np.array(key)
            cache[key] = _score(
                plant,
                pend,
                t_search,
                gains,
                (n, lpf_hz, impulse, disturbance_at, settle_band),
                margins,
                goals,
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
        disturbance=disturbance_at,
        settle_band=settle_band,
        horizon=horizon,
        lpf_hz=lpf_hz,
        at=at,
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
    n, lpf_hz, impulse, disturbance_at, settle_band = case
    kp, ki, kd = (float(g) for g in gains)
    loop = control.minreal(pend * _pid_tf(kp, ki, kd, n), verbose=False)
    scales, phase_margin = margins
    robust = all(all_stable(_loop_poles(scale * loop)) for scale in scales)
    if not robust or _phase_margin(loop) < phase_margin:
        return (2, math.inf), None
    found = _design(plant, loop, t, PidGains(kp, ki, kd, n), lpf_hz, impulse, disturbance_at, settle_band)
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


def all_stable(poles: np.ndarray) -> bool:
    return bool(np.all(poles.real < 0.0))


def _design(
    plant: _PidPlant,
    loop: control.TransferFunction,
    t: np.ndarray,
    gains: PidGains,
    lpf_hz: float,
    impulse: float,
    disturbance_at: str,
    settle_band: float,
) -> PidDesign:
    """The angle-only loop's metrics: poles of ``loop`` (P_pend C, origin pairs cancelled), margins
    at the actuator, and the response to the impulse on the full linear plant."""
    poles = _loop_poles(loop)
    stable = all_stable(poles)
    y, controller_u, x = plant.response(gains, lpf_hz, impulse, disturbance_at, t)
    measured, actuated = plant.ports
    return PidDesign(
        kp=gains.kp,
        ki=gains.ki,
        kd=gains.kd,
        n=gains.n,
        closed_loop_poles=poles,
        stable=stable,
        margins=loop_margins(plant.actuator(gains, lpf_hz)),
        peak_phi=peak(y),
        settling_time=settling_time(t, y, settle_band) if stable else math.inf,
        peak_force=peak(controller_u),
        peak_x=peak(x) if plant.siso is None else math.nan,
        impulse=float(impulse),
        disturbance_at=disturbance_at,
        settle_band=float(settle_band),
        measured=measured,
        actuated=actuated,
    )


def peak(signal: np.ndarray) -> float:
    return float(np.nanmax(np.abs(signal))) if np.isfinite(signal).any() else math.inf


def _phase_margin(loop: control.TransferFunction) -> float:
    return loop_margins(loop).phase_deg


def time_grid(horizon: float, step: float) -> np.ndarray:
    return np.arange(round(horizon / step) + 1) * step
