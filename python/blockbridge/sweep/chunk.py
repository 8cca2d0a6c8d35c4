"""Running samples: what one Dask task (or the serial loop) does with a chunk of indices.

A task carries only plain data: the SweepSpec, sample indices and the nominal controller
design (made once per sweep by ``nominal_design``, a picklable factory over the designed
gains); it builds each sample's simulation itself and returns a small table (a list of rows).
A sample that fails, in its config (a drawn value outside its key's range), its design or its
run, is a row with its error and, when the run had started, the figures of what ran; it never
fails the chunk. That holds for whatever user code raises (a controller, a design, a metric),
SystemExit and other BaseExceptions included, but KeyboardInterrupt: Ctrl-C stops the sweep.
A chunk runs its samples one by one here (engine "single") or as the copies of bb.Batch
runs (``batch_engine``); ``engines.run_chunk`` picks, and the rows are the same.
"""

from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path
from typing import Any

from .. import case_study, plants_registry
from ..config import CaseConfig
from . import metrics, sampling
from .spec import SweepSpec

# Designs of samples that vary [controller] keys, already made in this process, per design
# config (a choice of gains is designed once per worker, not once per sample).
_DESIGNS: dict[tuple[str, str, str], case_study.Designed | None] = {}


def nominal_design(spec: SweepSpec) -> case_study.Designed | None:
    """The controller designed on the base case (the nominal rig), once per sweep: what every
    sample that varies no [controller] key runs. None where the samples are designed on their
    own configs (``redesign``, a plant whose pipeline shares no design) or where designing the base
    case fails (each sample then designs, and fails, as its own row says)."""
    if spec.redesign:
        return None
    try:
        base = sampling.design_config_of(spec, sampling.Sample(-1, {}, None))
        nominal: case_study.Designed | None = plants_registry.pipeline(base.plant_type).shared_design(base)
        return nominal
    except KeyboardInterrupt:
        raise
    except BaseException:
        return None


def run_sample(
    spec: SweepSpec,
    index: int,
    user: list[tuple[str, Any]] | None = None,
    *,
    nominal: case_study.Designed | None = None,
    progress: bool = False,
) -> tuple[Any, metrics.Row]:
    """(the case run, or None if it never started, and its row) of sample `index`."""
    s = sampling.sample(spec, index)
    row = first_columns(s)
    user = metrics.user_metrics(spec.metrics, base_folder(spec)) if user is None else user
    start = time.perf_counter()
    try:
        cfg, designed = configure(spec, s, nominal)
        start = time.perf_counter()  # the run's own time: a nominal design is made once per sweep
        case = case_study.run(cfg, progress=progress, designed=designed)
    except KeyboardInterrupt:
        raise
    except BaseException as err:  # SystemExit too: user code fails its sample, not the sweep
        return failed(row, err, time.perf_counter() - start)
    row["run_seconds"] = time.perf_counter() - start
    return case, measured(row, case, user)


def first_columns(s: sampling.Sample) -> metrics.Row:
    """A sample's row before it runs: its index, varied values and noise seed."""
    return {"sample": s.index, **s.values, "plant_seed": s.plant_seed}


def configure(
    spec: SweepSpec, s: sampling.Sample, nominal: case_study.Designed | None
) -> tuple[CaseConfig, case_study.Designed | None]:
    """The sample's validated config and the controller it runs (None: designed on its config).

    ConfigError for a drawn value outside its key's range; a design's own errors."""
    cfg = sampling.case_config_of(spec, s)
    if spec.redesign:
        return cfg, None  # designed on the sample's own config
    own = {k: v for k, v in s.values.items() if k.startswith("controller.")}
    if not own and nominal is not None:
        return cfg, nominal
    base = json.dumps(spec.document, sort_keys=True, default=str)
    key = (spec.source, hashlib.sha256(base.encode()).hexdigest(), repr(sorted(own.items())))
    if key not in _DESIGNS:
        # None from a pipeline that shares no design: the sample designs on its own config
        pipeline = plants_registry.pipeline(cfg.plant_type)
        _DESIGNS[key] = pipeline.shared_design(sampling.design_config_of(spec, s))
    return cfg, _DESIGNS[key]


def failed(row: metrics.Row, err: BaseException, seconds: float) -> tuple[Any, metrics.Row]:
    """(the partial case run or None, the row) of a sample that raised `err`."""
    case = getattr(err, "partial_case", None)
    if case is not None:  # the run started: what ran is still measured
        row.update(metrics.of_case(case))
    row.update({"stop": "error", "reason": "", "success": False} if case is None else {"success": False})
    row["error"] = one_line(err)
    row["run_seconds"] = seconds
    return case, row


def measured(row: metrics.Row, case: Any, user: list[tuple[str, Any]]) -> metrics.Row:
    """The row of a finished run: the case's metrics, then each user metric on its own (one
    that raises is the row's error and spoils no other)."""
    row.update(metrics.of_case(case))
    errors = []
    for name, function in user:
        try:
            row.update(metrics.apply_user([(name, function)], case))
        except KeyboardInterrupt:
            raise
        except BaseException as err:  # SystemExit too
            errors.append(f"metric {name}: {one_line(err)}")
    row["error"] = "; ".join(errors)
    row["success"] = row["success"] and not errors
    return row


def base_folder(spec: SweepSpec) -> Path | None:
    """The folder a [sweep] metrics reference's relative file is found in: the config's."""
    return Path(spec.source).parent if spec.source not in ("<config>", "<default>") else None


def one_line(err: BaseException) -> str:
    """An error as a row records it: its type and the first line of its message."""
    text = str(err).strip().splitlines()
    return f"{type(err).__name__}: {text[0]}" if text else type(err).__name__
