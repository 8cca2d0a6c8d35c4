"""Where the page puts things: the scene in the middle, under no panel; scopes and controls beside it.

viser's control panel floats over the 3D canvas by default (at 1280x800 it
hid the cart-pole's right track end, and the scopes sat below the controls,
out of sight). Docked panels take their width from the canvas instead: the
controls dock to the right edge, the scopes to the left, in a panel of their
own, sized so that every scope shows at once in a DESIGN_VIEWPORT window. The
camera (camera.py) frames the mechanism in the canvas that is left.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Any

DESIGN_VIEWPORT = (1280, 800)  # px: the window the page is laid out for (a laptop's browser)
CONTROLS_WIDTH = 340  # px: the docked control panel (a slider, its label and its number box)
SCOPES_WIDTH = 340  # px: the docked scopes panel
SCOPES_CHROME = 100  # px: the scopes panel's tab bar and margins, and room to spare at the bottom
SCOPE_CHROME = 44  # px: one scope's title, frame and the gap to the next
SCOPE_PADDING = (8, 24, 0, 0)  # px (top, right, bottom, left): room above for the top tick's label
# px: a plot lower than 70 px shows no shape; past 160 px a few scopes leave the panel empty below
SCOPE_HEIGHT_RANGE = (70, 160)


def dock(gui: Any) -> None:
    """Docks the control panel to the right edge (after ``gui.reset()``, which floats it again)."""
    gui.main_panel.dock_right()
    gui.main_panel.set_width(CONTROLS_WIDTH)


@contextlib.contextmanager
def scopes_tab(gui: Any) -> Iterator[None]:
    """A panel docked to the left edge; what is added in this block goes into its "Scopes" tab."""
    panel = gui.add_panel()
    panel.dock_left()
    panel.set_width(SCOPES_WIDTH)
    with panel.add_tab("Scopes"):
        yield


def scope_height(count: int) -> int:
    """Each of `count` scopes' plot height, px: all of them inside DESIGN_VIEWPORT's height."""
    lo, hi = SCOPE_HEIGHT_RANGE
    share = (DESIGN_VIEWPORT[1] - SCOPES_CHROME) // max(count, 1) - SCOPE_CHROME
    return max(lo, min(hi, share))


def canvas_aspect() -> float:
    """Width over height of the 3D canvas left between the panels in DESIGN_VIEWPORT."""
    width, height = DESIGN_VIEWPORT
    return (width - CONTROLS_WIDTH - SCOPES_WIDTH) / height
