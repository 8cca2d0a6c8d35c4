"""The cascade: an outer PID on one measured state making the reference of an inner PID on
another; the cart-pole's position loop around its angle PID, so the cart stays on a finite
track, and the same on any single-input plant of two degrees of freedom (``tune_cascade``)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, cast

import control
import numpy as np

from .. import _core, blocks, closed_loop, siso_loop
from .._core import ParameterError
from ..closed_loop import PidGains
from ..codegen import Composition
from ..linearization import port_names
from ..margins import LoopMargins, loop_margins
from ..models import ParamsLike
from ..settling import settling_time
from .generated import GeneratesC
from .pid_tuning import all_stable, peak, time_grid
from .state_feedback import lqr
from .targets import (
    DEFAULT_SETTLE_BAND,
    RESPONSE_DT,
    SYSTEM_DISTURBANCE,
    Designable,
    check_at,
    check_operating_point,
    check_positive,
    check_upright,
    is_plant,
    linear_system,
    operating_offsets,
)

if TYPE_CHECKING:
    from ..operating_point import OperatingPoint

# ---------------------------------------------------------------------------------------------
# Cascade: an outer position loop around the angle PID, so the cart stays on a finite track
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class CascadeDesign(GeneratesC):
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
            ``disturbance_at``, in rad, m, N (applied) and s (until |phi| < settle_band).
        impulse, disturbance_at: the disturbance designed for (N*s; "cart", "tip", or "input"
            on a plant).
        force_limit, track_limit: the rig's, designed against (N, m).
        outer_output, inner_output, actuated: the states the loops measure and the input they
            drive (the cart-pole's x, phi and force).
        setpoint, u_op: the outer state's value and the input at the operating point: the
            outer PID's setpoint and the inner PID's output offset (0 without one).
        at: the operating point designed at (None: the cart-pole's upright at x = 0).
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
    disturbance_at: str
    settle_band: float
    force_limit: float
    track_limit: float

    # designed on a plant: the outer and inner loops' measured states, the input they drive,
    # and the outer state's value at the operating point (the outer PID's setpoint)
    outer_output: str = "x"
    inner_output: str = "phi"
    actuated: str = "force"
    setpoint: float = 0.0
    u_op: float = 0.0
    at: OperatingPoint | None = None

    def disturbance(self) -> str:
        """The disturbance designed for, in words."""
        if self.disturbance_at == SYSTEM_DISTURBANCE:
            return f"an impulse of {self.impulse:g} at the input {self.actuated!r}"
        where = "pendulum tip" if self.disturbance_at == "tip" else "cart"
        return f"a {self.impulse:g} N*s impulse at the {where}"

    def blocks(
        self, *, u_min: float = -math.inf, u_max: float = math.inf, sample_time: float | None = None
    ) -> tuple[_core.PID, _core.PID]:
        """(outer, inner) ``bb.blocks.PID``: the outer reads "x" (a plant's outer state) and writes
        "phi_ref"; the inner reads "phi" (the inner state) and "setpoint" (wire phi_ref to it)
        and writes "force" (the plant's input) within [u_min, u_max], from u* (``u_op``) at the
        operating point."""
        o, i = self.outer, self.inner
        outer = blocks.PID(
            kp=o.kp,
            ki=o.ki,
            kd=o.kd,
            n=o.n,
            setpoint=self.setpoint,
            input=self.outer_output,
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
            input=self.inner_output,
            output=self.actuated,
            u_offset=self.u_op,
        )
        return outer, inner


    def controller(self, **options: Any) -> Composition:
        """The two PIDs, the position loop's phi_ref wired to the angle loop's setpoint."""
        outer, inner = self.blocks(**options)
        return Composition([outer, inner], [(outer.output("phi_ref"), inner.input("setpoint"))])


def cascade_metrics(
    params: Designable,
    outer: PidGains,
    inner: PidGains,
    *,
    impulse: float,
    disturbance: str | None = None,
    lpf_hz: float = 0.0,
    settle_band: float = DEFAULT_SETTLE_BAND,
    horizon: float = 10.0,
    force_limit: float = math.inf,
    track_limit: float = math.inf,
    q_x: float = math.nan,
    step: float = RESPONSE_DT,
    outer_output: str | None = None,
    inner_output: str | None = None,
    at: OperatingPoint | None = None,
) -> CascadeDesign:
    """Evaluates given cascade gains on the linear loop (see :class:`CascadeDesign`): the
    response on a grid of ``step`` s over ``horizon`` s; the limits are only recorded.

    ``disturbance``: where the impulse strikes on the cart-pole, "tip" (the default) or
    "cart"; ``at``: the operating point (on the cart-pole the upright, the cart at any x).
    On a plant (see ``tune_cascade``): ``outer_output`` and ``inner_output`` the states the
    loops measure; the impulse enters at its input."""
    check_positive("cascade_metrics", impulse=impulse, settle_band=settle_band, horizon=horizon)
    if at is not None:
        check_operating_point("cascade_metrics", at)
    if is_plant(params):
        _check_system_disturbance("cascade_metrics", disturbance)
        target = _CascadeTarget.of("cascade_metrics", params, at, outer_output, inner_output)
        return target.metrics(
            outer,
            inner,
            impulse=impulse,
            lpf_hz=lpf_hz,
            settle_band=settle_band,
            horizon=horizon,
            limits=(force_limit, track_limit),
            q_x=q_x,
            step=step,
        )
    if outer_output is not None or inner_output is not None:
        raise ParameterError(
            "cascade_metrics: outer_output and inner_output name a plant's states; the cart-pole's "
            "are x and phi"
        )
    where = "tip" if disturbance is None else disturbance
    check_at("cascade_metrics", where)
    check_upright("cascade_metrics", at)
    cartpole = cast(ParamsLike, params)
    loop = closed_loop.closed_loop(cartpole, inner, outer, lpf_hz=lpf_hz)
    poles = closed_loop.poles(loop)
    stable = all_stable(poles)
    t = time_grid(horizon, step)
    r = closed_loop.impulse_response(loop, impulse, where, t)
    return CascadeDesign(
        outer=outer,
        inner=inner,
        q_x=float(q_x),
        closed_loop_poles=poles,
        stable=stable,
        margins=loop_margins(closed_loop.actuator_loop(cartpole, inner, outer, lpf_hz=lpf_hz)),
        peak_phi=peak(r.phi),
        peak_x=peak(r.x),
        peak_force=peak(r.force),
        settling_time=settling_time(t, r.phi, settle_band) if stable else math.inf,
        impulse=float(impulse),
        disturbance_at=where,
        settle_band=float(settle_band),
        force_limit=float(force_limit),
        track_limit=float(track_limit),
        setpoint=0.0 if at is None else float(at.x.get("x", 0.0)),
        u_op=0.0 if at is None else float(at.u.get("force", 0.0)),
        at=at,
    )


def _check_system_disturbance(owner: str, disturbance: str | None) -> None:
    """On a plant the cascade's impulse enters at its input ("input", the default)."""
    if disturbance not in (None, SYSTEM_DISTURBANCE):
        raise ParameterError(
            f"{owner}: disturbance = {disturbance!r} is invalid on a plant: its impulse enters at its "
            f"input ({SYSTEM_DISTURBANCE!r})"
        )


@dataclass(frozen=True)
class _CascadeTarget:
    """A plant's cascade: its linear model at the operating point, the outer and inner states
    and their rates (the LQR's gains on the four states make the two PIDs)."""

    plant: siso_loop.CascadePlant
    system: control.StateSpace
    indices: tuple[int, int, int, int]  # outer, outer rate, inner, inner rate
    setpoint: float
    u_op: float
    at: OperatingPoint

    @classmethod
    def of(
        cls, owner: str, target: Any, at: OperatingPoint | None, outer: str | None, inner: str | None
    ) -> _CascadeTarget:
        if outer is None or inner is None:
            raise ParameterError(
                f"{owner}: on a plant, name the states the loops measure: outer=..., inner=... "
                f"(of {list(target.state_names)})"
            )
        system = linear_system(owner, target, continuous=True, at=at)  # at: required on a plant
        assert at is not None
        x_op, u_op = operating_offsets(owner, system, at)  # type: ignore[misc]
        try:
            plant = siso_loop.CascadePlant.of(system, outer, inner)
        except ParameterError as err:
            raise ParameterError(f"{owner}: {err}") from None
        states = list(port_names(system, "states"))
        if len(states) != 4:
            raise ParameterError(
                f"{owner}: the cascade's gains come from an LQR on two positions and their rates; "
                f"this plant has {len(states)} states {states}"
            )
        o, i = states.index(plant.outer), states.index(plant.inner)
        od, id_ = (_rate_of(owner, np.asarray(system.A), states, k) for k in (o, i))
        if x_op[i] != 0.0:
            raise ParameterError(
                f"{owner}: the inner loop's reference is the outer PID's output, about 0: the inner "
                f"state {plant.inner!r} must be 0 at the operating point (it is {x_op[i]:g})"
            )
        return cls(plant, system, (o, od, i, id_), float(x_op[o]), float(u_op[0]), at)

    def gains(self, q_x: float, ratio: float, n: float) -> tuple[PidGains, PidGains]:
        """The cart-pole's mapping of the LQR's K (Q = q_x on the outer state, R = 1) to PIDs."""
        o, od, i, id_ = self.indices
        weights = [0.0] * 4
        weights[o] = q_x
        k = lqr(self.system, Q=weights, R=1.0).K
        return PidGains(k[o] / k[i], 0.0, k[od] / k[i], n), PidGains(
            k[i], ratio * k[i], k[id_], n, b=1.0, c=0.0
        )

    def metrics(
        self,
        outer: PidGains,
        inner: PidGains,
        *,
        impulse: float,
        lpf_hz: float,
        settle_band: float,
        horizon: float,
        limits: tuple[float, float],
        q_x: float,
        step: float,
    ) -> CascadeDesign:
        loop = siso_loop.cascade_closed_loop(self.plant, inner, outer, lpf_hz=lpf_hz)
        poles = closed_loop.poles(loop)
        stable = all_stable(poles)
        t = time_grid(horizon, step)
        y_outer, y_inner, controller_u, _ = siso_loop.cascade_impulse_response(loop, impulse, t)
        return CascadeDesign(
            outer=outer,
            inner=inner,
            q_x=float(q_x),
            closed_loop_poles=poles,
            stable=stable,
            margins=loop_margins(siso_loop.cascade_actuator_loop(self.plant, inner, outer, lpf_hz=lpf_hz)),
            peak_phi=peak(y_inner),
            peak_x=peak(y_outer),
            peak_force=peak(controller_u),
            settling_time=settling_time(t, y_inner, settle_band) if stable else math.inf,
            impulse=float(impulse),
            disturbance_at=SYSTEM_DISTURBANCE,
            settle_band=float(settle_band),
            force_limit=float(limits[0]),
            track_limit=float(limits[1]),
            outer_output=self.plant.outer,
            inner_output=self.plant.inner,
            actuated=self.plant.input,
            setpoint=self.setpoint,
            u_op=self.u_op,
            at=self.at,
        )


def _rate_of(owner: str, a: np.ndarray, states: list[str], k: int) -> int:
    """The state whose value is state k's rate: row k of A is (about) that state's unit vector."""
    rate = int(np.argmax(np.abs(a[k])))
    if rate == k or abs(a[k, rate] - 1.0) > 0.1:
        raise ParameterError(
            f"{owner}: the cascade needs the rate of {states[k]!r} among the plant's states {states}"
        )
    return rate


CASCADE_Q_X = tuple(float(q) for q in np.geomspace(0.1, 1e4, 21))  # the LQR position weights searched
# inner ki / kp searched, 1/s: the angle loop keeps the paper's integral (ki > 0)
CASCADE_KI_RATIOS = (0.05, 0.1, 0.25, 0.5)


def tune_cascade(
    params: Designable = None,
    *,
    impulse: float,
    disturbance: str | None = None,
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
    outer: str | None = None,
    inner: str | None = None,
    at: OperatingPoint | None = None,
) -> CascadeDesign:
    """Cascade gains for a rig: the least track used after the disturbance, within its limits.

    Candidates: the LQR-derived gains (see :class:`CascadeDesign`) for each q_x in
    ``CASCADE_Q_X`` and inner integral ki = ratio * kp for each ratio in
    ``CASCADE_KI_RATIOS``. Kept: stable, gain margins of at least ``gain_margin_db`` down and
    up and ``phase_margin_deg`` (at the actuator), and after ``impulse`` N*s at ``disturbance``
    ("tip", the default, or "cart") a peak
    force <= headroom * force_limit, peak |x| <= headroom * track_limit and |phi| settled
    (``settle_band``) within ``settling_time`` s; the headroom leaves room for what the
    linear model leaves out. Returned: the kept design with the smallest peak |x|. ``at``: the
    operating point, on the cart-pole the upright with the cart at its x (the blocks hold it).

    ``params`` may also be any single-input plant whose four states are two positions and
    their rates (a URDF plant of two joints, ``bb.RotaryPendulum``): ``outer`` and ``inner``
    name the states the loops measure (the cart-pole's x and phi), ``at`` is the operating
    point its linear model is taken at (``plant.equilibrium(...)``, required on a plant; the
    inner state must be 0 there), the impulse (input units times s) enters at
    its input, ``force_limit`` bounds its input and ``track_limit`` the outer state's
    deviation. The outer PID's setpoint is the outer state's value at the point.

    Raises:
        bb.ParameterError: when no candidate meets them, with the closest one's figures.
    """
    check_positive(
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
    if at is not None:
        check_operating_point("tune_cascade", at)
    target = None
    if is_plant(params):
        _check_system_disturbance("tune_cascade", disturbance)
        target = _CascadeTarget.of("tune_cascade", params, at, outer, inner)
    else:
        if outer is not None or inner is not None:
            raise ParameterError(
                "tune_cascade: outer and inner name a plant's states; the cart-pole's are x and phi"
            )
        check_at("tune_cascade", "tip" if disturbance is None else disturbance)
        check_upright("tune_cascade", at)
    gm = 10 ** (gain_margin_db / 20)
    limits = {"force_limit": force_limit, "track_limit": track_limit}
    options: dict[str, Any] = {
        "impulse": impulse,
        "disturbance": disturbance,
        "at": at,
        "lpf_hz": lpf_hz,
        "settle_band": settle_band,
        **limits,
    }

    def evaluate(o: PidGains, i: PidGains, q_x: float, step: float = RESPONSE_DT) -> CascadeDesign:
        if target is None:
            return cascade_metrics(params, o, i, q_x=q_x, horizon=horizon, **options, step=step)
        return target.metrics(
            o,
            i,
            impulse=impulse,
            lpf_hz=lpf_hz,
            settle_band=settle_band,
            horizon=horizon,
            limits=(force_limit, track_limit),
            q_x=q_x,
            step=step,
        )

    best: CascadeDesign | None = None
    closest: tuple[float, CascadeDesign] | None = None
    for q_x in CASCADE_Q_X:
        k = lqr(params, Q=[q_x, 0.0, 0.0, 0.0], R=1.0).K if target is None else None
        for ratio in CASCADE_KI_RATIOS:
            if k is not None:
                o_gains = PidGains(k[0] / k[2], 0.0, k[1] / k[2], n)
                i_gains = PidGains(k[2], ratio * k[2], k[3], n, b=1.0, c=0.0)
            else:
                o_gains, i_gains = target.gains(q_x, ratio, n)  # type: ignore[union-attr]
            # the search runs on a 2 ms grid (a response costs its length); the result is
            # evaluated again on the 1 ms grid below
            d = evaluate(o_gains, i_gains, q_x, 2 * RESPONSE_DT)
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
        return evaluate(best.outer, best.inner, best.q_x)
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
