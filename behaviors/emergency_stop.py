"""The reflex under everything: cut motion toward an obstacle closer than the stop distance.

Thesis ch. VII: "When the minimum distance measurement from range sensors (sonar and laser range
finder) is less than 0.5 meters, the robot stops immediately." Stopping on *any* close echo
would trap the robot beside every wall, so only the direction of travel counts: the echoes in
the corridor the body sweeps driving straight ahead (for v > 0) or straight back (for v < 0,
seen by the rear sonar). The distance is measured from the bumper on that side, not from the
centre, so ``stop_distance`` is the free gap left in front of the body.

Only the linear speed is cut; omega passes, so turning in place and backing away from a wall
stay possible. A direction no range sensor looks into is treated as blocked (fail safe): with
no sonar, Scooter cannot back up under this reflex. The body is the robot description's
footprint.
"""

from __future__ import annotations

import math

from behaviors.command import Command
from behaviors.perception import Perception
from ima.errors import ImaError
from ima.robot import Footprint

STOP_DISTANCE = 0.5


def emergency_stop(
    cmd: Command,
    perception: Perception,
    body: Footprint,
    stop_distance: float = STOP_DISTANCE,
    side_margin: float = 0.0,
) -> Command:
    """``cmd`` with its linear speed cut to 0 when the way it drives is blocked; the swept lane
    is the body's width plus ``side_margin`` on each side."""
    if not math.isfinite(stop_distance) or stop_distance < 0.0:
        raise ImaError(f"stop_distance must be >= 0 m, got {stop_distance}", key="stop_distance")
    if cmd.v == 0.0:
        return cmd
    direction = 1 if cmd.v > 0.0 else -1
    if blocked(perception, direction, body, stop_distance, side_margin):
        return Command(0.0, cmd.omega)
    return cmd


def blocked(
    perception: Perception,
    direction: int,
    body: Footprint,
    stop_distance: float = STOP_DISTANCE,
    side_margin: float = 0.0,
) -> bool:
    """Whether driving straight in ``direction`` (+1 forward, -1 back) is refused."""
    if not perception.sees(direction):
        return True
    half_width = body.half_width + side_margin
    gap = perception.min_range_ahead(direction, half_width, body.half_length)
    return gap < stop_distance
