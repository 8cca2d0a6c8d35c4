"""What an FMU block exchanges with its FMU, read from the modelDescription.xml and checked.

Every check names the FMU file and the variable: an unknown name (with the names there
are), a wrong causality, a type the block cannot carry, a communication step the FMU
cannot take. Nothing here loads the FMU's binary.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .._core import DiagramError, ParameterError

# A block port carries float64: the FMU types that are exactly that.
REAL_TYPES = {2: "Real", 3: "Float64"}
# Parameter start values may also be integers or booleans (set through their own calls).
INTEGER_TYPES = {2: "Integer", 3: "Int32"}
BOOLEAN_TYPE = "Boolean"


@dataclass(frozen=True)
class Parameter:
    """One start value set before initialization."""

    name: str
    value_reference: int
    kind: str  # "real", "integer" or "boolean": which fmiXSet... call sets it
    value: float | int | bool


@dataclass(frozen=True)
class FmuInterface:
    """The checked description of one co-simulation FMU as a block sees it."""

    path: Path
    fmi_major: int  # 2 or 3
    model_identifier: str
    instantiation_token: str  # FMI 2.0's guid
    step_size: float  # the communication step: the block's sample period
    input_ports: tuple[str, ...]
    input_refs: tuple[int, ...]
    output_ports: tuple[str, ...]
    output_refs: tuple[int, ...]
    parameters: tuple[Parameter, ...]


def _ports(
    spec: Sequence[str] | Mapping[str, str] | None, default: list[str], kind: str, fmu: Path
) -> dict[str, str]:
    """port name -> FMU variable name; a sequence of names maps each to a port of its name."""
    if spec is None:
        return {name: name for name in default}
    if isinstance(spec, str):
        raise DiagramError(
            f"FMU {str(fmu)!r}: {kind}s = {spec!r} is a string; expected a list of variable names "
            "or a mapping of port name -> variable name"
        )
    pairs = list(spec.items()) if isinstance(spec, Mapping) else [(name, name) for name in spec]
    for port, variable in pairs:
        if not isinstance(port, str) or not port or not isinstance(variable, str) or not variable:
            raise DiagramError(
                f"FMU {str(fmu)!r}: {kind} {port!r} -> {variable!r}: port and variable names must be "
                "non-empty strings"
            )
    return dict(pairs)


def _check_port_variable(fmu: Path, major: int, kind: str, variable: str, by_name: Mapping[str, Any]) -> int:
    """The value reference of the FMU's Real `variable` of causality `kind`; else a DiagramError."""
    var = by_name.get(variable)
    if var is None:
        have = sorted(v.name for v in by_name.values() if v.causality == kind)
        raise DiagramError(
            f"FMU {str(fmu)!r} has no variable named {variable!r} "
            f"(its {kind}s: {', '.join(map(repr, have)) or 'none'})"
        )
    if var.causality != kind:
        raise DiagramError(
            f"FMU {str(fmu)!r}: variable {variable!r} has causality {var.causality!r}; "
            f"a block {kind} must map to a variable of causality {kind!r}"
        )
    if var.type != REAL_TYPES[major] or var.dimensions:
        shape = " array" if var.dimensions else ""
        raise DiagramError(
            f"FMU {str(fmu)!r}: {kind} {variable!r} is of type {var.type}{shape}; a block port "
            f"carries float64, so only scalar {REAL_TYPES[major]} variables map to ports"
        )
    return int(var.valueReference)


def _parameter(fmu: Path, major: int, name: str, value: object, by_name: Mapping[str, Any]) -> Parameter:
    var = by_name.get(name)
    if var is None:
        have = sorted(v.name for v in by_name.values() if v.causality == "parameter")
        raise ParameterError(
            f"FMU {str(fmu)!r} has no parameter named {name!r} "
            f"(its parameters: {', '.join(map(repr, have)) or 'none'})"
        )
    if var.causality != "parameter" or var.variability == "constant":
        raise ParameterError(
            f"FMU {str(fmu)!r}: {name!r} has causality {var.causality!r} and variability "
            f"{var.variability!r}; only a parameter (fixed or tunable) is set by name before "
            "initialization"
        )
    where = f"FMU {str(fmu)!r}: parameter {name!r} = {value!r}"
    is_bool = isinstance(value, bool)
    if var.type == REAL_TYPES[major] and not var.dimensions:
        if is_bool or not isinstance(value, int | float) or not math.isfinite(value):
            raise ParameterError(f"{where} is not valid: expected a finite number ({var.type})")
        return Parameter(name, int(var.valueReference), "real", float(value))
    if var.type == INTEGER_TYPES[major] and not var.dimensions:
        if is_bool or not isinstance(value, int):
            raise ParameterError(f"{where} is not valid: expected an integer ({var.type})")
        return Parameter(name, int(var.valueReference), "integer", int(value))
    if var.type == BOOLEAN_TYPE and not var.dimensions:
        if not is_bool:
            raise ParameterError(f"{where} is not valid: expected True or False ({var.type})")
        return Parameter(name, int(var.valueReference), "boolean", bool(value))
    raise ParameterError(
        f"FMU {str(fmu)!r}: parameter {name!r} is of type {var.type}"
        f"{' array' if var.dimensions else ''}; only scalar {REAL_TYPES[major]}, "
        f"{INTEGER_TYPES[major]} and Boolean parameters are set by name"
    )


def _step_size(fmu: Path, model: Any, step_size: float | None) -> float:
    """The communication step: the argument, else the FMU's DefaultExperiment stepSize."""
    default = model.defaultExperiment.stepSize if model.defaultExperiment is not None else None
    default_h = float(default) if default is not None else None
    if step_size is None:
        if default_h is None:
            raise ParameterError(
                f"FMU {str(fmu)!r} has no DefaultExperiment stepSize: give the communication step "
                "as step_size= (seconds, a whole multiple of the diagram's base step)"
            )
        step_size = default_h
    bad = f"FMU {str(fmu)!r}: step_size = {step_size!r} is not valid: expected seconds > 0"
    if isinstance(step_size, bool) or not isinstance(step_size, int | float):
        raise ParameterError(bad)
    h = float(step_size)
    if not (math.isfinite(h) and h > 0.0):
        raise ParameterError(bad)
    if (
        default_h is not None
        and not model.coSimulation.canHandleVariableCommunicationStepSize
        and not math.isclose(h, default_h, rel_tol=1e-12, abs_tol=0.0)
    ):
        raise ParameterError(
            f"FMU {str(fmu)!r}: step_size = {h!r} s differs from its DefaultExperiment stepSize "
            f"{default_h!r} s, and the FMU cannot handle another communication step "
            "(canHandleVariableCommunicationStepSize = false)"
        )
    return h


def describe(
    path: Path,
    model: Any,
    inputs: Sequence[str] | Mapping[str, str] | None,
    outputs: Sequence[str] | Mapping[str, str] | None,
    parameters: Mapping[str, object] | None,
    step_size: float | None,
) -> FmuInterface:
    """Check a block's mapping onto `model` (fmpy's ModelDescription of the FMU at `path`)."""
    major = model.fmiMajorVersion
    if major not in REAL_TYPES:
        raise ParameterError(
            f"FMU {str(path)!r} is FMI {model.fmiVersion}; bb.blocks.FMU runs FMI 2.0 and 3.0 FMUs"
        )
    if model.coSimulation is None:
        raise ParameterError(
            f"FMU {str(path)!r} has no co-simulation interface (Model Exchange only); "
            "bb.blocks.FMU runs co-simulation FMUs"
        )
    by_name = {v.name: v for v in model.modelVariables}
    real = REAL_TYPES[major]
    in_ports = _ports(
        inputs,
        [v.name for v in model.modelVariables if v.causality == "input" and v.type == real],
        "input",
        path,
    )
    out_ports = _ports(
        outputs,
        [v.name for v in model.modelVariables if v.causality == "output" and v.type == real],
        "output",
        path,
    )
    in_refs = [_check_port_variable(path, major, "input", v, by_name) for v in in_ports.values()]
    out_refs = [_check_port_variable(path, major, "output", v, by_name) for v in out_ports.values()]
    if parameters is not None and not isinstance(parameters, Mapping):
        raise ParameterError(
            f"FMU {str(path)!r}: parameters = {parameters!r} is not valid: expected a mapping of "
            "parameter name -> start value"
        )
    params = [_parameter(path, major, n, v, by_name) for n, v in (parameters or {}).items()]
    return FmuInterface(
        path=path,
        fmi_major=major,
        model_identifier=model.coSimulation.modelIdentifier,
        instantiation_token=model.instantiationToken,
        step_size=_step_size(path, model, step_size),
        input_ports=tuple(in_ports),
        input_refs=tuple(in_refs),
        output_ports=tuple(out_ports),
        output_refs=tuple(out_refs),
        parameters=tuple(params),
    )
