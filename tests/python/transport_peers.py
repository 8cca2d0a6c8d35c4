"""Controller blocks the transport tests serve from a second process.

Loaded by path (``python -m blockbridge.transport --controller
tests/python/transport_peers.py:NAME``), so it imports the example PID by path too.
"""

from __future__ import annotations

import importlib.util
import os
import time
from pathlib import Path
from typing import Any

import blockbridge as bb

_spec = importlib.util.spec_from_file_location(
    "transport_peers_python_pid", Path(__file__).resolve().parents[2] / "examples" / "python_pid.py"
)
assert _spec is not None and _spec.loader is not None
_pid_module = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_pid_module)
PythonPID = _pid_module.PythonPID


class SlowPID(PythonPID):
    """The example PID, answering `slow` steps `delay` seconds late."""

    def __init__(self, *, slow: list[int], delay: float, **gains: Any) -> None:
        super().__init__(**gains)
        self.slow, self.delay = set(slow), delay

    def outputs(self, ctx: bb.Context, u: dict, y: dict) -> None:
        super().outputs(ctx, u, y)
        if ctx.step in self.slow:
            time.sleep(self.delay)


class DiesAt(PythonPID):
    """The example PID whose process exits (no clean-up) at step `step`."""

    def __init__(self, *, step: int, **gains: Any) -> None:
        super().__init__(**gains)
        self.die_at = step

    def outputs(self, ctx: bb.Context, u: dict, y: dict) -> None:
        if ctx.step == self.die_at:
            os._exit(7)
        super().outputs(ctx, u, y)


class FullStateRecorder(bb.Block):
    """Reads all four plant signals; force = -K x; checks ctx; asks for a stop at step 250."""

    def __init__(self) -> None:
        signals = ("x", "x_dot", "phi", "phi_dot")
        super().__init__(inputs=dict.fromkeys(signals, 1), outputs={"force": 1}, state=2)
        self.k = (-70.7107, -37.8345, 105.5298, 20.9238)

    def initialize(self, ctx: bb.Context) -> None:
        ctx.state[:] = 0.0

    def outputs(self, ctx: bb.Context, u: dict, y: dict) -> None:
        x = (u["x"][0], u["x_dot"][0], u["phi"][0], u["phi_dot"][0])
        y["force"][0] = -sum(k * v for k, v in zip(self.k, x, strict=True))
        if ctx.step == 250:
            assert ctx.t == 0.25 and ctx.sample_period == 0.002 and ctx.dt == 0.001
            assert ctx.state[0] == 125.0 and ctx.state[1] == 0.248
            ctx.request_stop("the controller had enough")

    def update(self, ctx: bb.Context, u: dict) -> None:
        ctx.state[0] += 1.0
        ctx.state[1] = ctx.t


class HangsAt(PythonPID):
    """The example PID that stops answering at step `step` (it sleeps, alive)."""

    def __init__(self, *, step: int, **gains: Any) -> None:
        super().__init__(**gains)
        self.hang_at = step

    def outputs(self, ctx: bb.Context, u: dict, y: dict) -> None:
        if ctx.step == self.hang_at:
            time.sleep(60.0)
        super().outputs(ctx, u, y)


class StateFeedback(bb.Block):
    """u = -K x on the named sensors, clamped to +-limit, onto one actuator; counts its hits in ctx.state."""

    def __init__(self, *, k: list[float], sensors: list[str], actuator: str, limit: float) -> None:
        super().__init__(inputs=dict.fromkeys(sensors, 1), outputs={actuator: 1}, state=1)
        self.k, self.sensors, self.actuator, self.limit = list(k), list(sensors), actuator, limit

    def outputs(self, ctx: bb.Context, u: dict, y: dict) -> None:
        v = -sum(k * u[name][0] for k, name in zip(self.k, self.sensors, strict=True))
        y[self.actuator][0] = min(max(v, -self.limit), self.limit)

    def update(self, ctx: bb.Context, u: dict) -> None:
        ctx.state[0] += 1.0


class TwoPD(bb.Block):
    """Two sensors in (p1, p2), two actuators out (f1, f2): a PD on each, the
    derivative a backward difference kept in ctx.state."""

    def __init__(self, kp: float = 30.0, kd: float = 4.0) -> None:
        super().__init__(inputs={"p1": 1, "p2": 1}, outputs={"f1": 1, "f2": 1}, state=3)
        self.kp, self.kd = kp, kd

    def outputs(self, ctx: bb.Context, u: dict, y: dict) -> None:
        s = ctx.state
        for i, (p, f) in enumerate((("p1", "f1"), ("p2", "f2"))):
            rate = (u[p][0] - s[i]) / ctx.sample_period if s[2] else 0.0
            y[f][0] = -self.kp * u[p][0] - self.kd * rate

    def update(self, ctx: bb.Context, u: dict) -> None:
        ctx.state[0], ctx.state[1], ctx.state[2] = u["p1"][0], u["p2"][0], 1.0
