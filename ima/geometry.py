"""Planar geometry shared by every layer: angles, poses and frames, paths.

One definition of each, so that a heading wrapped in the learner is wrapped the same way on the
robot. Angles are radians, counter-clockwise; a pose is ``(x, y, theta)``; the robot frame has
x forward and y to the left (ROS ``base_link``). Functions take floats or numpy arrays alike.
"""

from __future__ import annotations

import math
from typing import Any, TypeVar

import numpy as np

TAU = 2.0 * math.pi
A = TypeVar("A", float, np.ndarray)
Pose = tuple[float, float, float]


def wrap(angle: A, period: float = TAU) -> A:
    """An angle in [-period/2, period/2): [-pi, pi) for radians."""
    out: A = (angle + period / 2) % period - period / 2
    return out


def wrap_positive(angle: A, period: float = TAU) -> A:
    """An angle in [0, period) (a tiny negative one maps to 0, never to the period itself)."""
    out: A = angle % period
    if isinstance(out, np.ndarray):
        positive: A = np.where(out >= period, 0.0, out)
        return positive
    return out if out < period else 0.0 * out


def wrap_degrees(degrees: A) -> A:
    """A heading in degrees in [0, 360) (the compass's range)."""
    return wrap_positive(degrees, 360.0)


def angle_diff(a: A, b: A) -> A:
    """``a - b`` the short way round, in [-pi, pi)."""
    diff: A = a - b
    return wrap(diff)


def unwrap(angles: Any, period: float = TAU) -> np.ndarray:
    """A sequence of wrapped angles made continuous (no jump larger than half a period)."""
    return np.unwrap(np.asarray(angles, dtype=float), period=period)


def unwrap_next(previous: float, angle: float) -> float:
    """``angle`` moved by whole turns to within half a turn of ``previous`` (the last value of a
    continuous sequence): :func:`unwrap` one sample at a time, exact when nothing wraps."""
    return angle + TAU * round((previous - angle) / TAU)


def circular_mean(angles: Any, period: float = TAU, axis: int | None = None) -> Any:
    """The mean direction of angles of the given period (degrees: ``period=360``), in
    ``[0, period)``."""
    a = np.asarray(angles, dtype=float) * (TAU / period)
    m = np.arctan2(np.sin(a).mean(axis=axis), np.cos(a).mean(axis=axis)) * (period / TAU)
    return wrap_positive(m, period)


def arclength(path: Any) -> np.ndarray:
    """Distance travelled along a polyline (N, 2+) at each of its points, from 0."""
    xy = np.asarray(path, dtype=float)[:, :2]
    if len(xy) == 0:
        return np.zeros(0)
    return np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])


def path_length(path: Any) -> float:
    """The length of a polyline (N, 2+)."""
    s = arclength(path)
    return float(s[-1]) if len(s) else 0.0


def to_world(pose: Pose, point: Any) -> Any:
    """A point (or (N, 2) points) given in the robot frame at ``pose``, in the world frame."""
    x, y, theta = pose
    c, s = math.cos(theta), math.sin(theta)
    p = np.asarray(point, dtype=float)
    if p.ndim == 1:
        return (x + c * p[0] - s * p[1], y + s * p[0] + c * p[1])
    return np.column_stack([x + c * p[:, 0] - s * p[:, 1], y + s * p[:, 0] + c * p[:, 1]])


def to_body(pose: Pose, point: Any) -> Any:
    """A world point (or (N, 2) points) in the frame of a robot at ``pose``."""
    x, y, theta = pose
    c, s = math.cos(theta), math.sin(theta)
    p = np.asarray(point, dtype=float)
    if p.ndim == 1:
        dx, dy = p[0] - x, p[1] - y
        return (c * dx + s * dy, -s * dx + c * dy)
    dx, dy = p[:, 0] - x, p[:, 1] - y
    return np.column_stack([c * dx + s * dy, -s * dx + c * dy])


def compose(a: Pose, b: Pose) -> Pose:
    """Pose ``b`` (given in the frame of pose ``a``) in the frame ``a`` is given in."""
    x, y = to_world(a, (b[0], b[1]))
    return (float(x), float(y), float(wrap(a[2] + b[2])))
