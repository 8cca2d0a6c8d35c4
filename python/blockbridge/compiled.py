"""Compiled Python blocks: callbacks numba compiles to C functions the engine calls by pointer.

A ``CompiledBlock`` declares its ports, sample time, state and parameters as
any ``bb.Block`` does; its callbacks are plain functions (no ``self``: compiled
code has no Python objects) that numba compiles, when the block is added to a
simulation, into C callbacks the C++ engine calls with no interpreter and no
GIL (cpp/bindings/compiled_block.cpp)::

    class LQR(bb.CompiledBlock):
        def __init__(self, k):
            super().__init__(inputs=dict.fromkeys(("x", "x_dot", "phi", "phi_dot"), 1),
                             outputs={"force": 1}, params={"k": k})

        @staticmethod
        def outputs(ctx, u, y):
            k = ctx.params.k
            y.force = -(k[0] * u.x + k[1] * u.x_dot + k[2] * u.phi + k[3] * u.phi_dot)

The bodies read as the fast style of a Python block: ``u.phi`` is a width-1
input as a float, ``y.force = value`` writes a width-1 output, a wider port is
an array (``u.q[2]``, ``y.tau[0] = ...``). ``ctx`` has ``t``, ``step``, ``dt``,
``sample_period``, ``state`` (the discrete state, a float64 array, reset each
run) and ``params`` (by attribute; a one-value parameter is a float, a longer
one an array). Callbacks: ``initialize(ctx)``, ``outputs(ctx, u, y)``,
``update(ctx, u)``, ``terminate(ctx)``. ``ctx.request_stop(code=0)`` ends
the run after the step, as a Python block's ``request_stop`` does; compiled
code has no strings, so it takes a number, and the run's reason is the
block's ``stop_reason`` (declared with the block) with the block, the code
and the time: "block 'lqr': balanced (code 2 at t = 1.234 s)". Needs numba
(``pip install 'blockbridge-ode[jit]'``).
"""

from __future__ import annotations

import collections
import inspect
import keyword
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from . import _core
from ._core import DiagramError, ParameterError
from ._install import extra_hint
from .block import Block
from .errors import CompileError

CALLBACKS = ("initialize", "outputs", "update", "terminate")

# What each callback receives after ctx, and the record each name stands for.
_CALLBACK_ARGS = {"initialize": (), "outputs": ("u", "y"), "update": ("u",), "terminate": ()}

# What a body sees as ctx. The engine's context record (compiled_block.hpp) is t, step, dt,
# sample_period, then the stop request: a flag and a code, which ctx.request_stop writes.
CONTEXT_SIZE = 6
CompiledContext = collections.namedtuple(
    "CompiledContext", "t step dt sample_period state params stop_request"
)

DEFAULT_STOP_REASON = "requested a stop"

# One compiled C callback per (body, record layouts): numba compiles each once per process.
_cfunc_cache: dict[tuple[Any, ...], Any] = {}
_njit_cache: dict[Any, Any] = {}


def _numba() -> Any:
    try:
        import numba
    except ImportError:
        return None
    _teach_request_stop(numba)
    return numba


_request_stop_taught = False


def _teach_request_stop(numba: Any) -> None:
    """Makes ``ctx.request_stop(code=0)`` compile: it sets the context record's stop flag and code,
    which the engine-side adapter turns into the run's stop after the body returns."""
    global _request_stop_taught
    if _request_stop_taught:
        return
    _request_stop_taught = True
    from numba.core.errors import TypingError
    from numba.extending import overload_method

    @overload_method(numba.types.BaseNamedTuple, "request_stop")
    def request_stop(ctx: Any, code: Any = 0.0) -> Any:
        if getattr(ctx, "instance_class", None) is not CompiledContext:
            return None
        if not isinstance(code, numba.types.Number | numba.types.Omitted | int | float):
            raise TypingError(
                f"ctx.request_stop takes a number (a code), got {code}: compiled code has no strings; "
                "the run's reason is the block's stop_reason"
            )

        def impl(ctx: Any, code: Any = 0.0) -> None:
            ctx.stop_request[0] = 1.0
            ctx.stop_request[1] = code

        return impl


def _record(fields: Mapping[str, int]) -> np.dtype | None:
    """The record of a port (or parameter) set: float64 fields in order; None when empty."""
    if not fields:
        return None
    return np.dtype(
        [(name, "f8") if width == 1 else (name, "f8", (width,)) for name, width in fields.items()]
    )


class CompiledBlock(Block):
    """A block whose callbacks numba compiles to C (see the module docstring).

    Takes ``bb.Block``'s arguments, and ``stop_reason``: the text of the
    run's stop reason when a body calls ``ctx.request_stop(code)`` (default:
    the class attribute ``stop_reason``). Port and parameter names must be
    Python identifiers (they are read by attribute). numba compiles the
    callbacks when the block is added to a simulation; a body it cannot
    compile raises ``CompileError`` there, with numba's message and the
    block and callback.
    """

    stop_reason: str = DEFAULT_STOP_REASON

    _bb_compiled = True  # what transport.serve checks (it runs Python callbacks, which these are not)

    def __init_subclass__(cls, **kwargs: Any) -> None:
        # A callback written without @staticmethod takes no self either.
        super().__init_subclass__(**kwargs)
        for name in CALLBACKS:
            fn = cls.__dict__.get(name)
            if inspect.isfunction(fn):
                setattr(cls, name, staticmethod(fn))

    def __init__(self, *args: Any, stop_reason: str | None = None, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        if stop_reason is not None:
            if not isinstance(stop_reason, str):
                raise ParameterError(
                    f"block {self.name!r}: stop_reason = {stop_reason!r} is not valid: expected a string"
                )
            self.stop_reason = stop_reason
        if _numba() is None:
            raise ImportError(
                f"block {self.name!r} is a bb.CompiledBlock, which needs numba (not installed): "
                + extra_hint("jit")
            )
        for kind, names in (("input", self._inputs), ("output", self._outputs), ("parameter", self._params)):
            for port in names:
                if not port.isidentifier() or keyword.iskeyword(port):
                    raise DiagramError(
                        f"block {self.name!r}: {kind} {port!r} must be a Python identifier: "
                        "compiled code reads it by attribute"
                    )

    def _callbacks(self) -> dict[str, Any]:
        """The bodies the class defines (base-class no-ops are skipped)."""
        found = {}
        for name in CALLBACKS:
            fn = inspect.getattr_static(type(self), name)
            if isinstance(fn, staticmethod):
                found[name] = fn.__func__
            elif not getattr(fn, "_bb_noop", False):
                raise DiagramError(f"block {self.name!r}: {name} must be a function (ctx, ...) with no self")
        return found

    def _layouts(self) -> tuple[np.dtype | None, np.dtype | None, np.dtype | None]:
        params = {key: len(value) for key, value in self._params.items()}
        return _record(self._inputs), _record(self._outputs), _record(params)

    def _compile(self, name: str, body: Any) -> Any:
        numba = _numba()
        udt, ydt, pdt = self._layouts()
        key = (body, name, udt, ydt, pdt, len(self._state))
        if key in _cfunc_cache:
            return _cfunc_cache[key]
        jitted = _njit_cache.get(body)
        if jitted is None:
            jitted = _njit_cache[body] = numba.njit(body)
        args = ["ctx"]
        for record in _CALLBACK_ARGS[name]:
            dtype = udt if record == "u" else ydt
            args.append(f"carray({record}p, 1, {record.upper()}DT)[0]" if dtype is not None else "()")
        params = "carray(pp, 1, PDT)[0]" if pdt is not None else "()"
        source = (
            "def wrapper(cp, up, yp, sp, pp):\n"
            "    c = carray(cp, NC)\n"
            f"    ctx = Ctx(c[0], np.int64(c[1]), c[2], c[3], carray(sp, NS), {params}, c[4:6])\n"
            "    try:\n"
            f"        body({', '.join(args)})\n"
            "    except Exception:\n"
            "        return 1\n"
            "    return 0\n"
        )
        scope: dict[str, Any] = {
            "carray": numba.carray, "np": np, "Ctx": CompiledContext, "body": jitted,
            "UDT": udt, "YDT": ydt, "PDT": pdt, "NS": len(self._state), "NC": CONTEXT_SIZE,
        }  # fmt: skip
        exec(source, scope)
        f64p, voidp = numba.types.CPointer(numba.types.float64), numba.types.voidptr
        signature = numba.types.int32(f64p, voidp, voidp, f64p, voidp)
        try:
            compiled = numba.cfunc(signature, nogil=True)(scope["wrapper"])
        except Exception as exc:  # numba's TypingError, or e.g. KeyError for a record field that is not there
            raise CompileError(f"block {self.name!r}: numba cannot compile {name}():\n{exc}") from exc
        _cfunc_cache[key] = (compiled, jitted)
        return _cfunc_cache[key]

    def _explain(
        self, name: str, context: list[float], u: bytes, y: bytes, state: list[float], params: bytes
    ) -> None:
        """Reruns a failed body through numba's own dispatcher, on copies, so it raises with its message."""
        udt, ydt, pdt = self._layouts()

        def record(data: bytes, dtype: np.dtype | None) -> Any:
            return np.frombuffer(bytearray(data), dtype)[0] if dtype is not None else ()

        ctx = CompiledContext(
            context[0], int(context[1]), context[2], context[3],
            np.array(state, dtype=np.float64), record(params, pdt), np.array(context[4:6]),
        )  # fmt: skip
        records = {"u": record(u, udt), "y": record(y, ydt)}
        _, jitted = self._compile(name, self._callbacks()[name])
        jitted(ctx, *(records[r] for r in _CALLBACK_ARGS[name]))

    def _engine_block(self) -> _core.CompiledBlock:
        """The engine-side adapter: compiles the callbacks (once per layout) and passes their addresses."""
        addresses = dict.fromkeys(CALLBACKS, 0)
        self._compiled = []
        for name, body in self._callbacks().items():
            compiled, _ = self._compile(name, body)
            self._compiled.append(compiled)  # the C function lives as long as this block
            addresses[name] = compiled.address
        return native_adapter(self, addresses, self._explain, self.stop_reason)


def native_adapter(
    block: Block, addresses: Mapping[str, int], explain: Callable[..., None], stop_reason: str
) -> _core.CompiledBlock:
    """The engine-side block that calls C callbacks by address, with ``block``'s ports, sample time,
    state and parameters: what a ``CompiledBlock`` (numba) and a ``bb.blocks.CBlock`` (a C module)
    both run as.

    ``addresses`` maps each of ``CALLBACKS`` to a function
    ``int (*)(double* ctx, double* u, double* y, double* state, double* params)`` (0: none);
    ``explain(callback, ctx, u, y, state, params)`` is called when one returned nonzero, to raise
    the reason.
    """
    inputs = [_core.PortSpec(n, w, n in block._feedthrough) for n, w in block._inputs.items()]
    outputs = [_core.PortSpec(n, w) for n, w in block._outputs.items()]
    layout = [(key, len(value)) for key, value in block._params.items()]
    adapter = _core.CompiledBlock(
        block, block._name, inputs, outputs, block._period, block._offset, block._state, layout,
        addresses.get("initialize", 0), addresses.get("outputs", 0), addresses.get("update", 0),
        addresses.get("terminate", 0), explain, stop_reason,
    )  # fmt: skip
    for key, value in block._params.items():
        adapter.set_parameter(key, value)
    return adapter
