"""Built-in C++ blocks; they mix freely with Python blocks in one diagram.

``UdpController`` and ``ShmController`` are controllers in another process
(see ``blockbridge.transport``), driven in lockstep like any other block;
``sensors=`` / ``actuators=`` name the values they send and receive (default
the cart-pole's x, x_dot, phi, phi_dot and force).
"""

from ._core import (
    PID,
    Constant,
    Gain,
    LowPass,
    Pulse,
    Saturation,
    ShmController,
    Sine,
    StateFeedback,
    StateSpace,
    Step,
    Sum,
    UdpController,
)

__all__ = [
    "PID",
    "Constant",
    "Gain",
    "LowPass",
    "Pulse",
    "Saturation",
    "ShmController",
    "Sine",
    "StateFeedback",
    "StateSpace",
    "Step",
    "Sum",
    "UdpController",
]
