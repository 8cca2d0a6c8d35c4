"""Stability margins of a feedback loop, defined once for the tuners, the CLI and the examples.

The loop L(s) is broken at the actuator (the force into the plant), negative
feedback. The cart-pole is open-loop unstable, so its loops are conditionally
stable: the loop gain may neither fall nor rise too far. Hence two gain margins:

- lower gain margin: the factor (< 1) to which the loop gain may *fall* before the
  loop goes unstable, reported as a factor and in dB (negative), with the phase
  crossover frequency where it happens (0 rad/s: at DC);
- upper gain margin: the factor (> 1) by which it may *rise*, in dB (positive),
  with its frequency;
- phase margin: 180 deg + arg L at the gain crossover |L| = 1.

A margin that does not exist (no phase crossover on that side) is 0 (lower, -inf dB)
or inf (upper).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import control
import numpy as np

# A crossover asking more than 120 dB of loop gain is round-off far above any real bandwidth
# (an ideal derivative's phase creeps to -180 deg near 1e10 rad/s): no margin.
MAX_GAIN_MARGIN = 1e6


@dataclass(frozen=True)
class LoopMargins:
    """Lower and upper gain margins (factors, with their phase-crossover frequencies in rad/s)
    and the phase margin (deg, at the gain crossover in rad/s)."""

    lower: float
    lower_rad_s: float
    upper: float
    upper_rad_s: float
    phase_deg: float
    phase_rad_s: float

    @property
    def lower_db(self) -> float:
        return 20.0 * math.log10(self.lower) if self.lower > 0.0 else -math.inf

    @property
    def upper_db(self) -> float:
        return 20.0 * math.log10(self.upper) if math.isfinite(self.upper) else math.inf

    def describe(self) -> str:
        """One line, every margin named with its unit."""
        down = (
            f"down x{self.lower:.3g} ({self.lower_db:+.1f} dB) at {self.lower_rad_s:.3g} rad/s"
            if self.lower > 0.0
            else "down: none (stable at any lower gain)"
        )
        up = (
            f"up x{self.upper:.3g} ({self.upper_db:+.1f} dB) at {self.upper_rad_s:.3g} rad/s"
            if math.isfinite(self.upper)
            else "up: none (stable at any higher gain)"
        )
        return (
            f"gain margin {down}, {up}; phase margin {self.phase_deg:.1f} deg at {self.phase_rad_s:.3g} rad/s"
        )


def loop_margins(loop: control.LTI) -> LoopMargins:
    """The margins of the SISO loop L (negative feedback), from control.stability_margins with
    every crossover: the gain margins nearest 1 from below and from above bound the stable range."""
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")  # nan crossings of a conditionally stable loop
        gms, pms, _, wpcs, wgcs, _ = control.stability_margins(loop, returnall=True)
    gms, wpcs = np.atleast_1d(np.asarray(gms, dtype=float)), np.atleast_1d(np.asarray(wpcs, dtype=float))
    pms, wgcs = np.atleast_1d(np.asarray(pms, dtype=float)), np.atleast_1d(np.asarray(wgcs, dtype=float))
    wpcs = np.where(np.abs(wpcs) < 1e-6, 0.0, wpcs)  # a crossing at DC is found numerically near 0
    # The cart-pole's angle loops often cross -180 deg at DC itself (P_pend's zero at the origin
    # meets the PID's integrator), which the frequency search may miss: L(0+) real and negative.
    at_dc = complex(np.asarray(loop(1e-6j)).reshape(-1)[0])
    if at_dc.real < 0.0 and abs(at_dc.imag) < 1e-4 * abs(at_dc.real) and not (wpcs == 0.0).any():
        gms, wpcs = np.append(gms, 1.0 / abs(at_dc)), np.append(wpcs, 0.0)
    ok = np.isfinite(gms) & (gms > 0) & (gms < MAX_GAIN_MARGIN)
    below, above = ok & (gms < 1.0), ok & (gms >= 1.0)
    lower = (
        (float(gms[below].max()), float(wpcs[below][gms[below].argmax()])) if below.any() else (0.0, math.nan)
    )
    upper = (
        (float(gms[above].min()), float(wpcs[above][gms[above].argmin()]))
        if above.any()
        else (math.inf, math.nan)
    )
    finite = np.isfinite(pms)
    if finite.any():
        worst = int(np.argmin(np.where(finite, np.abs(pms), np.inf)))
        phase = (float(pms[worst]), float(wgcs[worst]))
    else:
        phase = (math.inf, math.nan)
    return LoopMargins(lower[0], lower[1], upper[0], upper[1], phase[0], phase[1])
