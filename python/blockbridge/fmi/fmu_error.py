"""The error an FMU's own status raises inside a run: which FMU, which call, when, and what it logged."""

from __future__ import annotations

from collections.abc import Sequence

from .._core import Error

# The FMI status codes (identical in FMI 2.0 and 3.0), by value.
STATUS_NAMES = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")


def status_name(status: int) -> str:
    """'Error' for 3, ...; an out-of-range code as its number."""
    return STATUS_NAMES[status] if 0 <= status < len(STATUS_NAMES) else f"status {status}"


class FMUError(Error, RuntimeError):
    """An FMU call returned Discard, Error or Fatal (or an instance could not be made).

    Attributes:
        fmu: the FMU file.
        call: the FMI function, e.g. ``"fmi2DoStep"``.
        status: the status it returned ("Discard", "Error", "Fatal"), or None when
            no status applies (fmi2Instantiate returned NULL).
        time: the simulation time of the call (s).
        log: the FMU's last logged messages, oldest first, each "[Status] category: message".
    """

    def __init__(self, fmu: str, call: str, status: str | None, time: float, log: Sequence[str]) -> None:
        self.fmu = fmu
        self.call = call
        self.status = status
        self.time = time
        self.log = list(log)
        what = f"returned {status}" if status is not None else "failed"
        text = f"FMU {fmu!r}: {call} {what} at t = {time:.9g} s"
        if self.log:
            text += "; the FMU logged:\n  " + "\n  ".join(self.log)
        else:
            text += " (the FMU logged nothing)"
        super().__init__(text)
