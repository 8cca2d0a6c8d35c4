"""The pacing factor's range, the engine's [REALTIME_MIN, REALTIME_MAX], and how messages say it."""

from __future__ import annotations

from ._core import REALTIME_MAX, REALTIME_MIN

EXPECTED = f"a factor between {REALTIME_MIN:g} and {REALTIME_MAX:g} (simulated s per wall s)"


def in_range(factor: float) -> bool:
    """Whether a nonzero factor is one the engine paces at."""
    return REALTIME_MIN <= factor <= REALTIME_MAX
