"""The basic behaviours the learned FSM sequences: move forward, turn, follow a heading, stop.

Each is a pure step ``(perception, params, state) -> (command, state)``: no I/O, no clock. The
state is a small frozen value the caller keeps and hands back next step (``None`` the first
time); stateless behaviours return ``None``.

Corridor centring (:func:`move_forward`) fits a line to each wall seen by the laser a little
ahead of the robot and steers onto the corridor's centre line::

    omega = k_offset * y_centre + k_angle * alpha

where ``y_centre`` is the centre line's lateral offset (left positive) and ``alpha`` the
corridor axis angle in the robot frame. Linearised about the centre line this is
``y'' + k_angle y' + v k_offset y = 0``: stable for positive gains; with the defaults at
0.4 m/s its poles are -0.6 and -1.0 per second, so an offset decays in a few seconds without
overshoot. Where one side is open (a door, a side corridor) the centre line
is unknown, so the robot holds the corridor heading it last measured; until it has measured one
(at the start of a straight, put down or just out of a turn, beside an open side, its own
heading may be well off the corridor's), it keeps parallel to the one wall it sees. Once it
holds a heading (measured, or given by the sequencer), a wall whose line leaves that heading by
more than ``axis_tolerance`` is not taken for the corridor's side.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from behaviors.command import STOP, Command
from behaviors.perception import Perception
from ima.config import ParamError
from ima.errors import ImaError
from ima.geometry import wrap

# --- move forward ----------------------------------------------------------------------------


@dataclass(frozen=True)
class MoveForwardParams:
    """Forward speed and the centring gains; the look-ahead window where walls are fitted."""

    v: float = 0.4
    k_offset: float = 1.5
    k_angle: float = 1.6
    k_heading: float = 1.5
    max_omega: float = 0.6
    look_min: float = 0.3
    look_max: float = 2.0
    side_min: float = 0.3
    side_max: float = 2.5
    min_points: int = 5
    min_span: float = 0.8
    axis_tolerance: float = 0.3

    def __post_init__(self) -> None:
        if not 0.0 < self.axis_tolerance <= math.pi:
            raise ParamError("axis_tolerance must be in (0, pi] rad", "axis_tolerance")
        if not 0.0 <= self.look_min < self.look_max:
            raise ParamError("need 0 <= look_min < look_max", "look_min")
        if not 0.0 <= self.side_min < self.side_max:
            raise ParamError("need 0 <= side_min < side_max", "side_min")
        if self.min_points < 2:
            raise ParamError("min_points must be at least 2 to fit a wall", "min_points")


@dataclass(frozen=True, slots=True)
class HeadingHold:
    """The corridor axis in the heading frame (DMU yaw, else odometry), ``None`` if unknown;
    ``known``: measured from walls or learned, not merely the heading the robot started at."""

    heading: float | None = None
    known: bool = True


@dataclass(frozen=True, slots=True)
class Wall:
    """A wall fitted in the robot frame as ``y = offset + slope * x``."""

    offset: float
    slope: float


def fit_wall(
    points: np.ndarray, min_points: int, min_span: float = 0.0, tolerance: float = 0.15
) -> Wall | None:
    """Least-squares wall line through ``points``, refitted once without outliers.

    ``None`` unless at least ``min_points`` echoes spanning ``min_span`` metres along x fit
    it within ``tolerance``: a door frame or the end of a side corridor is not a wall.
    """
    x, y = points[:, 0], points[:, 1]
    for attempt in range(2):
        if len(x) < min_points or np.ptp(x) < max(min_span, 1e-6):
            return None
        slope, offset = np.polyfit(x, y, 1)
        keep = np.abs(y - (offset + slope * x)) <= tolerance
        if keep.all():
            break
        if attempt == 1:
            return None  # still scattered after dropping the outliers: not one wall
        x, y = x[keep], y[keep]
    if abs(slope) > 1.0:  # steeper than 45 degrees: a wall across the way, not beside it
        return None
    return Wall(float(offset), float(slope))


def corridor_walls(
    perception: Perception, params: MoveForwardParams
) -> tuple[Wall | None, Wall | None]:
    """The (left, right) walls the laser sees in the look-ahead window; ``None``: open side."""
    pts = perception.laser_points()
    ahead = pts[(pts[:, 0] >= params.look_min) & (pts[:, 0] <= params.look_max)]
    y = ahead[:, 1]
    left = ahead[(y >= params.side_min) & (y <= params.side_max)]
    right = ahead[(y <= -params.side_min) & (y >= -params.side_max)]
    return (
        fit_wall(left, params.min_points, params.min_span),
        fit_wall(right, params.min_points, params.min_span),
    )


def move_forward(
    perception: Perception, params: MoveForwardParams, state: HeadingHold | None
) -> tuple[Command, HeadingHold]:
    """Drive ahead at ``params.v`` keeping to the corridor's centre line."""
    heading = perception.heading
    if state is None:
        state = HeadingHold(heading, known=False)
    left, right = corridor_walls(perception, params)
    if state.known and state.heading is not None and heading is not None:
        left, right = (_along(w, heading, state.heading, params) for w in (left, right))
    one = left if right is None else right if left is None else None
    if left is not None and right is not None:
        y_centre = 0.5 * (left.offset + right.offset)
        alpha = math.atan(0.5 * (left.slope + right.slope))
        omega = params.k_offset * y_centre + params.k_angle * alpha
        if heading is not None:
            state = HeadingHold(wrap(heading + alpha))
    elif one is not None and not state.known:  # no axis measured yet: the wall's is the best
        alpha = math.atan(one.slope)
        omega = params.k_angle * alpha
        if heading is not None:
            state = HeadingHold(wrap(heading + alpha), known=False)
    elif state.heading is not None and heading is not None:
        omega = params.k_heading * wrap(state.heading - heading)
    elif left is not None or right is not None:  # no heading sensor: stay parallel to the wall
        wall = left if left is not None else right
        assert wall is not None
        omega = params.k_angle * math.atan(wall.slope)
    else:
        omega = 0.0
    omega = float(np.clip(omega, -params.max_omega, params.max_omega))
    return Command(params.v, omega), state


def _along(
    wall: Wall | None, heading: float, axis: float, params: MoveForwardParams
) -> Wall | None:
    """The wall if it runs along the heading held (within ``axis_tolerance``), else None: a
    door frame, a room behind an opening, a hedge's end or a bend of a narrow corridor does not
    pull a straight off the heading it was given."""
    if wall is None:
        return None
    return (
        wall if abs(wrap(heading + math.atan(wall.slope) - axis)) <= params.axis_tolerance else None
    )


# --- turn ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class TurnParams:
    """Turn at ``omega`` rad/s (positive: left), creeping at ``v`` m/s (0: on the spot)."""

    omega: float = 0.5
    v: float = 0.0


def turn(perception: Perception, params: TurnParams, state: None) -> tuple[Command, None]:
    """Turn left (omega > 0) or right (omega < 0) at a fixed rate."""
    return Command(params.v, params.omega), None


# --- follow a heading (a skill: the heading comes at run time) -------------------------------


@dataclass(frozen=True)
class FollowHeadingParams:
    """Hold ``heading`` (rad, the DMU's relative-heading frame) at up to ``v`` m/s."""

    heading: float = 0.0
    v: float = 0.3
    k: float = 1.5
    max_omega: float = 0.8


def follow_heading(
    perception: Perception, params: FollowHeadingParams, state: None
) -> tuple[Command, None]:
    """Steer to ``params.heading``; slow down with the error, turn on the spot beyond 90°."""
    heading = perception.heading
    if heading is None:
        raise ImaError(
            "follow_heading needs a heading: no DMU yaw and no odometry in the perception",
            key="yaw",
            hint="connect the DMU (or odometry) to this behaviour's inputs",
        )
    error = wrap(params.heading - heading)
    omega = float(np.clip(params.k * error, -params.max_omega, params.max_omega))
    return Command(params.v * max(0.0, math.cos(error)), omega), None


# --- stop ------------------------------------------------------------------------------------


@dataclass(frozen=True)
class StopParams:
    """Stop takes no parameters."""


def stop(perception: Perception, params: StopParams, state: None) -> tuple[Command, None]:
    return STOP, None
