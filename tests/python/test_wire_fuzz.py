"""The datagram codec under hypothesis: the Python twin (blockbridge._wire)
writes and classifies the same bytes as the C++ codec, for any input.

A CI target with a fixed budget: derandomized (the same examples every run,
no example database), a bounded number of examples per property, no
deadline (a loaded CI machine does not fail it).
"""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from blockbridge import _core, _wire

FUZZ = settings(max_examples=600, deadline=None, derandomize=True, database=None)
finite = st.floats(allow_nan=False, allow_infinity=False)
anyfloat = st.floats()


shapes = st.tuples(st.integers(1, _wire.MAX_VALUES), st.integers(1, _wire.MAX_VALUES))


@settings(FUZZ, max_examples=300)
@given(
    kind=st.sampled_from([1, 2, 4]),
    flags=st.integers(0, 255),
    seq=st.integers(0, 2**64 - 1),
    step=st.integers(-(2**63), 2**63 - 1),
    head=st.lists(anyfloat, min_size=4, max_size=4),
    shape=shapes,
    values=st.lists(anyfloat, min_size=2 * _wire.MAX_VALUES, max_size=2 * _wire.MAX_VALUES),
    framed=st.booleans(),
)
def test_python_and_cpp_encoders_write_the_same_bytes(
    kind: int,
    flags: int,
    seq: int,
    step: int,
    head: list[float],
    shape: tuple[int, int],
    values: list[float],
    framed: bool,
) -> None:
    t, period, dt, controller_period = head
    n, m = shape
    sensors, actuators = values[:n], values[_wire.MAX_VALUES : _wire.MAX_VALUES + m]
    r = _wire.Request(kind, flags, seq, step, t, period, dt, tuple(sensors), m)
    assert _wire.encode_request(r, framed) == _core._transport_encode_request(
        kind, flags, seq, step, t, period, dt, sensors, framed, m
    )
    assert _wire.encode_reply(
        flags, seq, actuators, framed, controller_period, n
    ) == _core._transport_encode_reply(flags, seq, actuators, framed, controller_period, n)


def same(a: object, b: object) -> bool:
    """Equality that takes NaN == NaN (the decoders must agree bit for bit)."""
    if isinstance(a, float) and isinstance(b, float):
        return (math.isnan(a) and math.isnan(b)) or a == b
    if isinstance(a, tuple | list) and isinstance(b, tuple | list):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    return a == b


def near_miss() -> st.SearchStrategy[bytes]:
    """Datagrams that are almost right: a valid header (counts 4/1 or 2/3), then anything."""
    v = _wire.VERSION.to_bytes(2, "little")
    header = st.sampled_from(
        [
            b"BBX1" + v + b"\x01\x00" + bytes(8) + b"\x04\x00\x01\x00" + bytes(4),
            b"BBX1" + v + b"\x03\x00" + bytes(8) + b"\x04\x00\x01\x00" + bytes(4),
            b"BBX1" + v + b"\x02\x01" + bytes(8) + b"\x02\x00\x03\x00" + bytes(4),
            b"BBX1" + v + b"\x04\x00" + bytes(8) + b"\x02\x00\x03\x00" + bytes(4),
            b"BBX1" + v + b"\x03\x00",
            b"BBX1\x02\x00\x03\x00",  # version 2
            b"BBX1",
        ]
    )
    return st.tuples(header, st.binary(max_size=120)).map(lambda p: p[0] + p[1])


@FUZZ
@given(
    data=st.one_of(st.binary(max_size=200), near_miss()),
    framed=st.booleans(),
    shape=st.sampled_from([(4, 1), (2, 3)]),
)
def test_fuzz_the_decoders_against_each_other(data: bytes, framed: bool, shape: tuple[int, int]) -> None:
    for py_decode, cpp_decode in (
        (_wire.decode_request, _core._transport_decode_request),
        (_wire.decode_reply, _core._transport_decode_reply),
    ):
        status, decoded = py_decode(data, framed, shape=shape)
        cpp_status, cpp_decoded = cpp_decode(data, framed, *shape)
        assert status == cpp_status, (data, framed)
        if status in (_wire.OK, _wire.NON_FINITE):
            assert decoded is not None and cpp_decoded is not None
            if py_decode is _wire.decode_request:
                if framed:
                    assert same(tuple(decoded[:7]), tuple(cpp_decoded[:7]))
                assert same(list(decoded.sensors), list(cpp_decoded[7]))  # type: ignore[union-attr]
            else:
                assert same(list(decoded.values), list(cpp_decoded[2]))  # type: ignore[union-attr]
                if framed:
                    assert decoded[:2] == cpp_decoded[:2]
                    assert same(decoded.period, cpp_decoded[3])  # type: ignore[union-attr]
        if status == _wire.OK and decoded is not None:
            if isinstance(decoded, _wire.Request):
                floats: tuple[float, ...] = decoded.sensors
            else:
                floats = (*decoded.values, decoded.period)
            assert all(math.isfinite(v) for v in floats)


@FUZZ
@given(data=st.binary(max_size=200), size=st.integers(-5, 400), framed=st.booleans())
def test_a_size_beyond_the_data_is_a_clear_error(data: bytes, size: int, framed: bool) -> None:
    """``size`` (a datagram's length as recv reported it) classifies a prefix
    of ``data``; one past its end, or negative, names both numbers."""
    for decode in (_wire.decode_request, _wire.decode_reply):
        if 0 <= size <= len(data):
            assert decode(data, framed, size) == decode(data[:size], framed)
        else:
            with pytest.raises(ValueError, match=rf"size {size} is outside the {len(data)} bytes"):
                decode(data, framed, size)
