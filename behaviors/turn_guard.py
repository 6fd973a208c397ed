"""The turning half of the emergency stop: a rectangular body swings its corners as it turns.

The emergency stop cuts forward motion toward an obstacle and lets turning pass, so the robot
can recover. But Scooter's body is a 1.0 m x 0.7 m box turning about its centre: its corners
sweep a circle of 0.61 m, and turning on the spot beside a box drives a corner into it. This
guard looks ``horizon`` seconds ahead along the commanded rotation: if any echo would come
within ``margin`` of the outline *and closer than it is now*, the rotation is refused. A turn
that moves the body away from a close echo stays allowed, so the robot is never locked in.
"""

from __future__ import annotations

import numpy as np


def outline_gap(points: np.ndarray, half_length: float, half_width: float) -> np.ndarray:
    """Per point (robot frame), how far outside the body's box it is (negative: inside)."""
    return np.maximum(np.abs(points[:, 0]) - half_length, np.abs(points[:, 1]) - half_width)


def turn_blocked(
    points: np.ndarray,
    omega: float,
    half_length: float,
    half_width: float,
    margin: float = 0.05,
    horizon: float = 0.3,
    samples: int = 6,
    v: float = 0.0,
) -> bool:
    """Whether driving (v, omega) for ``horizon`` s brings the outline onto an echo.

    The body follows the unicycle arc; each echo is seen from where the body will be. Only an
    echo that ends up within ``margin`` *and* nearer than now counts, so moving away is free.
    """
    if omega == 0.0 or len(points) == 0:
        return False
    now = outline_gap(points, half_length, half_width)
    reach = abs(v) * horizon + abs(omega) * horizon * np.hypot(half_length, half_width)
    near = now < margin + reach
    if not np.any(near):
        return False
    pts, now = points[near], now[near]
    for t in np.linspace(0.0, horizon, samples)[1:]:
        a = omega * t
        if abs(a) < 1e-9:
            dx, dy = v * t, 0.0
        else:  # where the centre is after t along the arc, in today's robot frame
            r = v / omega
            dx, dy = r * np.sin(a), r * (1.0 - np.cos(a))
        c, s = np.cos(a), np.sin(a)
        px, py = pts[:, 0] - dx, pts[:, 1] - dy
        moved = np.column_stack([c * px + s * py, -s * px + c * py])
        gap = outline_gap(moved, half_length, half_width)
        if np.any((gap < margin) & (gap < now - 1e-6)):
            return True
    return False
