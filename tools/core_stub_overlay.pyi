"""What blockbridge._core's bindings cannot say, for tools/gen_stubs.py.

Each class here replaces the generated class of its name in _core.pyi (its
bases must be the runtime class's): the attributes a raise sets on the
exceptions, and Ports, a dict subclass written with the C API.
"""

import typing

import numpy
import numpy.typing

class BlockError(Error, RuntimeError):
    """A block's callback raised; the error names the block, the callback and the time."""

    block: str
    callback: str
    time: float

class TransportError(Error, RuntimeError):
    """A transport failed; raised inside a run, it names the block, callback and time."""

    block: str
    callback: str
    time: float

class Ports(dict[str, numpy.typing.NDArray[numpy.float64]]):
    """Port name -> float64 view; by attribute: width-1 ports as floats, wide ports read-only views."""

    def __init__(self, mapping: dict[str, numpy.typing.NDArray[numpy.float64]] = ..., /) -> None: ...
    def __getattr__(self, name: str) -> typing.Any: ...
    def __setattr__(self, name: str, value: typing.Any) -> None: ...
