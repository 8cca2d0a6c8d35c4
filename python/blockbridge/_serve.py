"""The request loops behind blockbridge.transport.serve: a bb.Block driven by
a plant's requests over UDP (raw or framed) or shared memory, with the same
call semantics as inside the engine."""

from __future__ import annotations

import contextlib
import math
import socket
import struct
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _wire
from ._ports import PortMap
from ._shm import ShmEndpoint
from .block import Block

PLANT_SIGNALS = ("x", "x_dot", "phi", "phi_dot")
_HEAD = struct.Struct("<IHBBQqddd")  # the framed request without its sensors
RAW_NEW_RUN_GAP = 0.5  # s: raw UDP, a request after this much silence starts a new run
# s: framed UDP, a run whose plant went silent this long without a bye (it
# died) may be replaced by a first hit from another address. (The C++
# UdpServer: the same values, cpp/transport/src/serve_timing.hpp.)
SESSION_SILENCE = 2.0
_POLL = 0.05  # s: the longest a UDP wait lasts before Python looks at signals (Ctrl-C)


class ServeContext:
    """``ctx`` of a served block: the same attributes as inside the engine."""

    __slots__ = ("_stop", "dt", "params", "sample_period", "state", "step", "t")

    def __init__(self) -> None:
        self.t = 0.0
        self.step = 0
        self.dt = 0.0
        self.sample_period = 0.0
        self.state = np.zeros(0)
        self.params: dict[str, np.ndarray] = {}
        self._stop: str | None = None

    def request_stop(self, reason: str) -> None:
        """Asks the plant to end the run after this step (framed UDP and shm)."""
        if self._stop is None:
            self._stop = str(reason)


@dataclass
class ServeStats:
    """What ``serve`` did: runs started, requests answered, why it ended.

    ``end`` is "bye" (the plant ended its runs), "steps" (``steps`` answered),
    "idle" (no request for ``idle_timeout``) or "plant gone" (shm: the
    plant's process exited). ``dropped`` counts requests that were not
    answered, by class: "short", "long", "bad magic", "bad version",
    "bad kind", "non-finite", "foreign" (another sender while a run is
    live, a first hit included: a run is never taken over) and
    "stale" (a sequence number older than the last answered).
    """

    runs: int = 0
    requests: int = 0
    resent: int = 0
    end: str = ""
    dropped: dict[str, int] = field(default_factory=dict)

    def drop(self, why: str) -> None:
        self.dropped[why] = self.dropped.get(why, 0) + 1


def _callback(block: Block, name: str) -> Callable[..., Any] | None:
    fn = getattr(type(block), name, None)
    if fn is None or getattr(fn, "_bb_noop", False):
        return None
    return getattr(block, name)


class _Served:
    """A block driven by requests instead of the engine."""

    def __init__(self, block: Block, sensors: np.ndarray) -> None:
        if not isinstance(block, Block) or not hasattr(block, "_inputs"):
            raise TypeError(
                f"serve takes a bb.Block (that called super().__init__), got {type(block).__name__}"
            )
        if getattr(block, "_bb_compiled", False):
            raise TypeError(
                f"block {block.name!r} is a bb.CompiledBlock, which runs inside a Simulation only; "
                "serve a bb.Block (the same bodies in the fast style run as one)"
            )
        self.block = block
        inputs = block.input_widths
        unknown = [n for n in inputs if n not in PLANT_SIGNALS]
        if unknown:
            raise ValueError(
                f"block {block.name!r}: inputs {unknown} are not plant signals {list(PLANT_SIGNALS)}"
            )
        wide = [n for n, w in inputs.items() if w != 1]
        if wide:
            raise ValueError(f"block {block.name!r}: inputs {wide} must have width 1")
        outputs = block.output_widths
        if "force" in outputs:
            force_port = "force"
        elif len(outputs) == 1:
            force_port = next(iter(outputs))
        else:
            raise ValueError(
                f"block {block.name!r}: needs an output 'force' (or exactly one output), has {list(outputs)}"
            )
        if outputs[force_port] != 1:
            raise ValueError(f"block {block.name!r}: output {force_port!r} must have width 1")
        if block._offset != 0.0:
            raise ValueError(
                f"block {block.name!r}: sample_time offset {block._offset} cannot be served: the plant "
                "learns only the period (serve a block with offset 0)"
            )
        # Sent in every reply (framed, shm): the plant adopts it or refuses a mismatch.
        self.own_period = float(block._period)
        views = {}
        for name in inputs:
            i = PLANT_SIGNALS.index(name)
            view = sensors[i : i + 1]
            view.flags.writeable = False
            views[name] = view
        self.y_arrays = {name: np.zeros(width) for name, width in outputs.items()}
        self.u = PortMap(views)
        self.y = PortMap(self.y_arrays)
        self.force = self.y_arrays[force_port]
        self.ctx = ServeContext()
        self._initialize = _callback(block, "initialize")
        self._outputs = _callback(block, "outputs")
        self._update = _callback(block, "update")
        self._terminate = _callback(block, "terminate")
        self.running = False

    def period_for(self, requested: float, dt: float) -> float:
        """ctx.sample_period: the block's own period, else the plant's (0 from
        a plant that adopts the block's), else the base step."""
        if self.own_period > 0.0:
            return self.own_period
        return requested if requested > 0.0 else dt

    def begin(self, period: float, dt: float) -> None:
        ctx = self.ctx
        ctx.t, ctx.step, ctx.sample_period, ctx.dt = 0.0, 0, period, dt
        ctx.state = np.array(self.block._state, dtype=np.float64)
        ctx.params = {k: np.array(v, dtype=np.float64) for k, v in self.block._params.items()}
        ctx._stop = None
        for array in self.y_arrays.values():
            array[:] = 0.0
        self.running = True
        if self._initialize is not None:
            self._initialize(ctx)

    def outputs(self) -> float:
        if self._outputs is not None:
            self._outputs(self.ctx, self.u, self.y)
        return float(self.force[0])

    def update(self) -> None:
        if self._update is not None:
            self._update(self.ctx, self.u)

    def end(self) -> None:
        if self.running:
            self.running = False
            if self._terminate is not None:
                self._terminate(self.ctx)

    def reply_flags(self) -> int:
        return _wire.FLAG_STOP_REQUESTED if self.ctx._stop is not None else 0


@dataclass(frozen=True)
class _Limits:
    steps: int | None
    runs: int | None
    idle: float | None
    spin: float
    raw_period: float


def _fail(served: _Served, notify: Callable[[], object] | None) -> None:
    """After a callback raised: tell the plant, end the run (the error propagates)."""
    if notify is not None:
        with contextlib.suppress(OSError):
            notify()
    try:
        served.end()
    except Exception as err:  # the first error is the one to report
        warnings.warn(f"terminate() also failed: {err!r}", RuntimeWarning, stacklevel=3)


def _outputs(
    served: _Served,
    starts: bool,
    t: float,
    step: int,
    period: float,
    dt: float,
    notify: Callable[[], object] | None,
) -> float:
    """One hit's outputs (beginning a run first when `starts`); if a callback
    raises, `notify` tells the plant and the run ends."""
    try:
        if starts:
            served.begin(period, dt)
        ctx = served.ctx
        ctx.t, ctx.step, ctx.sample_period, ctx.dt = t, step, period, dt
        return served.outputs()
    except BaseException:
        _fail(served, notify)
        raise


def _update(served: _Served) -> None:
    """One hit's update, after its force went back."""
    try:
        served.update()
    except BaseException:
        _fail(served, None)
        raise


def _serve_udp(
    sock: socket.socket,
    framed: bool,
    reply_to: tuple[str, int] | None,
    block: Block,
    limits: _Limits,
    stats: ServeStats,
) -> None:
    buf = bytearray(_wire.MAX_DATAGRAM * 4)
    sensors = np.frombuffer(buf, dtype="<f8", count=4, offset=48 if framed else 0)
    served = _Served(block, sensors)
    expected = _wire.FRAMED_REQUEST_SIZE if framed else _wire.RAW_REQUEST_SIZE
    other_size = _wire.RAW_REQUEST_SIZE if framed else _wire.FRAMED_REQUEST_SIZE
    hinted = warned_foreign = False
    sock.settimeout(None)
    # Waits are cut into slices so a Ctrl-C delivered to another thread is
    # seen (Python runs its handler, KeyboardInterrupt) within _POLL.
    poll = max(min(limits.idle if limits.idle is not None else _POLL, _POLL), 1e-3)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVTIMEO, struct.pack("ll", int(poll), int(poll % 1 * 1e6)))
    session_silence = SESSION_SILENCE if framed else RAW_NEW_RUN_GAP
    recv, send = sock.recvfrom_into, sock.sendto
    head, isfinite, magic, version = _HEAD.unpack_from, math.isfinite, _wire.MAGIC, _wire.VERSION
    encode_reply = _wire.encode_reply
    plant: Any = None
    last_seq = -1

    own_period = served.own_period

    def tell_failed() -> None:  # reads this iteration's seq and sender
        send(encode_reply(_wire.FLAG_CONTROLLER_FAILED, seq, 0.0, True, own_period), reply_to or sender)

    last_reply = b""
    raw_step = 0
    byes = 0
    idle_since = time.monotonic()
    try:
        while True:
            try:
                n, sender = recv(buf)
            except (BlockingIOError, TimeoutError):
                if limits.idle is not None and time.monotonic() - idle_since >= limits.idle:
                    stats.end = "idle"
                    return
                continue
            except ConnectionRefusedError:  # an ICMP error for an earlier reply: the plant is gone
                continue
            if n != expected:
                stats.drop(_wire.SHORT if n < expected else _wire.LONG)
                if n == other_size and not hinted:
                    hinted = True
                    mode = "framed" if framed else "raw"
                    warnings.warn(
                        f"serve ({mode}) got {n}-byte datagrams: is the plant in the other mode?",
                        RuntimeWarning,
                        stacklevel=3,
                    )
                continue
            if framed:
                m, v, kind, flags, seq, step, t, period, dt = head(buf)
                if m != magic:
                    stats.drop(_wire.BAD_MAGIC)
                    continue
                if v != version:
                    stats.drop(_wire.BAD_VERSION)
                    if not hinted:
                        hinted = True
                        warnings.warn(
                            f"serve got protocol version {v} requests (this is version {version}): "
                            "update blockbridge at both ends",
                            RuntimeWarning,
                            stacklevel=3,
                        )
                    continue
                if kind != _wire.KIND_STEP and kind != _wire.KIND_BYE:
                    if kind != _wire.KIND_PROBE:
                        stats.drop(_wire.BAD_KIND)
                    continue  # a probe only checks that this port is open
                first = flags & _wire.FLAG_FIRST_HIT
            else:
                # No header, no run boundaries: a request after a silence of
                # RAW_NEW_RUN_GAP (the plant finished a run) starts a new one.
                first = not served.running or time.monotonic() - idle_since >= RAW_NEW_RUN_GAP
                if first:
                    raw_step = 0
                kind, flags, seq = _wire.KIND_STEP, 0, raw_step
                step, t, period, dt = (
                    raw_step,
                    raw_step * limits.raw_period,
                    limits.raw_period,
                    limits.raw_period,
                )
            if not (
                isfinite(sensors[0])
                and isfinite(sensors[1])
                and isfinite(sensors[2])
                and isfinite(sensors[3])
            ) or (framed and not (isfinite(t) and isfinite(period) and isfinite(dt))):
                stats.drop(_wire.NON_FINITE)
                continue
            if served.running and sender != plant and time.monotonic() - idle_since < session_silence:
                # The run belongs to the address that started it (see the
                # trust model in README): a first hit from anyone else
                # does not take it over.
                stats.drop("foreign")
                if first and not warned_foreign:
                    warned_foreign = True
                    warnings.warn(
                        f"serve: refused a new run from {sender[0]}:{sender[1]} while the run of "
                        f"{plant[0]}:{plant[1]} is live (counted as foreign)",
                        RuntimeWarning,
                        stacklevel=3,
                    )
                continue
            idle_since = time.monotonic()
            if kind == _wire.KIND_BYE:
                if served.running and sender == plant:
                    served.end()
                    byes += 1
                    if limits.runs is not None and byes >= limits.runs:
                        stats.end = "bye"
                        return
                continue
            if framed and served.running and not first:
                if seq == last_seq:  # the plant sent it again: the same answer, no second call
                    send(last_reply, reply_to or sender)
                    stats.resent += 1
                    continue
                if seq < last_seq:
                    stats.drop("stale")
                    continue
            starts = first or not served.running
            if starts:
                served.end()
                plant = sender
                stats.runs += 1
            if framed:
                period = served.period_for(period, dt)
            force = _outputs(served, starts, t, step, period, dt, tell_failed if framed else None)
            last_reply = encode_reply(served.reply_flags(), seq, force, framed, own_period)
            send(last_reply, reply_to or sender)
            last_seq = seq
            raw_step += 1
            _update(served)
            stats.requests += 1
            if limits.steps is not None and stats.requests >= limits.steps:
                stats.end = "steps"
                return
    finally:
        served.end()


def _serve_shm(ep: ShmEndpoint, block: Block, limits: _Limits, stats: ServeStats) -> None:
    served = _Served(block, ep.copy)
    byes = 0
    clock = time.perf_counter
    forever = math.inf

    def tell_failed() -> None:  # reads this iteration's slot n
        ep.reply(n, _wire.FLAG_CONTROLLER_FAILED, 0.0, served.own_period)

    try:
        while True:
            deadline = forever if limits.idle is None else clock() + limits.idle
            status, n = ep.wait_request(deadline, limits.spin)
            if status == ep.TIMEOUT:
                stats.end = "idle"
                return
            if status == ep.PLANT_GONE:
                stats.end = "plant gone"
                return
            kind, flags, step, t, period, dt = ep.head
            if kind == _wire.KIND_BYE:
                if served.running:
                    served.end()
                    byes += 1
                    if limits.runs is not None and byes >= limits.runs:
                        stats.end = "bye"
                        return
                continue
            starts = flags & _wire.FLAG_FIRST_HIT or not served.running
            if starts:
                served.end()
                stats.runs += 1
            period = served.period_for(period, dt)
            force = _outputs(served, bool(starts), t, step, period, dt, tell_failed)
            ep.reply(n, served.reply_flags(), force, served.own_period)
            _update(served)
            stats.requests += 1
            if limits.steps is not None and stats.requests >= limits.steps:
                stats.end = "steps"
                return
    finally:
        served.end()
