"""From messages to signal rows: the one mapping both the recordings and the robot's live
streams go through, so a guard learned offline sees the same numbers on the road.

A stream's name is the robot description's (``laser``, ``odom``, ``dmu`` ...) or the
framework's (``cmd``, the command the base was given; ``teleop``, the operator's own before the
safety layers; ``pose``, the simulator's ground truth). Each message becomes one row of its
signal; headings are kept continuous as the rows come (odometry and ground-truth yaw unwrapped,
the compass in [0, 360)), so a yaw that wraps never jumps by a turn between two samples.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ima.geometry import unwrap_next, wrap_degrees
from ima.messages import Compass, Dmu, LaserScan, Message, Odometry, Pose2D, RangeArray, Twist
from ima.robot import Robot

Extract = Callable[[Any], Sequence[float] | np.ndarray | float]

#: stream name -> (message type, one row of the signal from one message)
STREAMS: dict[str, tuple[type[Message], Extract]] = {
    "cmd": (Twist, lambda m: (m.v, m.omega)),
    "teleop": (Twist, lambda m: (m.v, m.omega)),
    "laser": (LaserScan, lambda m: m.ranges),
    "sonar": (RangeArray, lambda m: m.ranges),
    "odom": (Odometry, lambda m: (m.x, m.y, m.theta)),
    "dmu": (Dmu, lambda m: m.values),
    "compass": (Compass, lambda m: m.heading_deg),
    "pose": (Pose2D, lambda m: (m.x, m.y, m.theta)),
}
UNWRAP = {"odom": 2, "pose": 2}  # the column holding a yaw in radians
TRUTH_TOPICS = {"pose": "/pose", "contact": "/contact"}  # what only a simulator records


class SignalStream:
    """The rows of one stream's signal, taken message by message in stamp order."""

    def __init__(self, name: str) -> None:
        if name not in STREAMS:
            raise KeyError(name)
        self.name = name
        self.type, self._extract = STREAMS[name]
        self._yaw = UNWRAP.get(name)
        self._last: float | None = None

    def row(self, msg: Message) -> np.ndarray:
        """This message's row (a new array; a number for the compass), its angle continuous
        with the previous row's."""
        values = np.array(self._extract(msg), dtype=np.float64)  # 0-d for a scalar stream
        if self._yaw is not None:
            yaw = float(values[self._yaw])
            if not math.isfinite(yaw):  # a broken reading: kept as it is, the turns kept too
                return values
            if self._last is not None:
                yaw = unwrap_next(self._last, yaw)
            values[self._yaw] = self._last = yaw
        elif self.name == "compass":
            values = wrap_degrees(values)
        return values

    def rows(self, msgs: Sequence[Message]) -> np.ndarray:
        """Rows (N, width) of messages already in stamp order."""
        return np.asarray([self.row(m) for m in msgs], dtype=np.float64)


def recorded_topics(robot: Robot) -> dict[str, str]:
    """Stream name -> topic in a recording of ``robot``: its sensors', its command's, and the
    simulator's ground truth."""
    return {**robot.topics, **TRUTH_TOPICS}
