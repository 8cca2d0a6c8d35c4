"""The datagram codec of blockbridge.transport, byte for byte the C++ one
(cpp/transport/include/bb/transport/codec.hpp documents the layout).

Raw mode (Simulink-compatible, no header): a request is x, x_dot, phi,
phi_dot as four little-endian float64 (32 bytes), a reply one float64 force
(8 bytes). Framed mode: a 16-byte header (magic "BBX1", version 2, kind,
flags, sequence number), then step, t, period, dt and the four sensors
(request, 80 bytes) or the force and the controller's own sample period
(reply, 32 bytes; 0: it has none). Raw mode carries no period.

Decoding returns a status string, the same as the C++ ``to_string(Decode)``:
"ok", "short", "long", "bad magic", "bad version", "bad kind" or "non-finite"
(well formed, decoded, but carrying a NaN or an infinity).
"""

from __future__ import annotations

import math
import struct
from typing import NamedTuple

MAGIC = 0x31584242  # the bytes "BBX1"
VERSION = 2  # 1 had no sample period in the reply
KIND_STEP, KIND_BYE, KIND_REPLY, KIND_PROBE = 1, 2, 3, 4
FLAG_FIRST_HIT = 0x01  # request
FLAG_STOP_REQUESTED = 0x01  # reply
FLAG_CONTROLLER_FAILED = 0x02  # reply

RAW_REQUEST_SIZE = 32
RAW_REPLY_SIZE = 8
FRAMED_REQUEST_SIZE = 80
FRAMED_REPLY_SIZE = 32
MAX_DATAGRAM = 128

REQUEST = struct.Struct("<IHBBQqddd4d")
REPLY = struct.Struct("<IHBBQdd")
RAW_REQUEST = struct.Struct("<4d")
RAW_REPLY = struct.Struct("<d")
_HEADER = struct.Struct("<IHBB")
_MAGIC_VERSION = struct.Struct("<IH")

OK, SHORT, LONG, BAD_MAGIC, BAD_VERSION, BAD_KIND, NON_FINITE = (
    "ok",
    "short",
    "long",
    "bad magic",
    "bad version",
    "bad kind",
    "non-finite",
)
MALFORMED = (SHORT, LONG, BAD_MAGIC, BAD_VERSION, BAD_KIND)


class Request(NamedTuple):
    """One request (plant -> controller). Raw mode carries only ``sensors``."""

    kind: int
    flags: int
    seq: int
    step: int
    t: float
    period: float
    dt: float
    sensors: tuple[float, float, float, float]


class Reply(NamedTuple):
    """One reply (controller -> plant). Raw mode carries only ``force``.

    ``period``: the controller's own sample period, s (0: none), which the
    plant adopts or refuses if it differs from its own.
    """

    flags: int
    seq: int
    force: float
    period: float = 0.0


def encode_request(r: Request, framed: bool) -> bytes:
    """The datagram for ``r``: 80 bytes framed, 32 raw."""
    if not framed:
        return RAW_REQUEST.pack(*r.sensors)
    return REQUEST.pack(MAGIC, VERSION, r.kind, r.flags, r.seq, r.step, r.t, r.period, r.dt, *r.sensors)


def encode_reply(flags: int, seq: int, force: float, framed: bool, period: float = 0.0) -> bytes:
    """The datagram for a reply: 32 bytes framed (``period``: the
    controller's sample period, 0 for none), 8 raw (no period)."""
    if not framed:
        return RAW_REPLY.pack(force)
    return REPLY.pack(MAGIC, VERSION, KIND_REPLY, flags, seq, force, period)


def _size(data: bytes | bytearray | memoryview, size: int | None) -> int:
    """The datagram's size: ``size`` (what recv reported) or all of ``data``."""
    if size is None:
        return len(data)
    if not 0 <= size <= len(data):
        raise ValueError(f"size {size} is outside the {len(data)} bytes of data given")
    return size


def _check_framed(data: bytes | bytearray | memoryview, size: int, expected: int) -> str:
    # Another version of this protocol first (its sizes differ), then size, magic.
    if size >= _MAGIC_VERSION.size:
        magic, version = _MAGIC_VERSION.unpack_from(data, 0)
        if magic == MAGIC and version != VERSION:
            return BAD_VERSION
    if size < expected:
        return SHORT
    if size > expected:
        return LONG
    magic, version, _, _ = _HEADER.unpack_from(data, 0)
    if magic != MAGIC:
        return BAD_MAGIC
    if version != VERSION:
        return BAD_VERSION
    return OK


def decode_request(
    data: bytes | bytearray | memoryview, framed: bool, size: int | None = None
) -> tuple[str, Request | None]:
    """Classifies the first ``size`` bytes of ``data`` (all by default) as a request.

    ``size`` larger than ``data`` (or negative) is a ValueError: the bytes
    to classify are not there.

    Returns (status, request); the request is None unless the status is "ok"
    or "non-finite". A bye (the run ended) or a probe (not to be answered)
    is "ok" with kind KIND_BYE or KIND_PROBE.
    """
    n = _size(data, size)
    if not framed:
        if n < RAW_REQUEST_SIZE:
            return SHORT, None
        if n > RAW_REQUEST_SIZE:
            return LONG, None
        sensors = RAW_REQUEST.unpack_from(data, 0)
        r = Request(KIND_STEP, 0, 0, 0, 0.0, 0.0, 0.0, sensors)
        return (OK if all(math.isfinite(v) for v in sensors) else NON_FINITE), r
    status = _check_framed(data, n, FRAMED_REQUEST_SIZE)
    if status != OK:
        return status, None
    _, _, kind, flags, seq, step, t, period, dt, *values = REQUEST.unpack_from(data, 0)
    sensors = tuple(values)
    if kind not in (KIND_STEP, KIND_BYE, KIND_PROBE):
        return BAD_KIND, None
    r = Request(kind, flags, seq, step, t, period, dt, (sensors[0], sensors[1], sensors[2], sensors[3]))
    finite = all(math.isfinite(v) for v in (t, period, dt, *sensors))
    return (OK if finite else NON_FINITE), r


def decode_reply(
    data: bytes | bytearray | memoryview, framed: bool, size: int | None = None
) -> tuple[str, Reply | None]:
    """Classifies the first ``size`` bytes of ``data`` as a reply; see decode_request."""
    n = _size(data, size)
    if not framed:
        if n < RAW_REPLY_SIZE:
            return SHORT, None
        if n > RAW_REPLY_SIZE:
            return LONG, None
        (force,) = RAW_REPLY.unpack_from(data, 0)
        return (OK if math.isfinite(force) else NON_FINITE), Reply(0, 0, force)
    status = _check_framed(data, n, FRAMED_REPLY_SIZE)
    if status != OK:
        return status, None
    _, _, kind, flags, seq, force, period = REPLY.unpack_from(data, 0)
    if kind != KIND_REPLY:
        return BAD_KIND, None
    finite = math.isfinite(force) and math.isfinite(period)
    return (OK if finite else NON_FINITE), Reply(flags, seq, force, period)
