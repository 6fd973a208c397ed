"""The heading a straight episode holds: the demonstrated compass heading, where it can be trusted.

Where there are no walls to centre on (a sidewalk between lawns), ``move_forward`` holds the
heading it had when the state began. A start with a heading error, or a turn that ended a few
degrees short, then carries the robot off the path by ~0.17 m per metre per 10 degrees: after
the 17 m of a campus straight that is the sidewalk's whole width. The compass measures the
absolute heading, and the demonstrations say at which heading each straight was driven, so a
straight state can hold that heading instead of its entry heading.

The learned heading is kept only where the compass is a heading sensor and not a landmark: in
every trial it is steady over the middle of the episode (circular s.d. at most ``steady_deg``;
indoors the building's steel bends it by 10-20 degrees along a corridor, and holding those
readings would steer the robot along the bends), and the trials agree on it (s.d. of the
per-trial means at most ``agree_deg``). Headings are the compass's degrees, clockwise from north.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

STEADY_DEG = 4.0  # per-trial circular s.d. over the episode's middle, degrees
AGREE_DEG = 3.0  # s.d. of the trials' mean headings, degrees
TRIM = 0.15  # fraction of the episode left out at each end (the turn still settling)


@dataclass(frozen=True)
class LearnedHeading:
    compass: float  # degrees clockwise from north, [0, 360)
    spread: float  # degrees: the larger of the per-trial and across-trial s.d.


def _circular(deg: np.ndarray) -> tuple[float, float]:
    """(mean in [0, 360), circular s.d.) of headings in degrees."""
    a = np.radians(np.asarray(deg, dtype=float))
    c, s = float(np.cos(a).mean()), float(np.sin(a).mean())
    r = min(1.0, math.hypot(c, s))
    sd = math.degrees(math.sqrt(-2.0 * math.log(r))) if r > 0 else 180.0
    return math.degrees(math.atan2(s, c)) % 360.0, sd


def learned_heading(
    compass: Sequence[np.ndarray],
    steady_deg: float = STEADY_DEG,
    agree_deg: float = AGREE_DEG,
    trim: float = TRIM,
) -> LearnedHeading | None:
    """The heading the trials held over one episode (one compass array per trial), or None
    when the compass was not steady in some trial or the trials disagree."""
    means, spreads = [], []
    for c in compass:
        x = np.asarray(c, dtype=float)
        cut = int(len(x) * trim)
        x = x[cut : len(x) - cut] if len(x) - 2 * cut >= 3 else x
        if len(x) < 3 or not np.all(np.isfinite(x)):
            return None
        m, sd = _circular(x)
        means.append(m)
        spreads.append(sd)
    if not means:
        return None
    mean, across = _circular(np.array(means))
    if max(spreads) > steady_deg or across > agree_deg:
        return None
    return LearnedHeading(round(mean, 3), round(max(max(spreads), across), 3))


def heading_setpoint(yaw: float, compass_deg: float, target_deg: float) -> float:
    """The yaw (rad, counter-clockwise, the DMU's frame) that faces compass heading
    ``target_deg``, seen from the current ``yaw`` and compass reading ``compass_deg``."""
    error = (compass_deg - target_deg + 180.0) % 360.0 - 180.0  # clockwise of the target
    a = yaw + math.radians(error)
    return (a + math.pi) % (2.0 * math.pi) - math.pi
