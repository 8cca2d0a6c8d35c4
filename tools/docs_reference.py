"""The docs' generated reference pages: the CLI (from cli.py's argparse parser) and the
config (from config.py's defaults and the plant registry), written into the page where it
says ``<!-- generated: cli -->`` or ``<!-- generated: config -->``.

mkdocs runs this as a hook (mkdocs.yml ``hooks:``); ``python tools/docs_reference.py cli``
prints a page's generated part. Nothing here knows a flag or a key by name: both come
from the package, so the reference cannot fall behind it.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import re
import sys
from typing import Any

MARKER = re.compile(r"<!-- generated: (cli|config) -->")


def _cell(text: object) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _flags(action: argparse.Action) -> str:
    if not action.option_strings:
        return f"`{action.metavar or action.dest}`"
    return ", ".join(f"`{s}`" for s in action.option_strings)


def _default(action: argparse.Action) -> str:
    if action.option_strings and isinstance(action, (argparse._StoreTrueAction, argparse._AppendAction)):
        return ""
    if action.default in (None, argparse.SUPPRESS) or action.required:
        return ""
    return f"`{action.default}`"


def _commands(parser: argparse.ArgumentParser, path: list[str]) -> list[str]:
    out: list[str] = []
    subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    helps = {c.dest: c.help for sub in subs for c in sub._choices_actions}
    rows = [
        f"| {_flags(a)} | {_cell(a.help or '')} | {_default(a)} |"
        + (f" `{'`, `'.join(map(str, a.choices))}` |" if a.choices else " |")
        for a in parser._actions
        if not isinstance(a, (argparse._HelpAction, argparse._SubParsersAction))
    ]
    if path:
        out += [f"{'#' * min(len(path) + 1, 4)} `{' '.join(path)}`", ""]
        if parser.description:
            out += [parser.description, ""]
    out += ["```", parser.format_usage().strip(), "```", ""]
    if rows:
        out += ["| argument | meaning | default | choices |", "|---|---|---|---|", *rows, ""]
    for sub in subs:
        for name, child in sub.choices.items():
            if path or name:
                if helps.get(name):
                    child.description = child.description or helps[name][0].upper() + helps[name][1:] + "."
                out += _commands(child, [*path, name] if path else ["blockbridge", name])
    return out


def cli_reference() -> str:
    """Every command of ``blockbridge``: its usage, arguments, defaults and choices."""
    from blockbridge import cli

    return "\n".join(_commands(cli._parser(), []))


def _value(v: Any) -> str:
    if isinstance(v, float) and math.isinf(v):
        return "`inf`" if v > 0 else "`-inf`"
    if v is None:
        return ""
    return f"`{v!r}`" if isinstance(v, str) else f"`{v}`"


def _fields(cls: type, skip: tuple[str, ...] = ()) -> list[str]:
    rows = []
    for f in dataclasses.fields(cls):
        if f.name in skip:
            continue
        default = f.default if f.default is not dataclasses.MISSING else None
        if f.default_factory is not dataclasses.MISSING:  # type: ignore[misc]
            default = f.default_factory()  # type: ignore[misc]
        rows.append(f"| `{f.name}` | `{_cell(f.type)}` | {_value(default) if default != {} else ''} |")
    return ["| key | type | default |", "|---|---|---|", *rows, ""]


def config_reference() -> str:
    """The config's sections and keys, with their defaults, ranges and units."""
    from blockbridge import config, plants_registry

    case = config.CaseConfig()
    run_keys = ("duration", "dt", "settle_band", "realtime", "log_every", "log")
    out = ["## `[run]`", "", "| key | default |", "|---|---|"]
    out += [f"| `{k}` | {_value(getattr(case, k)) or '(the plant outputs and forces)'} |" for k in run_keys]
    out += ["", "## `[plant]`", "", "`type` picks the plant:", ""]
    out += ["| type | plant | keys (besides `type`, `sensors`) |", "|---|---|---|"]
    for name, kind in plants_registry.REGISTRY.items():
        keys = ", ".join(f"`{k}` ({rule})" for k, rule in kind.keys.items() if rule != "cartpole_schema")
        if name == plants_registry.DEFAULT:
            keys = "the numbers below, " + keys
        if kind.open_numbers:
            keys += ", and the plant's own keyword parameters"
        default = " (default)" if name == plants_registry.DEFAULT else ""
        out.append(f"| `{name}`{default} | {kind.description} | {keys} |")
    out += ["", "The cart-pole's numbers (the C++ schema, `bb/presets/cartpole/cartpole_schema.hpp`):", ""]
    out += ["| key | meaning | unit | range | default |", "|---|---|---|---|---|"]
    for name, f in config.PLANT_SCHEMA.items():
        low = f"({f['min']}" if f["min_open"] else f"[{f['min']}"
        meaning, unit = _cell(f["meaning"]), _cell(f["unit"])
        out.append(f"| `{name}` | {meaning} | {unit} | {low}, {f['max']}] | {_value(f['default'])} |")
    out += ["", f"`[plant.sensors.<signal>]` (cart-pole signals: {', '.join(config.CARTPOLE_SENSORS)}):", ""]
    out += ["| key | default |", "|---|---|", "| `noise_std` | `0.0` |", "| `quantum` | `0.0` |", ""]
    out += ["## `[controller]`", "", f"`type`: {', '.join(f'`{t}`' for t in config.CONTROLLER_TYPES)}, or a"]
    out += ['Python block `"package.module:ClassName"` / `"path/to/file.py:ClassName"` with `args`.', ""]
    out += _fields(config.Controller, skip=("mpc",))
    out += ["`tune` goals by controller type:", "", "| type | goals |", "|---|---|"]
    out += [
        f"| `{t}` | {', '.join(f'`{g}`' for g in sorted(goals))} |" for t, goals in config.TUNE_GOALS.items()
    ]
    out += ["", '`type = "mpc"` also takes (besides `q`, `r`, `sample_time`):', ""]
    out += _fields(config.MpcOptions)
    out += [
        "## `[actuator]`",
        "",
        "| key | default |",
        "|---|---|",
        f"| `lpf_hz` | {_value(case.lpf_hz)} |",
        "",
    ]
    out += ["## `[[disturbances]]`", ""]
    out += _fields(config.Disturbance)
    out += [
        "## `[[blocks]]` and `[[connections]]`",
        "",
        "`[[blocks]]` `type` (and the block's own arguments):",
        "",
    ]
    out += ["| type | block |", "|---|---|"]
    out += [f"| `{t}` | `bb.blocks.{cls}` |" for t, cls in config.BLOCK_TYPES.items()]
    out += ["", '`[[connections]]`: `from = "block.port"`, `to = "block.port"`.', ""]
    out += ["## The defaults: the case study", "", "`blockbridge config --default` prints:", ""]
    out += ["```toml", config.default_text().rstrip(), "```", ""]
    return "\n".join(out)


GENERATORS = {"cli": cli_reference, "config": config_reference}


def on_page_markdown(markdown: str, **_: Any) -> str:
    """mkdocs hook: the generated part of a reference page, where its marker is."""
    return MARKER.sub(lambda m: GENERATORS[m.group(1)](), markdown)


if __name__ == "__main__":
    print(GENERATORS[sys.argv[1]]())
