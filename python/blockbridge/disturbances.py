"""Scheduled disturbances on the cart-pole, along +x."""

from __future__ import annotations

import math

from ._core import Disturbance

_PLACES = ("cart", "tip")


def _place(at: str) -> str:
    if at not in _PLACES:
        raise ValueError(f"disturbance 'at' must be 'cart' or 'tip' (the pendulum tip), got {at!r}")
    return at


def impulse(time: float, value: float, *, at: str = "tip") -> Disturbance:
    """An impulse of `value` N*s at `time` s, spread over the base step that holds it."""
    return Disturbance(f"{_place(at)}_impulse", time, value)


def force_step(time: float, value: float, *, duration: float = math.inf, at: str = "cart") -> Disturbance:
    """A constant force of `value` N from `time` s for `duration` s."""
    return Disturbance(f"{_place(at)}_force", time, value, duration)


def describe(d: Disturbance) -> str:
    """A disturbance in words, with units: "1 N*s impulse at the tip, t = 2 s"."""
    place, _, kind = d.kind.partition("_")
    where = "at the tip" if place == "tip" else "on the cart"
    if kind == "impulse":
        return f"{d.value:g} N·s impulse {where}, t = {d.time:g} s"
    span = "" if math.isinf(d.duration) else f" for {d.duration:g} s"
    return f"{d.value:g} N force {where}{span}, t = {d.time:g} s"
