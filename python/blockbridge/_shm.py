"""The controller's end of the shared-memory channel, in Python.

The same segment and sequence protocol as the C++ channel
(cpp/transport/include/bb/transport/shm_channel.hpp documents both; the
offsets, size, magic and version come from the C++ struct through
``_core._transport_shm_layout()``): this side creates ``/dev/shm/NAME``
(what ``shm_open("/NAME")`` opens on Linux) for its counts of sensor and
actuator values, waits for ``req_seq`` to change (spinning, then sleeping
on a futex through ``syscall(SYS_futex)`` via ctypes), copies the request
and checks ``req_begin`` (a seqlock), then writes the actuator values and
``rep_seq`` and wakes the plant if it sleeps. A plant of other counts
refuses the segment, naming both.

Words are read and written through typed memoryviews (one aligned load or
store each); ordering relies on x86-64's total store order, plus a locked
instruction (a Lock round trip) between storing ``rep_seq`` and loading
``rep_waiting``. Other architectures are refused.
"""

from __future__ import annotations

import contextlib
import ctypes
import mmap
import os
import platform
import sys
import threading
import time
from collections.abc import Sequence

import numpy as np

from . import _core
from ._wire import DEFAULT_SHAPE, check_shape

_CPP = _core._transport_shm_layout()
SIZE: int = _CPP["sizeof"]
SHM_MAGIC: int = _CPP["magic_value"]  # "BBS1"
SHM_VERSION: int = _CPP["version_value"]
STATE_READY: int = _CPP["state_ready"]
STATE_CLOSED: int = _CPP["state_closed"]

# Byte offsets of the fields, the C++ struct's.
LAYOUT: dict[str, int] = {
    k: v
    for k, v in _CPP.items()
    if k not in ("sizeof", "magic_value", "version_value", "state_ready", "state_closed")
}
_WIDE = ("step", "t", "period", "dt", "sensors", "actuators", "rep_period")
_U32 = {k: v // 4 for k, v in LAYOUT.items() if k not in _WIDE}
_SLICE = 0.002  # s: a sleep is cut into slices to look at the plant between them
_PAUSE_SPIN = 5e-6  # s of plain spinning before yielding between looks

_FUTEX_WAIT, _FUTEX_WAKE = 0, 1
_SYS_FUTEX = {"x86_64": 202}


class _Timespec(ctypes.Structure):
    _fields_ = [("tv_sec", ctypes.c_long), ("tv_nsec", ctypes.c_long)]


def segment_path(name: str) -> str:
    """'/dev/shm/NAME' for 'NAME' or '/NAME' (the C++ side's rules)."""
    bare = name[1:] if name.startswith("/") else name
    allowed = set("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789._-")
    if not bare or len(bare) > 200 or not set(bare) <= allowed or bare in (".", ".."):
        raise ValueError(f"{name!r} is not a shared-memory name: 1..200 characters of A-Z a-z 0-9 . _ -")
    return "/dev/shm/" + bare


def _alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass
    try:  # an exited process not yet reaped (a zombie) still answers kill()
        with open(f"/proc/{pid}/stat", "rb") as f:
            stat = f.read()
    except OSError:
        return True
    state = stat[stat.rfind(b")") + 2 : stat.rfind(b")") + 3]
    return state not in (b"Z", b"X")


class ShmEndpoint:
    """The controller's end: creates the segment; ``close()`` marks it closed and unlinks it."""

    TIMEOUT, PLANT_GONE, REQUEST = "timeout", "plant gone", "request"

    def __init__(self, name: str, shape: tuple[int, int] = DEFAULT_SHAPE) -> None:
        self.shape = check_shape(shape)
        machine = platform.machine()
        if machine not in _SYS_FUTEX:
            raise OSError(f"blockbridge's Python shared-memory peer needs x86-64 (this is {machine})")
        self.path = segment_path(name)
        self.name = "/" + self.path.rsplit("/", 1)[1]
        fd = self._create()
        try:
            os.ftruncate(fd, SIZE)
            self._mm = mmap.mmap(fd, SIZE)
        finally:
            os.close(fd)
        self._u32 = memoryview(self._mm).cast("I")
        self._i32 = memoryview(self._mm).cast("i")
        self._f64 = memoryview(self._mm).cast("d")
        self._i64 = memoryview(self._mm).cast("q")
        n, m = self.shape
        self.sensors = np.frombuffer(self._mm, dtype=np.float64, count=n, offset=LAYOUT["sensors"])
        self.actuators = np.frombuffer(self._mm, dtype=np.float64, count=m, offset=LAYOUT["actuators"])
        self.copy = np.zeros(n)  # the sensors of the last request, copied out of the segment
        self.head: tuple[int, int, int, float, float, float] = (0, 0, 0, 0.0, 0.0, 0.0)
        self._libc = ctypes.CDLL(None, use_errno=True)
        self._syscall = self._libc.syscall
        self._syscall.restype = ctypes.c_long
        self._sys_futex = _SYS_FUTEX[machine]
        self._words = {k: ctypes.c_uint32.from_buffer(self._mm, LAYOUT[k]) for k in ("req_seq", "rep_seq")}
        self._addr = {k: ctypes.c_void_p(ctypes.addressof(w)) for k, w in self._words.items()}
        self._timespec = _Timespec()
        self._fence_lock = threading.Lock()
        u = self._u32
        u[_U32["magic"]] = SHM_MAGIC
        u[_U32["version"]] = SHM_VERSION
        u[_U32["size"]] = SIZE
        self._i32[_U32["controller_pid"]] = os.getpid()
        u[_U32["sensor_count"]], u[_U32["actuator_count"]] = n, m
        self._last = u[_U32["req_seq"]]
        u[_U32["state"]] = STATE_READY  # last: the plant may attach from here on
        self._closed = False

    def _create(self) -> int:
        flags = os.O_CREAT | os.O_EXCL | os.O_RDWR | getattr(os, "O_CLOEXEC", 0)
        try:
            return os.open(self.path, flags, 0o600)
        except FileExistsError:
            pass
        # A leftover of a controller that died is replaced; a live one, or a
        # file that is not a blockbridge segment, is left alone.
        with open(self.path, "rb") as f:
            head = f.read(24)
        at_state, at_pid = LAYOUT["state"], LAYOUT["controller_pid"]
        if len(head) >= 24 and int.from_bytes(head[0:4], sys.byteorder) == SHM_MAGIC:
            state = int.from_bytes(head[at_state : at_state + 4], sys.byteorder)
            pid = int.from_bytes(head[at_pid : at_pid + 4], sys.byteorder, signed=True)
            if state == STATE_READY and _alive(pid):
                raise FileExistsError(f"shared memory {self.name!r} is in use by controller process {pid}")
        elif os.path.getsize(self.path) != 0:
            raise FileExistsError(f"shared memory {self.name!r} exists and is not a blockbridge segment")
        os.unlink(self.path)
        return os.open(self.path, flags, 0o600)

    # -- futex -----------------------------------------------------------
    def _futex_wait(self, word: str, expected: int, timeout: float) -> None:
        ts = self._timespec
        ts.tv_sec = int(timeout)
        ts.tv_nsec = int((timeout - int(timeout)) * 1e9)
        self._syscall(
            self._sys_futex,
            self._addr[word],
            _FUTEX_WAIT,
            ctypes.c_uint32(expected),
            ctypes.byref(ts),
            None,
            0,
        )

    def _futex_wake(self, word: str) -> None:
        self._syscall(self._sys_futex, self._addr[word], _FUTEX_WAKE, 1 << 30, None, None, 0)

    def plant_alive(self) -> bool:
        """False only when a plant attached and its process is gone."""
        pid = self._i32[_U32["plant_pid"]]
        return pid == 0 or _alive(pid)

    # -- protocol --------------------------------------------------------
    def wait_request(self, deadline: float, spin: float) -> tuple[str, int]:
        """Waits (time.perf_counter deadline) for the next request.

        Returns (REQUEST, n) once request n is copied out into ``self.head``
        (kind, flags, step, t, period, dt) and ``self.copy`` (the sensors);
        or (TIMEOUT | PLANT_GONE, 0).
        """
        u = self._u32
        seq_i, begin_i = _U32["req_seq"], _U32["req_begin"]
        clock = time.perf_counter
        yield_core = os.sched_yield
        while True:
            last = self._last
            if u[seq_i] == last:
                # Spin a few microseconds, then yield between looks (a peer on
                # this core gets to run), then sleep on the futex.
                now = clock()
                spin_end = min(deadline, now + spin)
                pause_end = min(spin_end, now + _PAUSE_SPIN)
                while u[seq_i] == last and clock() < pause_end:
                    pass
                while u[seq_i] == last and clock() < spin_end:
                    yield_core()
            if u[seq_i] == last:
                status = self._sleep(last, deadline)
                if status is not None:
                    return status, 0
            s = u[seq_i]
            np.copyto(self.copy, self.sensors)
            head = (
                u[_U32["req_kind"]],
                u[_U32["req_flags"]],
                self._i64[LAYOUT["step"] // 8],
                self._f64[LAYOUT["t"] // 8],
                self._f64[LAYOUT["period"] // 8],
                self._f64[LAYOUT["dt"] // 8],
            )
            if u[begin_i] != s:
                continue  # the plant began a newer request while this was copied
            self._last = s
            self.head = head
            return self.REQUEST, s

    def _sleep(self, last: int, deadline: float) -> str | None:
        u = self._u32
        seq_i, waiting_i = _U32["req_seq"], _U32["req_waiting"]
        u[waiting_i] = 1  # futex_wait's own barrier orders this before its check
        try:
            while u[seq_i] == last:
                left = deadline - time.perf_counter()
                if left <= 0:
                    return self.TIMEOUT
                self._futex_wait("req_seq", last, min(left, _SLICE))
                if u[seq_i] == last and not self.plant_alive():
                    return self.PLANT_GONE
        finally:
            u[waiting_i] = 0
        return None

    def reply(self, n: int, flags: int, values: Sequence[float] | None, period: float = 0.0) -> None:
        """Writes the reply to request n: its actuator values (None: zeros;
        ``period``: the controller's own sample period, 0 for none), and wakes
        the plant if it sleeps."""
        u = self._u32
        u[_U32["rep_flags"]] = flags
        if values is None:
            self.actuators[:] = 0.0
        else:
            self.actuators[:] = values
        self._f64[LAYOUT["rep_period"] // 8] = period
        u[_U32["rep_seq"]] = n
        self._fence_lock.acquire()  # a locked instruction: orders the store above before the load below
        self._fence_lock.release()
        if u[_U32["rep_waiting"]]:
            self._futex_wake("rep_seq")

    def close(self) -> None:
        """Marks the segment closed, wakes the plant, unmaps and unlinks it."""
        if self._closed:
            return
        self._closed = True
        self._u32[_U32["state"]] = STATE_CLOSED
        self._futex_wake("rep_seq")
        del self._words, self._addr, self.sensors, self.actuators
        for view in (self._u32, self._i32, self._f64, self._i64):
            view.release()
        with contextlib.suppress(BufferError):  # someone still holds a view; the mapping goes with it
            self._mm.close()
        with contextlib.suppress(FileNotFoundError):
            os.unlink(self.path)
