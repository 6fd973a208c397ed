"""Pure controllers of the two baselines the learned chain is measured against.

An open-loop replay of the exemplar's motor commands, and pure pursuit of the mean demonstrated
path on odometry alone (odometry teach-and-repeat). The mean demonstration itself lives in
:mod:`sequencer.learn.demonstration`; these functions keep the agents that run the baselines thin.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ima.geometry import arclength, to_body

# --- the two baseline controllers -----------------------------------------------------------


def replay_command(motor: np.ndarray, tau: float, elapsed: float) -> tuple[float, float] | None:
    """The exemplar's command standing ``elapsed`` seconds into the replay; None once it is over."""
    k = math.floor(elapsed / tau + 1e-9)
    if k < 0 or k >= len(motor):
        return None
    return float(motor[k, 0]), float(motor[k, 1])


@dataclass(frozen=True)
class PursuitParams:
    """Pure pursuit: look ``lookahead`` m ahead along the path, drive at the path's own speed
    (its exemplar v, at least ``min_v``), done within ``goal_tolerance`` of the last point."""

    lookahead: float = 1.0
    min_v: float = 0.15
    max_v: float = 0.5
    max_omega: float = 1.0
    goal_tolerance: float = 0.25
    window: float = 3.0  # m of path searched ahead of the last progress point


def pure_pursuit(
    pose: tuple[float, float, float],
    path: np.ndarray,
    speeds: np.ndarray,
    progress: int,
    p: PursuitParams = PursuitParams(),
) -> tuple[float, float, int, bool]:
    """One pure-pursuit step: (v, omega, new progress index, done).

    Progress only moves forward, to the nearest path point within ``window`` metres ahead, so a
    path that passes near itself is never short-cut."""
    x, y, theta = pose
    xy = np.asarray(path, dtype=float)[:, :2]
    s = arclength(path)
    ahead = np.nonzero((s >= s[progress]) & (s <= s[progress] + p.window))[0]
    d = np.hypot(xy[ahead, 0] - x, xy[ahead, 1] - y)
    progress = int(ahead[int(np.argmin(d))])
    goal = xy[-1]
    if (progress >= len(xy) - 2 or s[-1] - s[progress] < p.lookahead) and math.hypot(
        goal[0] - x, goal[1] - y
    ) <= p.goal_tolerance:
        return 0.0, 0.0, progress, True
    target_s = s[progress] + p.lookahead
    j = int(np.searchsorted(s, target_s))
    if j >= len(xy):
        tx, ty = goal
        # past the end of the path: aim at the goal itself, slowing within the last lookahead
    else:
        tx, ty = xy[j]
    lx, ly = to_body((x, y, theta), (tx, ty))
    dist2 = lx * lx + ly * ly
    v = float(np.clip(abs(speeds[progress]), p.min_v, p.max_v))
    remaining = math.hypot(goal[0] - x, goal[1] - y)
    if s[-1] - s[progress] < p.lookahead:
        v = min(v, max(0.1, remaining))
    if lx < 0.0:  # the target is behind: turn on the spot towards it
        return 0.0, math.copysign(p.max_omega, ly), progress, False
    curvature = 2.0 * ly / max(dist2, 1e-9)
    omega = float(np.clip(v * curvature, -p.max_omega, p.max_omega))
    return v, omega, progress, False
