"""One emitter per built-in controller block: the block as a ``Fragment``, its arithmetic that of
its C++ class (cpp/blocks/src/<kind>.cpp) operation for operation, so that in double precision
the C module's trajectory is the simulated block's.

Every constant is read back from the block (``parameters``, ``sample_time``, its ports), never
re-derived from how it was made; constants the C++ block derives once (the low-pass pole, the
rate limiter's steps) are derived here the same way, in double precision.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ... import _core
from ...errors import ParameterError
from ..fragment import Fragment
from .constant import constant
from .gain import gain
from .low_pass import low_pass
from .pid import pid
from .rate_limiter import rate_limiter
from .saturation import saturation
from .state_feedback import state_feedback
from .state_space import state_space
from .sum import sum_block

# The block classes with an emitter (exact classes: a subclass may compute otherwise).
EMITTERS: dict[type, Callable[[Any, float | None], Fragment]] = {
    _core.PID: pid,
    _core.StateFeedback: state_feedback,
    _core.StateSpace: state_space,
    _core.LowPass: low_pass,
    _core.RateLimiter: rate_limiter,
    _core.Saturation: saturation,
    _core.Gain: gain,
    _core.Sum: sum_block,
    _core.Constant: constant,
}


def fragment(block: Any, dt: float | None) -> Fragment:
    """The block as a Fragment; ParameterError naming the block when it cannot be generated."""
    emitter = EMITTERS.get(type(block))
    if emitter is not None:
        return emitter(block, dt)
    name = getattr(block, "name", repr(block))
    kind = type(block).__name__
    known = ", ".join(sorted(f"bb.blocks.{cls.__name__}" for cls in EMITTERS))
    from ...compiled import CompiledBlock  # the JIT block: its callbacks are Python, numba-compiled
    from ...mpc import MpcController

    if isinstance(block, MpcController):
        why = (
            "an MPC is generated as a module of its own (OSQP's generated solver, with module-level "
            "state): pass it alone to codegen.generate"
        )
    elif isinstance(block, CompiledBlock):
        why = (
            "a CompiledBlock's callbacks are Python (compiled by numba), not a block C can be generated from"
        )
    elif isinstance(block, _core.NativeBlock) and not isinstance(block, _core.PythonBlock):
        why = f"no C emitter for a {kind}"
    else:
        why = f"a Python block ({kind}) may compute anything: C is generated only from known linear blocks"
    raise ParameterError(f"codegen: block {name!r} cannot be generated: {why}; generated are {known}")
