"""The `u` and `y` mappings a Python block's callbacks receive.

``PortMap`` is the extension's ``Ports`` type (cpp/bindings/port_access.cpp):
a dict of port name -> float64 numpy view of the engine's buffer, also read
and written by attribute in C. ``u.phi`` is a width-1 input as a Python float,
``y.force = value`` stores a float into the buffer, a wide port by attribute
is a read-only view, ``y.wide = values`` copies a sequence of its width in,
and ``u["phi"]`` is the numpy view as before. Rebinding a key is an error:
the views are the buffers.
"""

from __future__ import annotations

from ._core import Ports as PortMap

__all__ = ["PortMap"]
