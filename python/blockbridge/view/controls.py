"""The page's sliders, checked in the server: a value is acted on only inside its control's designed range.

viser takes whatever number a connection sends for a slider (typed into its
box past either end, or a forged message: kd = -500 on a slider that starts
at -3, kp = 1e300) and even lets a message move the slider's own min and max.
A CheckedSlider keeps the range it was made with and the value in effect; a
value outside that range, not finite, or failing the control's own rule (the
real-time factor's floor) is refused: nothing acts on it, the slider goes
back to the value in effect, and the page says why.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from typing import Any

from ..errors import Error, ParameterError

Act = Callable[[float], None]  # does what a new value means; raises (bb.Error, ValueError) to refuse it
Rule = Callable[[float], "str | None"]  # what is wrong with an in-range value, or None


class CheckedSlider:
    """One slider or number box of the page and the value in effect; made by Controls.slider or .number."""

    def __init__(
        self,
        controls: Controls,
        handle: Any,
        label: str,
        lo: float,
        hi: float,
        act: Act,
        rule: Rule | None,
        kind: str = "slider",
    ) -> None:
        self.handle = handle
        self.kind = kind  # what the page shows: "slider" or "box" (the refusal names it)
        self.label = label
        self.lo, self.hi = lo, hi
        self._controls = controls
        self._act = act
        self._rule = rule
        self._value = float(handle.value)

        # In viser's event loop, as each message lands: the value it carried is the slider's
        # then (a plain callback would run later in a thread pool and see a later message's).
        async def changed(_: Any) -> None:
            self._changed()

        handle.on_update(changed)

    @property
    def value(self) -> float:
        """The value in effect (the last one accepted, or shown)."""
        return self._value

    def show(self, value: float) -> None:
        """Puts `value` on the page as the value in effect, not acting on it (a reset, a run's own factor)."""
        with self._controls.lock:
            self._value = float(value)
            self.handle.value = self._value  # its update callback finds nothing new

    def problem(self, value: float) -> str | None:
        """What is wrong with `value` for this slider; None: nothing."""
        if not math.isfinite(value):
            return "not a finite number"
        if not self.lo <= value <= self.hi:
            return f"outside the {self.kind}'s range [{self.lo:g}, {self.hi:g}]"
        return self._rule(value) if self._rule is not None else None

    def _changed(self) -> None:
        # One lock for the page makes check, act and the value in effect one step
        # against show() from the run's thread.
        with self._controls.lock:
            raw = self.handle.value
            if raw == self._value:
                return  # show() or a revert, or nothing new
            value = float(raw)
            problem = self.problem(value)
            if problem is None:
                try:
                    self._act(value)
                except (Error, ValueError, ArithmeticError) as err:
                    problem = str(err)
            if problem is not None:
                # the page shows what is in effect (this callback, run again, finds nothing new)
                self.handle.value = self._value
                self._controls.refuse(f"{self.label} = {value:g}: {problem}")
                return
            self._value = value
            self._controls.accepted()


class Controls:
    """The checked sliders of one page, and what the page is told of refused values.

    Args:
        gui: viser's GUI API the sliders are added to.
        on_refused: called with each refusal's message (the viewer puts it on the page).
        on_accepted: called after each accepted value (the viewer clears the message).
    """

    def __init__(self, gui: Any, on_refused: Callable[[str], None], on_accepted: Callable[[], None]) -> None:
        self.gui = gui
        self.lock = threading.RLock()
        self.refuse = on_refused
        self.accepted = on_accepted

    def slider(
        self,
        label: str,
        *,
        lo: float,
        hi: float,
        initial: float,
        act: Act,
        step: float | None = None,
        rule: Rule | None = None,
        hint: str | None = None,
    ) -> CheckedSlider:
        """A slider over [lo, hi] starting at `initial`; `act(value)` for each accepted value."""
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ParameterError(
                f"viewer: slider {label!r}: range [{lo}, {hi}] is not a finite, non-empty span"
            )
        handle = self.gui.add_slider(
            label,
            min=lo,
            max=hi,
            step=step if step is not None else (hi - lo) / 400,
            initial_value=float(initial),
            hint=hint,
        )
        return CheckedSlider(self, handle, label, lo, hi, act, rule)

    def number(
        self,
        label: str,
        *,
        lo: float,
        hi: float,
        initial: float,
        act: Act,
        hint: str | None = None,
    ) -> CheckedSlider:
        """A number box over [lo, hi] starting at `initial`, checked as a slider is."""
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ParameterError(
                f"viewer: number box {label!r}: range [{lo}, {hi}] is not a finite, non-empty span"
            )
        handle = self.gui.add_number(label, float(initial), min=lo, max=hi, hint=hint)
        return CheckedSlider(self, handle, label, lo, hi, act, None, kind="box")
