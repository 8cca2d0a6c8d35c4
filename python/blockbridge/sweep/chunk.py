"""Running samples: what one Dask task (or the serial loop) does with a chunk of indices.

A task carries only the SweepSpec (plain data) and sample indices; it builds each sample's
simulation itself and returns a small table (a list of rows). A sample that fails, in its
config (a drawn value outside its key's range), its design or its run, is a row with its
error and, when the run had started, the figures of what ran; it never fails the chunk.
"""

from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path
from typing import Any

from .. import _core, case_study, models
from ..config import CaseConfig
from . import metrics, sampling
from .spec import SweepSpec

# Controller designs already made in this process, per design config: a nominal design is
# made once per worker, not once per sample (the cascade's tuner takes a while).
_DESIGNS: dict[tuple[str, str, str], case_study.Designed] = {}


def run_chunk(spec: SweepSpec, indices: list[int]) -> list[metrics.Row]:
    """The rows of samples `indices` (in that order)."""
    user = metrics.user_metrics(spec.metrics, _base(spec))
    return [run_sample(spec, i, user)[1] for i in indices]


def run_sample(
    spec: SweepSpec, index: int, user: list[tuple[str, Any]] | None = None, *, progress: bool = False
) -> tuple[Any, metrics.Row]:
    """(the case run, or None if it never started, and its row) of sample `index`."""
    s = sampling.sample(spec, index)
    row: metrics.Row = {"sample": index, **s.values, "plant_seed": s.plant_seed}
    user = metrics.user_metrics(spec.metrics, _base(spec)) if user is None else user
    case = None
    start = time.perf_counter()
    try:
        cfg = sampling.case_config_of(spec, s)
        designed = _design(spec, s, cfg)
        start = time.perf_counter()  # the run's own time: a nominal design is made once per process
        case = case_study.run(cfg, progress=progress, designed=designed)
    except Exception as err:
        case = getattr(err, "partial_case", None)
        if case is not None:  # the run started: what ran is still measured
            row.update(metrics.of_case(case))
        row.update({"stop": "error", "reason": "", "success": False} if case is None else {"success": False})
        row["error"] = _one_line(err)
        row["run_seconds"] = time.perf_counter() - start
        return case, row
    row["run_seconds"] = time.perf_counter() - start
    row.update(metrics.of_case(case))
    errors = []
    for name, function in user:  # each user metric on its own: one that raises spoils no other
        try:
            row.update(metrics.apply_user([(name, function)], case))
        except Exception as err:
            errors.append(f"metric {name}: {_one_line(err)}")
    row["error"] = "; ".join(errors)
    row["success"] = row["success"] and not errors
    return case, row


def _design(spec: SweepSpec, s: sampling.Sample, cfg: CaseConfig) -> case_study.Designed | None:
    """The controller the sample runs: the nominal design (made once per process), or its own."""
    if cfg.plant_type != case_study.CARTPOLE or spec.redesign:
        return None  # designed on the sample's own config (another plant: by mechanism_run)
    own = {k: v for k, v in s.values.items() if k.startswith("controller.")}
    base = json.dumps(spec.document, sort_keys=True, default=str)
    key = (spec.source, hashlib.sha256(base.encode()).hexdigest(), repr(sorted(own.items())))
    if key not in _DESIGNS:
        design = sampling.design_config_of(spec, s)
        params = models.params_of(_core.CartPole(dt=design.dt, **design.plant))
        _DESIGNS[key] = case_study.controller_factory(design, params)
    return _DESIGNS[key]


def _base(spec: SweepSpec) -> Path | None:
    return Path(spec.source).parent if spec.source not in ("<config>", "<default>") else None


def _one_line(err: BaseException) -> str:
    text = str(err).strip().splitlines()
    return f"{type(err).__name__}: {text[0]}" if text else type(err).__name__
