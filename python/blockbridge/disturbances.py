"""Scheduled disturbances: an impulse or a force at a point of a named link of the plant.

`at` is a link of the plant or a place it names (the cart-pole's "cart", "pole" and
"tip"); the plant checks it exists when it is made. `offset` is from that place in the
link's own frame (m); `direction` is the force's, in the world frame (normalized by the
plant). Defaults: no offset, along +x.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from ._core import Disturbance

_NO_OFFSET = (0.0, 0.0, 0.0)
_ALONG_X = (1.0, 0.0, 0.0)

# How describe() names the cart-pole's places.
_PLACE_WORDS = {"tip": "at the tip", "cart": "on the cart"}


def impulse(
    time: float,
    value: float,
    *,
    at: str = "tip",
    offset: Sequence[float] | None = None,
    direction: Sequence[float] | None = None,
) -> Disturbance:
    """An impulse of `value` N*s at `time` s at `at`, spread over the plant step that holds it."""
    return Disturbance(
        "impulse",
        time,
        value,
        at=at,
        offset=_NO_OFFSET if offset is None else offset,
        direction=_ALONG_X if direction is None else direction,
    )


def force_step(
    time: float,
    value: float,
    *,
    duration: float = math.inf,
    at: str = "cart",
    offset: Sequence[float] | None = None,
    direction: Sequence[float] | None = None,
) -> Disturbance:
    """A constant force of `value` N at `at` from `time` s for `duration` s."""
    return Disturbance(
        "force",
        time,
        value,
        duration,
        at=at,
        offset=_NO_OFFSET if offset is None else offset,
        direction=_ALONG_X if direction is None else direction,
    )


def _vector(v: Sequence[float]) -> str:
    return "(" + ", ".join(f"{c:g}" for c in v) + ")"


def describe(d: Disturbance) -> str:
    """A disturbance in words, with units: "1 N·s impulse at the tip, t = 2 s"."""
    where = _PLACE_WORDS.get(d.at, f"at link '{d.at}'")
    if tuple(d.offset) != _NO_OFFSET:
        where += f" + {_vector(d.offset)} m"
    if tuple(d.direction) != _ALONG_X:
        where += f" along {_vector(d.direction)}"
    if d.kind == "impulse":
        return f"{d.value:g} N·s impulse {where}, t = {d.time:g} s"
    span = "" if math.isinf(d.duration) else f" for {d.duration:g} s"
    return f"{d.value:g} N force {where}{span}, t = {d.time:g} s"
