"""How blockbridge is installed: its distribution's name and the hint for a missing extra.

The import name is ``blockbridge``; the distribution is published as ``blockbridge-ode``,
because ``blockbridge`` on the Python package index is an unrelated project (that also
installs a ``blockbridge`` module): a hint naming it would replace this package with
another's.
"""

from __future__ import annotations

DISTRIBUTION = "blockbridge-ode"


def extra_hint(extra: str) -> str:
    """The command that installs an optional extra, e.g. ``pip install 'blockbridge-ode[mpc]'``."""
    return f"pip install '{DISTRIBUTION}[{extra}]' (in a source checkout: make install)"
