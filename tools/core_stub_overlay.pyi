"""What blockbridge._core's bindings cannot say, for tools/gen_stubs.py.

Each class here replaces the generated class of its name in _core.pyi (its
bases must be the runtime class's): the attributes a raise sets on the
exceptions, and Ports, a dict subclass written with the C API.
"""

from typing import Any

import numpy as np
import numpy.typing as npt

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

class Ports(dict[str, npt.NDArray[np.float64]]):
    """Port name -> float64 view; by attribute: width-1 ports as floats, wide ports read-only views."""

    def __init__(self, mapping: dict[str, npt.NDArray[np.float64]] = ..., /) -> None: ...
    def __getattr__(self, name: str) -> Any: ...
    def __setattr__(self, name: str, value: Any) -> None: ...
