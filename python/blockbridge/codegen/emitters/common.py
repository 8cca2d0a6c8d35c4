"""What every emitter needs: constants as fields, the block's ports and its period."""

from __future__ import annotations

from typing import Any

from ...errors import ParameterError
from ..fragment import Field, Port


def scalar(name: str, value: float) -> Field:
    """A scalar constant or state variable."""
    return Field(name, (float(value),))


def array(name: str, values: Any) -> Field:
    """An array constant or state variable."""
    return Field(name, tuple(float(v) for v in values), array=True)


def clamp(value: str, low: str, high: str) -> str:
    """C of std::clamp(value, low, high), its comparisons in its order."""
    # std::clamp(v, lo, hi): (v < lo) ? lo : (hi < v) ? hi : v
    return f"({value} < {low} ? {low} : ({high} < {value} ? {high} : {value}))"


def ports(block: Any) -> tuple[tuple[Port, ...], tuple[Port, ...]]:
    """The block's input and output ports, as its simulation sees them."""
    inputs = tuple(Port(n, int(w), bool(f)) for n, w, f in block.inputs)
    outputs = tuple(Port(n, int(w)) for n, w in block.outputs)
    return inputs, outputs


def period(block: Any, dt: float | None) -> float:
    """The period the block computes with: its sample time, or (0: every base step) the
    ``dt`` it is generated at."""
    period, offset = (float(v) for v in block.sample_time)
    if offset != 0.0:
        raise ParameterError(
            f"codegen: block {block.name!r} has a sample-time offset of {offset:g} s; the generated "
            "module is called at its period from t = 0: use offset 0"
        )
    if period > 0.0:
        return period
    if dt is None:
        raise ParameterError(
            f"codegen: block {block.name!r} runs at every base step (no sample_time): give dt=, the "
            "period the module is called at (s)"
        )
    return dt


def inherited(block: Any) -> float:
    """The period of a block without a sample time of its own (a gain, a sum, ...): its
    sample time's, 0 when it runs at every call of the module."""
    return float(block.sample_time[0])
