"""The page's first camera: in front of the swing plane, far enough back that the whole rig is in the canvas.

A pinhole camera looks from VIEW_DIRECTION at the middle of the points to
show (the track's end posts, the mechanism's reach over the track); its
distance is the least at which every point projects inside the canvas with
MARGIN to spare on each side, for the canvas's aspect and the camera's
vertical field of view (three.js's ``fov``).
"""

from __future__ import annotations

import math

import numpy as np

# In front of the x-z plane (the cart-pole's swing plane), a little to the side and above.
VIEW_DIRECTION = (0.1, -3.0, 0.8)
MARGIN = 0.1  # of the canvas's half width and half height, left free around the rig
UP = np.array([0.0, 0.0, 1.0])


def framing(points: np.ndarray, fov: float, aspect: float) -> tuple[np.ndarray, np.ndarray]:
    """(camera position, look-at point) that show every row of `points` (world, m).

    Args:
        points: n x 3 points the picture must hold.
        fov: the camera's vertical field of view, rad.
        aspect: the canvas's width over its height.
    """
    points = np.asarray(points, dtype=float).reshape(-1, 3)
    look_at = (points.min(axis=0) + points.max(axis=0)) / 2
    back = np.asarray(VIEW_DIRECTION, dtype=float)
    back /= np.linalg.norm(back)
    forward = -back
    right = np.cross(forward, UP)
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    offsets = points - look_at
    depth = offsets @ forward  # along the view, from the look-at point
    tan_v = math.tan(fov / 2) * (1 - MARGIN)
    tan_h = math.tan(fov / 2) * aspect * (1 - MARGIN)
    # a point at depth d + depth_i must have |x_i| <= (d + depth_i) tan_h (and likewise y)
    needed = np.maximum(np.abs(offsets @ right) / tan_h, np.abs(offsets @ up) / tan_v) - depth
    distance = max(float(needed.max()), 1e-3)
    return look_at + distance * back, look_at
