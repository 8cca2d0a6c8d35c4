"""The cart-pole's cascade: an outer position loop around the angle PID, so the cart stays on a
finite track (``tune_cascade``)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import _core, blocks, closed_loop
from .._core import ParameterError
from ..closed_loop import PidGains
from ..margins import LoopMargins, loop_margins
from ..models import ParamsLike
from ..settling import settling_time
from .pid_tuning import all_stable, peak, time_grid
from .state_feedback import lqr
from .targets import DEFAULT_SETTLE_BAND, RESPONSE_DT, check_at, check_positive, check_upright

if TYPE_CHECKING:
    from ..operating_point import OperatingPoint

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
            ``disturbance_at``, in rad, m, N (applied) and s (until |phi| < settle_band).
        impulse, disturbance_at: the disturbance designed for (N*s; "cart" or "tip").
        force_limit, track_limit: the rig's, designed against (N, m).
        at: the operating point (None: upright at x = 0); the cascade holds the cart at its x.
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
    at: OperatingPoint | None = None

    def disturbance(self) -> str:
        """The disturbance designed for, in words."""
        where = "pendulum tip" if self.disturbance_at == "tip" else "cart"
        return f"a {self.impulse:g} N*s impulse at the {where}"

    def blocks(
        self, *, u_min: float = -math.inf, u_max: float = math.inf, sample_time: float | None = None
    ) -> tuple[_core.PID, _core.PID]:
        """(outer, inner) ``bb.blocks.PID``: the outer reads "x" and writes "phi_ref"; the inner
        reads "phi" and "setpoint" (wire phi_ref to it) and writes "force" within [u_min, u_max];
        designed at an operating point, the outer holds x at its x* and the inner adds u*."""
        o, i = self.outer, self.inner
        x_star = 0.0 if self.at is None else float(self.at.x.get("x", 0.0))
        u_star = 0.0 if self.at is None else float(self.at.u.get("force", 0.0))
        outer = blocks.PID(
            kp=o.kp,
            ki=o.ki,
            kd=o.kd,
            n=o.n,
            input="x",
            output="phi_ref",
            name="position",
            sample_time=sample_time,
            setpoint=x_star,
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
            u_offset=u_star,
        )
        return outer, inner


def cascade_metrics(
    params: ParamsLike,
    outer: PidGains,
    inner: PidGains,
    *,
    impulse: float,
    disturbance: str = "tip",
    lpf_hz: float = 0.0,
    settle_band: float = DEFAULT_SETTLE_BAND,
    horizon: float = 10.0,
    force_limit: float = math.inf,
    track_limit: float = math.inf,
    q_x: float = math.nan,
    step: float = RESPONSE_DT,
    at: OperatingPoint | None = None,
) -> CascadeDesign:
    """Evaluates given cascade gains on the linear loop (see :class:`CascadeDesign`): the
    response on a grid of ``step`` s over ``horizon`` s; the limits are only recorded.
    ``disturbance``: where the impulse strikes, "tip" or "cart"; ``at``: the operating point
    (the cart-pole's upright at some x, :func:`check_upright`)."""
    check_positive("cascade_metrics", impulse=impulse, settle_band=settle_band, horizon=horizon)
    disturbance_at = disturbance
    check_at("cascade_metrics", disturbance_at)
    check_upright("cascade_metrics", at)
    loop = closed_loop.closed_loop(params, inner, outer, lpf_hz=lpf_hz)
    poles = closed_loop.poles(loop)
    stable = all_stable(poles)
    t = time_grid(horizon, step)
    r = closed_loop.impulse_response(loop, impulse, disturbance_at, t)
    return CascadeDesign(
        outer=outer,
        inner=inner,
        q_x=float(q_x),
        closed_loop_poles=poles,
        stable=stable,
        margins=loop_margins(closed_loop.actuator_loop(params, inner, outer, lpf_hz=lpf_hz)),
        peak_phi=peak(r.phi),
        peak_x=peak(r.x),
        peak_force=peak(r.force),
        settling_time=settling_time(t, r.phi, settle_band) if stable else math.inf,
        impulse=float(impulse),
        disturbance_at=disturbance_at,
        settle_band=float(settle_band),
        force_limit=float(force_limit),
        track_limit=float(track_limit),
        at=at,
    )


CASCADE_Q_X = tuple(float(q) for q in np.geomspace(0.1, 1e4, 21))  # the LQR position weights searched
# inner ki / kp searched, 1/s: the angle loop keeps the paper's integral (ki > 0)
CASCADE_KI_RATIOS = (0.05, 0.1, 0.25, 0.5)


def tune_cascade(
    params: ParamsLike = None,
    *,
    impulse: float,
    disturbance: str = "tip",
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
    at: OperatingPoint | None = None,
) -> CascadeDesign:
    """Cascade gains for a rig: the least track used after the disturbance, within its limits.

    Candidates: the LQR-derived gains (see :class:`CascadeDesign`) for each q_x in
    ``CASCADE_Q_X`` and inner integral ki = ratio * kp for each ratio in
    ``CASCADE_KI_RATIOS``. Kept: stable, gain margins of at least ``gain_margin_db`` down and
    up and ``phase_margin_deg`` (at the actuator), and after ``impulse`` N*s at ``disturbance``
    ("tip" or "cart") a peak
    force <= headroom * force_limit, peak |x| <= headroom * track_limit and |phi| settled
    (``settle_band``) within ``settling_time`` s; the headroom leaves room for what the
    linear model leaves out. Returned: the kept design with the smallest peak |x|. ``at``:
    the operating point, the upright with the cart at its x (the blocks hold it there).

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
    disturbance_at = disturbance
    check_at("tune_cascade", disturbance_at)
    check_upright("tune_cascade", at)
    gm = 10 ** (gain_margin_db / 20)
    limits = {"force_limit": force_limit, "track_limit": track_limit}
    options: dict[str, Any] = {
        "impulse": impulse,
        "disturbance": disturbance_at,
        "lpf_hz": lpf_hz,
        "at": at,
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
