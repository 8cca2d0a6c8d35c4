"""What a sweep records of each run: one flat row of named values.

The cart-pole's come from the case study's own summary (case_study.summarize: settling by
blockbridge.settling's band, the rig's limits, peaks and force RMS), so a sweep's row and
``blockbridge run``'s summary.json say the same thing; another plant's from
mechanism_run.summarize (each signal's peak |value|; a success completed and reached its goal).
Every row has the run's ``verdict`` (blockbridge.verdict). ``log_sha256`` digests every logged
array, so a replay can show it reproduced the sample bit for bit. User metrics are
``module:function`` (or ``file.py:function``) called with the finished ``CaseRun``, returning
a number, a bool, a string or a dict of them (one column each, named ``function.key``).
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from .. import block_reference
from ..errors import BlockReferenceError, ConfigError
from ..result import Result
from ..verdict import GOAL_REACHED, NO_GOAL

Row = dict[str, Any]

# The cart-pole summary's scalars recorded per sample (the summary's own names).
CARTPOLE_COLUMNS = (
    "within_rig_limits",
    "upright",
    "peak_abs_phi_rad",
    "peak_abs_x_m",
    "rms_force_n",
    "peak_abs_force_n",
    "peak_abs_controller_force_n",
    "track_used",
    "force_used",
)


def log_digest(result: Result) -> str:
    """sha256 over the time vector and every logged signal's bytes, in log order."""
    digest = hashlib.sha256(np.ascontiguousarray(result.t, dtype=np.float64).tobytes())
    for name in result.names:
        digest.update(name.encode())
        digest.update(np.ascontiguousarray(result[name], dtype=np.float64).tobytes())
    return digest.hexdigest()


def of_case(case: Any) -> Row:
    """The row of a finished (or partial) case run: stop, success and the summary's figures."""
    s = case.summary
    judged = s.get("goal", {}).get("verdict", NO_GOAL)  # (a registered pipeline's may have none)
    row: Row = {"stop": s["stop"], "reason": s["reason"] or "", "verdict": judged}
    if "signals" in s:  # another plant: each logged signal's peak; a success reached its goal
        row["success"] = s["stop"] == "completed" and judged in (GOAL_REACHED, NO_GOAL)
        for name, v in s["signals"].items():
            row[f"peak_abs_{name}"] = _float(v["peak_abs"])
    else:
        recovered = all(d["recovered"] for d in s["disturbances"])
        row["success"] = bool(s["within_rig_limits"] and recovered)
        for key in CARTPOLE_COLUMNS:
            row[key] = s[key] if isinstance(s[key], bool) else _float(s[key])
        for i, d in enumerate(s["disturbances"]):
            row[f"d{i}_settled"] = d["settling_time"] is not None
            row[f"d{i}_settling_time_s"] = _float(d["settling_time"])
            row[f"d{i}_recovered"] = bool(d["recovered"])
            row[f"d{i}_peak_abs_x_m"] = _float(d["peak_abs_x_m"])
    row["steps"] = int(s["steps"])
    row["log_sha256"] = log_digest(case.result)
    return row


def user_metrics(references: tuple[str, ...], base: Path | None) -> list[tuple[str, Callable[..., Any]]]:
    """The [sweep] metrics functions, imported (a bad reference: ConfigError naming it)."""
    out = []
    for reference in references:
        try:
            out.append((reference.rpartition(":")[2], block_reference.load_function(reference, base)))
        except BlockReferenceError as err:
            raise ConfigError(f"config [sweep] metrics: {err}") from None
        except KeyboardInterrupt:
            raise
        except BaseException as err:  # the module raised (SystemExit included) as it was imported
            text = str(err).strip().splitlines()
            raise ConfigError(
                f"config [sweep] metrics: {reference!r}: importing it raised {type(err).__name__}"
                + (f": {text[0]}" if text else "")
            ) from err
    return out


def apply_user(functions: list[tuple[str, Callable[..., Any]]], case: Any) -> Row:
    """Each user metric's value(s) for a run."""
    row: Row = {}
    for name, function in functions:
        value = function(case)
        if isinstance(value, dict):
            row.update({f"{name}.{k}": _plain(v, f"{name}.{k}") for k, v in value.items()})
        else:
            row[name] = _plain(value, name)
    return row


def _plain(value: Any, name: str) -> Any:
    if isinstance(value, bool | str):
        return value
    if isinstance(value, int | float | np.integer | np.floating):
        return float(value)
    raise TypeError(f"metric {name!r} returned {type(value).__name__}; expected a number, bool or str")


def _float(value: Any) -> float:
    return math.nan if value is None else float(value)
