"""When a response has settled: the one settling band and how a settling time is measured.

Used by the PID and cascade tuners (design), the case study's summary and the
examples, so "settled" means the same thing everywhere.
"""

from __future__ import annotations

import math

import numpy as np

# rad: "settled" once |phi| stays inside this band (0.57 deg; a fifth of the Control
# Tutorials' 0.05 rad allowance, and well above the sensor quantum of a lab encoder).
SETTLE_BAND_RAD = 0.01


def settling_time(t: np.ndarray, signal: np.ndarray, band: float = SETTLE_BAND_RAD) -> float:
    """Time from t[0] to the last sample with |signal| > band: 0 if none, inf if the last sample
    is outside (never settled). NaN counts as outside."""
    outside = np.flatnonzero(~(np.abs(signal) <= band))
    if outside.size == 0:
        return 0.0
    if outside[-1] == t.size - 1:
        return math.inf
    return float(t[outside[-1]] - t[0])
