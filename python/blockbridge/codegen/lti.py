"""A python-control LTI system as the ``bb.blocks.StateSpace`` the generator emits (and a
Simulation runs): discretized with ``control.sample_system`` when continuous."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import control
import numpy as np

from .. import _core
from ..errors import ParameterError

# control.sample_system's methods (scipy's cont2discrete)
METHODS = ("zoh", "foh", "bilinear", "tustin", "euler", "backward_diff", "impulse", "matched")


def is_lti(controller: object) -> bool:
    """A python-control state-space or transfer-function system."""
    return isinstance(controller, (control.StateSpace, control.TransferFunction))


def _labels(given: Sequence[str] | None, labels: Sequence[str], n: int, what: str, name: str) -> list[str]:
    names = list(labels) if given is None else list(given)
    if len(names) != n or not all(isinstance(s, str) and s for s in names):
        raise ParameterError(
            f"codegen: system {name!r}: {what} must be {n} port names (one per {what[:-1]}), got {given!r}"
        )
    return names


def lti_block(
    system: Any,
    dt: float | None = None,
    method: str = "zoh",
    *,
    inputs: Sequence[str] | None = None,
    outputs: Sequence[str] | None = None,
    name: str = "controller",
) -> _core.StateSpace:
    """The discrete ``bb.blocks.StateSpace`` of a python-control system: a continuous one
    sampled at ``dt`` s by ``method`` (control.sample_system), a discrete one at its own dt
    (``dt``, when given, must equal it). Ports: ``inputs`` / ``outputs`` (default the
    system's signal names)."""
    if method not in METHODS:
        raise ParameterError(f"codegen: system {name!r}: method {method!r} is not one of {list(METHODS)}")
    sys = control.ss(system)
    if sys.isctime(strict=True):
        if dt is None or not dt > 0:
            raise ParameterError(
                f"codegen: system {name!r} is continuous and no sample time is given: pass dt= (s) to "
                f"discretize it (method={method!r})"
            )
        sys = control.sample_system(sys, dt, method=method)
    elif sys.dt is True or sys.dt is None:
        raise ParameterError(
            f"codegen: system {name!r} is discrete with an unspecified sample time (dt=True): make it with "
            "a dt in seconds"
        )
    elif dt is not None and not np.isclose(dt, sys.dt, rtol=1e-12, atol=0.0):
        raise ParameterError(
            f"codegen: system {name!r} is discrete at dt={sys.dt!r} s, not the dt={dt!r} s asked for"
        )
    ins = _labels(inputs, sys.input_labels, sys.ninputs, "inputs", name)
    outs = _labels(outputs, sys.output_labels, sys.noutputs, "outputs", name)
    return _core.StateSpace(
        np.asarray(sys.A, float).tolist(),
        np.asarray(sys.B, float).tolist(),
        np.asarray(sys.C, float).tolist(),
        np.asarray(sys.D, float).tolist(),
        inputs=ins,
        outputs=outs,
        sample_time=float(sys.dt),
        name=name,
    )
