"""A failed config_schema check as the config's error sentence: one line naming the section, the
key, the value and what is allowed, e.g. ``config [plant] M = -0.5: expected a value in
[1e-06, 1e+06] kg (cart mass)``.

Pydantic reports where (the key path: ``("plant", "sensors", "phi", "quantum")`` is
``[plant.sensors.phi] quantum``), the input and the error's kind; the value types of
config_schema say what they allow. Unknown keys are reported first (they are likeliest a typo
the rest follows from), then the other errors in the document's order.
"""

from __future__ import annotations

import types
import typing
from typing import Any

from pydantic import BaseModel, ValidationError
from pydantic_core import ErrorDetails

from .errors import ConfigError

Loc = tuple[str | int, ...]


def config_error(err: ValidationError, where: Loc, model: Any) -> ConfigError:
    """The ConfigError for `err`, raised validating the table at `where` (e.g. ("plant",)) with
    `model` (a config_schema table, or a type holding some)."""
    errors = err.errors()
    first = next((e for e in errors if e["type"] == "extra_forbidden"), errors[0])
    # a tagged union's member ("<signal>": config_schema.Reference) is where, but no key
    loc = tuple(i for i in first["loc"] if not (isinstance(i, str) and i.startswith("<") and i.endswith(">")))
    return ConfigError(_sentence(first, (*where, *loc), model, len(where)))


def _sentence(error: ErrorDetails, loc: Loc, model: Any, depth: int) -> str:
    kind, ctx = error["type"], error.get("ctx") or {}
    parts = _parts(loc)
    if kind == "config_table":
        return f"config {_section(parts)}{ctx['text']}"
    if kind in ("model_type", "dict_type", "model_attributes_type"):
        return f"config {_section(parts)} = {_show(error['input'])}: expected a table"
    if kind == "list_type" and len(loc) == 1:
        return f"config {loc[0]} = {_show(error['input'])}: expected an array of tables ([[{loc[0]}]])"
    if "key" in ctx:  # a check of the table's keys together, naming the key it is about
        return f"config {_section(parts)} {ctx['key']} = {ctx['shown']}: {ctx['says']}"
    section, key = _section(parts[:-1]), _key(parts[-1])
    table = _model_at(model, loc[depth:-1])
    if kind == "extra_forbidden":
        known = ", ".join(sorted(_keys(table))) if table is not None else ""
        return f"config {section}: unknown key {key!r} (known: {known})"
    if kind == "missing":
        needs: dict[str, str] = getattr(table, "needs", {})  # (config_schema.Table.needs)
        return f"config {section}{needs.get(key, f': needs {key} = ...')}"
    value = ctx.get("shown") or _show(error["input"])
    says = ctx["says"] if kind == "config_value" else f"expected {error['msg'][0].lower()}{error['msg'][1:]}"
    return f"config {section} {key} = {value}: {says}"


def _parts(loc: Loc) -> list[str]:
    """The key path's names, an array's index written after its name: ["disturbances[0]", "at"]."""
    parts: list[str] = []
    for item in loc:
        if isinstance(item, int) and parts:
            parts[-1] += f"[{item}]"
        else:
            parts.append(str(item))
    return parts


def _section(parts: list[str]) -> str:
    return f"[{'.'.join(parts)}]" if parts else "top level"


def _key(part: str) -> str:
    """A key without an element's index (an element of q is reported as q)."""
    return part.split("[", 1)[0] if "[" in part else part


def _show(value: Any) -> str:
    try:
        return repr(value)
    except ValueError:  # an integer past Python's limit on int-to-text conversion
        return "an integer too long to print"


def _keys(model: type[BaseModel]) -> list[str]:
    return [field.alias or name for name, field in model.model_fields.items()]


def _model_at(tp: Any, loc: Loc) -> type[BaseModel] | None:
    """The table model at `loc` inside the type `tp`: through fields, arrays and tables of tables."""
    for item in loc:
        tp = _step(tp, item)
        if tp is None:
            return None
    return next((c for c in _candidates(tp) if isinstance(c, type) and issubclass(c, BaseModel)), None)


def _step(tp: Any, item: str | int) -> Any:
    """The type at `item` (a key or an index) of a value of type `tp`; None if it has none."""
    for candidate in _candidates(tp):
        origin, args = typing.get_origin(candidate), typing.get_args(candidate)
        if isinstance(candidate, type) and issubclass(candidate, BaseModel) and isinstance(item, str):
            fields = {field.alias or name: field for name, field in candidate.model_fields.items()}
            if item in fields:
                return fields[item].annotation
        elif origin is list and isinstance(item, int):
            return args[0]
        elif origin is dict and isinstance(item, str):
            return args[1]
    return None


def _candidates(tp: Any) -> list[Any]:
    """The types a value of `tp` may be: Annotated unwrapped, a union's members."""
    if typing.get_origin(tp) is typing.Annotated:
        return _candidates(typing.get_args(tp)[0])
    if typing.get_origin(tp) is typing.Union or isinstance(tp, types.UnionType):
        return [c for arg in typing.get_args(tp) for c in _candidates(arg)]
    return [tp]
