"""The run's status line: the time while it goes, then when and why it ended (the page and the terminal).

running: t = 1.234 s
recorded run: t = 1.250 s (blockbridge view --log: the time its slider shows)
completed at t = 10.000 s
stopped at t = 0.700 s: track limit: |x| = 0.403948 m > 0.4 m at t = 0.7 s
stopped at t = 3.000 s: stopped from the viewer; verdict: goal reached
"""

from __future__ import annotations

import re
from typing import Any

# How each way a run ends (bb.Result.stop) reads in "<verb> at t = ...".
ENDED = {
    "completed": "completed",
    "stop condition": "stopped",
    "interrupted": "interrupted",
    "error": "failed",
}


def running(t: float, *, paused: bool = False) -> str:
    """The line while a run goes."""
    return f"{'paused' if paused else 'running'}: t = {t:.3f} s"


def recorded(t: float) -> str:
    """The line of a recorded run's page (``blockbridge view --log``) at the time shown."""
    return f"recorded run: t = {t:.3f} s"


def ended_at(t: float) -> str:
    """The line once a run has ended, before its result says why (``ended``)."""
    return f"ended at t = {t:.3f} s"


def ended(result: Any, verdict: str | None = None) -> str:
    """When and why `result` (a bb.Result) ended, and the run's verdict if it has one."""
    t_end = result.metadata.get("t_end", float(result.t[-1]) if len(result.t) else 0.0)
    line = f"{ENDED.get(result.stop, result.stop)} at t = {float(t_end):.3f} s"
    if result.reason:
        line += f": {result.reason}"
    if result.stop == "error" and result.block:
        line += f" (block {result.block!r})"
    if verdict:
        line += f"; verdict: {verdict}"
    return line


def markdown(line: str) -> str:
    """`line` in bold on the page, its Markdown characters taken literally (``|x|``, ``N*s``)."""
    return "**" + re.sub(r"([\\`*_{}\[\]()#+\-!|<>~])", r"\\\1", line) + "**"
