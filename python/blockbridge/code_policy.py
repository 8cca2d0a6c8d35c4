"""What a command does with the Python code a config names: says which, or refuses it.

A config's ``type = "file.py:Class"`` (or ``module:Class``, a sweep's metrics) runs that
code with the user's rights: the command prints each such reference before it loads it,
and ``--no-code`` (for a config from elsewhere, a sweep on a shared cluster) refuses the
config before anything is loaded, and refuses any code reference met later
(``block_reference.refusing_code``).
"""

from __future__ import annotations

import argparse
import contextlib
from collections.abc import Iterator

from . import block_reference
from .errors import ConfigError


def add_flag(command: argparse.ArgumentParser) -> None:
    """Adds ``--no-code`` to a command that loads a config."""
    command.add_argument(
        "--no-code",
        action="store_true",
        help="built-in types only: refuse a config that names Python code (file.py:Class, module:Class)",
    )


def announce(args: argparse.Namespace, references: list[str]) -> None:
    """Prints which Python code the config loads; with --no-code, a ConfigError first."""
    if references and getattr(args, "no_code", False):
        raise ConfigError(
            f"config {args.config!r}: {references[0]}: refused, --no-code runs built-in types only"
        )
    for line in references:
        print(f"blockbridge: loading Python code: {line}", flush=True)


@contextlib.contextmanager
def enforced(args: argparse.Namespace) -> Iterator[None]:
    """Under --no-code, every Python-code reference is refused for the command's duration."""
    if getattr(args, "no_code", False):
        with block_reference.refusing_code():
            yield
    else:
        yield
