"""Obstacle avoidance as an Arkin motor schema, with a wall-following escape from local minima.

Two schemas are summed (thesis ch. VII, after Arkin 1998): *move-to-goal* pulls with constant
magnitude ``goal_gain`` toward a goal point (odometry frame) or along a goal heading;
*avoid-obstacle* pushes away from each obstacle, magnitude 0 beyond the influence distance S,
``obstacle_gain * (S - d) / (S - R)`` between the safety radius R and S, and steeply more inside
R. A laser sees a wall as a hundred echoes; to count it as a handful of obstacles rather than a
hundred, the echoes are binned into angular sectors and only the nearest in each one repels
(along the sector's centre bearing). A purely radial push only brakes the robot in front of an
obstacle dead ahead, so each echo ahead (bearing b, |b| < 90°) adds a rotational part,
``swirl * magnitude * cos b`` perpendicular to it and away from its side: the robot starts to
steer round a box while it is still far from it.

The field vector F becomes a unicycle command: ``omega = k_omega * angle(F)`` and
``v = max_v * min(1, |F| / goal_gain) * max(0, cos angle(F))``, so the robot turns on the spot
toward a field that points behind it and slows where the field is weak.

The known failure of the sum is the local minimum (a U-shaped trap, a wall square across the
goal), where F vanishes or the robot dithers without getting anywhere. Detected as ``|F|``
under ``stuck_field * goal_gain``, or less than ``min_progress`` metres travelled over the last
``window`` steps (without odometry: commanded speeds averaging under ``crawl * max_v``, the
robot rocking on the spot), it is escaped by *wall following*: a tangential field along the nearest
obstacle (the obstacle kept on one side at ``follow_distance``), Bug2-style, until the robot is
``leave_margin`` closer to the goal than where it got stuck with the way to the goal clear, and
for at most ``escape_steps`` steps, or until it has taken the robot ``max_detour`` further from
the goal than where it began: in a corridor the wall on the kept side can lead all the way back
the way the robot came (a box passed on the left swings the robot round onto the wall behind
it), and a detour deeper than any trap worth escaping has lost the way. A timed-out or lost
escape flips the side for the next one, so a trap that defeats one side is tried from the
other. Likewise an escape that has turned the robot through ``max_turn`` (a turn and a half,
more than rounding a U takes) has gone round in a loop, following no wall that leads out.
Without odometry, progress cannot be measured and each escape simply lasts
``escape_steps``.

Laser and sonar leave blind sectors beside and behind Scooter, so a wall being followed can
vanish as the robot turns; with odometry the schema keeps the echoes of the last
``memory_steps`` steps (2 s at 10 Hz) in the odometry frame and reasons over all of them. The
state is an explicit frozen :class:`FieldState`.

A person walking the same way is not an obstacle to swerve past at a hand's breadth: with
odometry, a lead object moving away in the lane ahead caps the speed so the robot follows it at
``follow_gap`` until it is ``pass_clearance`` clear of the body's side
(:mod:`behaviors.keep_distance`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from behaviors.command import STOP, Command
from behaviors.keep_distance import Track, follow_cap, objects, update_tracks
from behaviors.perception import Perception
from ima.config import ParamError
from ima.errors import ImaError
from ima.geometry import angle_diff, to_body, to_world


@dataclass(frozen=True)
class FieldParams:
    """Goal (a point in the odometry frame, or a heading) and the schema gains and distances."""

    goal_x: float | None = None
    goal_y: float | None = None
    goal_heading: float | None = None
    goal_gain: float = 1.0
    goal_tolerance: float = 0.3
    slow_radius: float = 1.0
    influence: float = 1.2
    safety: float = 0.45
    obstacle_gain: float = 0.4
    swirl: float = 2.0
    sector_deg: float = 10.0
    max_v: float = 0.5
    k_omega: float = 1.5
    max_omega: float = 1.0
    stuck_field: float = 0.15
    window: int = 40
    min_progress: float = 0.2
    crawl: float = 0.1
    follow_distance: float = 0.9
    follow_range: float = 3.0
    lane: float = 0.45
    lane_depth: float = 1.1
    leave_margin: float = 0.2
    escape_steps: int = 400
    max_detour: float = 3.0
    max_turn: float = 3.0 * math.pi
    memory_steps: int = 20
    half_length: float = 0.5
    half_width: float = 0.35
    pass_clearance: float = 0.3
    follow_gap: float = 0.8
    follow_gain: float = 0.5
    period: float = 0.1

    def __post_init__(self) -> None:
        has_point = self.goal_x is not None or self.goal_y is not None
        if has_point and (self.goal_x is None or self.goal_y is None):
            raise ParamError("a goal point needs both goal_x and goal_y", "goal_x")
        if has_point == (self.goal_heading is not None):
            raise ParamError(
                "give exactly one goal: a point (goal_x, goal_y) or a goal_heading", "goal_heading"
            )
        if not 0.0 < self.safety < self.influence:
            raise ParamError("need 0 < safety < influence", "safety")
        if self.max_detour <= 0.0:
            raise ParamError("max_detour must be a positive distance (m)", "max_detour")
        if self.max_turn <= 0.0:
            raise ParamError("max_turn must be a positive angle (rad)", "max_turn")
        if self.window < 2 or self.escape_steps < 1:
            raise ParamError("window must be >= 2 and escape_steps >= 1", "window")
        if self.period <= 0.0:
            raise ParamError("period (the step interval) must be positive seconds", "period")


@dataclass(frozen=True, slots=True, eq=False)
class FieldState:
    """What the schema remembers between steps.

    ``trail``: the last ``window`` odometry positions; ``speeds``: the last ``window``
    commanded speeds while seeking (progress when there is no odometry); ``mode``:
    ``"seek"`` or ``"escape"``;
    ``side``: the side the obstacle is kept on while escaping (+1 left, -1 right; 0 = choose
    the one that heads toward the goal); ``steps``: steps into the current escape;
    ``entry``: the goal progress where the escape began; ``escapes``: escapes so far;
    ``turning``: the sign of the last turn, kept while the field points nearly straight behind
    (where its angle flips between +pi and -pi and the robot would rock on the spot);
    ``memory``: the echoes of the last ``memory_steps`` steps in the odometry frame;
    ``leads``: the small objects tracked in the laser scan (:mod:`behaviors.keep_distance`);
    ``turned``: the heading change summed over the current escape, ``heading`` the last one.
    """

    trail: tuple[tuple[float, float], ...] = ()
    speeds: tuple[float, ...] = ()
    mode: str = "seek"
    side: int = 0
    steps: int = 0
    entry: float = 0.0
    escapes: int = 0
    turning: int = 0
    memory: tuple[np.ndarray, ...] = ()
    leads: tuple[Track, ...] = ()
    turned: float = 0.0
    heading: float | None = None


def attraction(perception: Perception, params: FieldParams) -> tuple[np.ndarray, float | None]:
    """The move-to-goal vector in the robot frame, and the distance to a goal point."""
    if params.goal_heading is not None:
        heading = perception.heading
        if heading is None:
            raise ImaError("a goal heading needs the DMU yaw or odometry", key="goal_heading")
        a = params.goal_heading - heading
        return params.goal_gain * np.array([math.cos(a), math.sin(a)]), None
    if perception.odom is None:
        raise ImaError("a goal point needs odometry in the perception", key="goal_x")
    x, y, theta = perception.odom
    g = np.array(to_body((x, y, theta), (params.goal_x, params.goal_y)), dtype=float)
    dist = float(np.hypot(*g))
    if dist == 0.0:
        return np.zeros(2), 0.0
    return params.goal_gain * min(1.0, dist / params.slow_radius) * g / dist, dist


def nearest_per_sector(points: np.ndarray, sector: float) -> tuple[np.ndarray, np.ndarray]:
    """Per angular sector (centred on straight ahead), the nearest echo's distance and the
    sector's centre bearing: mirror-symmetric, so a scene and its mirror image repel alike."""
    if len(points) == 0:
        return np.zeros(0), np.zeros(0)
    n = max(1, round(2.0 * math.pi / sector))
    step = 2.0 * math.pi / n
    d = np.hypot(points[:, 0], points[:, 1])
    bins = np.round(np.arctan2(points[:, 1], points[:, 0]) / step).astype(int) % n
    order = np.lexsort((d, bins))
    keys, first = np.unique(bins[order], return_index=True)
    return d[order[first]], keys * step


def repulsion(points: np.ndarray, params: FieldParams) -> np.ndarray:
    """The avoid-obstacle vector: Arkin's linear fall-off, steep inside the safety radius."""
    d, bearing = nearest_per_sector(points, math.radians(params.sector_deg))
    if len(d) == 0:
        return np.zeros(2)
    d = np.maximum(d, 1e-3)
    s, r = params.influence, params.safety
    mag = np.where(d > r, (s - d) / (s - r), 1.0 + 10.0 * (r - d) / r)
    mag = params.obstacle_gain * np.clip(mag, 0.0, None)
    c, s_ = np.cos(bearing), np.sin(bearing)
    push = -np.array([np.sum(mag * c), np.sum(mag * s_)])
    # the rotational part: an echo ahead also pushes sideways, away from its own side
    # (one dead ahead pushes right: a symmetric scene must not balance the robot to a halt)
    ahead = params.swirl * mag * np.clip(c, 0.0, None) * np.where(s_ >= 0.0, 1.0, -1.0)
    return push + np.array([np.sum(ahead * s_), -np.sum(ahead * c)])


def _nearest(
    points: np.ndarray, params: FieldParams, side: int = 0
) -> tuple[np.ndarray, float] | None:
    """Unit vector toward the obstacle to follow, and its distance.

    That is the nearest echo within ``follow_range`` on the kept ``side`` (any side for 0),
    so that in a corridor the wall across the way does not take over; unless something
    blocks the lane ahead (``lane`` either side, closer than ``lane_depth``): then the
    nearest blocking one, so that at an inside corner the robot turns away from the wall it
    meets instead of driving on along the one beside it.
    """
    if len(points) == 0:
        return None
    d = np.hypot(points[:, 0], points[:, 1])
    ahead = (
        (points[:, 0] > 0.0)
        & (np.abs(points[:, 1]) <= params.lane)
        & (points[:, 0] < params.lane_depth)
    )
    if np.any(ahead):
        d = np.where(ahead, d, np.inf)
    elif side != 0 and np.any(side * points[:, 1] > 0.0):
        d = np.where(side * points[:, 1] > 0.0, d, np.inf)
    i = int(np.argmin(d))
    if d[i] > params.follow_range or d[i] == 0.0:
        return None
    return points[i] / d[i], float(d[i])


def _tangent(toward: np.ndarray, side: int) -> np.ndarray:
    # Keep the obstacle on the left (side +1): the direction toward it, turned clockwise.
    return np.array([toward[1], -toward[0]]) * side


def follow_wall(points: np.ndarray, side: int, params: FieldParams) -> np.ndarray | None:
    """A field along the nearest obstacle, kept on ``side`` (+1 left) at ``follow_distance``."""
    near = _nearest(points, params, side)
    if near is None:
        return None
    toward, d = near
    correction = float(np.clip(d - params.follow_distance, -1.0, 1.0))
    return _tangent(toward, side) + correction * toward


TURN_LOCK = math.radians(150.0)


def to_command(field: np.ndarray, params: FieldParams, turning: int = 0) -> Command:
    """The unicycle command that follows ``field``; beyond 150° off, keep turning ``turning``."""
    mag = float(np.hypot(*field))
    if mag == 0.0:
        return STOP
    phi = math.atan2(field[1], field[0])
    if abs(phi) > TURN_LOCK and turning != 0:
        phi = math.copysign(abs(phi), turning)
    omega = float(np.clip(params.k_omega * phi, -params.max_omega, params.max_omega))
    v = params.max_v * min(1.0, mag / params.goal_gain) * max(0.0, math.cos(phi))
    return Command(v, omega)


def _steer(field: np.ndarray, params: FieldParams, state: FieldState) -> tuple[Command, FieldState]:
    cmd = to_command(field, params, state.turning)
    if abs(cmd.omega) > 1e-3:
        state = replace(state, turning=1 if cmd.omega > 0 else -1)
    return cmd, state


def _progress(perception: Perception, params: FieldParams, dist: float | None) -> float | None:
    """Larger is nearer the goal: minus the distance to a point, or distance along the heading."""
    if dist is not None:
        return -dist
    if perception.odom is None or params.goal_heading is None:
        return None
    x, y, _ = perception.odom
    return x * math.cos(params.goal_heading) + y * math.sin(params.goal_heading)


def potential_field(
    perception: Perception, params: FieldParams, state: FieldState | None
) -> tuple[Command, FieldState]:
    """One step of the summed schemas, escaping a local minimum by following the wall, and
    no faster than keeps ``follow_gap`` behind a lead walking away in the lane ahead."""
    state = state if state is not None else FieldState()
    cmd, state = _schemas(perception, params, state)
    if perception.odom is None:
        return cmd, state
    seen = [_to_odom(obj, perception.odom) for obj in objects(perception.laser_points())]
    leads = update_tracks(state.leads, seen, params.period)
    state = replace(state, leads=leads)
    if cmd.v > 0.0:
        cap = follow_cap(
            leads,
            perception.odom,
            params.period,
            params.half_length,
            params.half_width,
            params.pass_clearance,
            params.follow_gap,
            params.follow_gain,
        )
        if cap is not None and cap < cmd.v:
            cmd = Command(cap, cmd.omega)
    return cmd, state


def _schemas(
    perception: Perception, params: FieldParams, state: FieldState
) -> tuple[Command, FieldState]:
    goal, dist = attraction(perception, params)
    if dist is not None and dist <= params.goal_tolerance:
        return STOP, FieldState(side=state.side, escapes=state.escapes, memory=state.memory)
    points = perception.obstacles()
    progress = _progress(perception, params, dist)
    trail, memory = state.trail, state.memory
    if perception.odom is not None:
        trail = (*trail, (perception.odom[0], perception.odom[1]))[-params.window :]
        if params.memory_steps > 0:
            memory = (*memory, _to_odom(points, perception.odom))[-params.memory_steps :]
            points = _from_odom(np.concatenate(memory), perception.odom)
    state = replace(state, trail=trail, memory=memory)

    if state.mode == "escape":
        steps = state.steps + 1
        done = (
            progress is not None
            and progress >= state.entry + params.leave_margin
            and _clear_toward(points, goal, params)
        )
        lost = progress is not None and progress < state.entry - params.max_detour
        heading = perception.odom[2] if perception.odom is not None else None
        turned = state.turned
        if heading is not None and state.heading is not None:
            turned += angle_diff(heading, state.heading)
        circled = abs(turned) > params.max_turn
        timed_out = steps >= params.escape_steps
        if not (done or timed_out or lost or circled):
            field = follow_wall(points, state.side, params)
            if field is not None:
                return _steer(
                    field, params, replace(state, steps=steps, turned=turned, heading=heading)
                )
        # back to seeking; a failed escape tries the other side next time
        side = -state.side if not done else 0
        state = replace(
            state, mode="seek", steps=0, side=side, trail=trail[-1:], speeds=(), turned=0.0
        )

    field = goal + repulsion(points, params)
    if _stuck(field, state, params):
        side = state.side or _side_toward(points, goal, params)
        follow = follow_wall(points, side, params)
        if follow is not None:
            escape = FieldState(
                trail=trail[-1:],
                mode="escape",
                side=side,
                entry=progress if progress is not None else 0.0,
                escapes=state.escapes + 1,
                memory=memory,
                turning=-side,  # turn away from the wall we keep on our side
                heading=perception.odom[2] if perception.odom is not None else None,
            )
            return _steer(follow, params, escape)
    cmd, state = _steer(field, params, state)
    return cmd, replace(state, speeds=(*state.speeds, cmd.v)[-params.window :])


def _to_odom(points: np.ndarray, odom: tuple[float, float, float]) -> np.ndarray:
    return np.asarray(to_world(odom, np.asarray(points, dtype=float).reshape(-1, 2)))


def _from_odom(points: np.ndarray, odom: tuple[float, float, float]) -> np.ndarray:
    return np.asarray(to_body(odom, np.asarray(points, dtype=float).reshape(-1, 2)))


def _clear_toward(points: np.ndarray, goal: np.ndarray, params: FieldParams) -> bool:
    """Whether the lane toward the goal is free of echoes out to the influence distance."""
    norm = float(np.hypot(*goal))
    if norm == 0.0 or len(points) == 0:
        return True
    c, s = goal / norm
    along = points[:, 0] * c + points[:, 1] * s
    across = -points[:, 0] * s + points[:, 1] * c
    return not np.any((along > 0.0) & (along < params.influence) & (np.abs(across) <= params.lane))


def _stuck(field: np.ndarray, state: FieldState, params: FieldParams) -> bool:
    """A vanishing field, or a window of steps that got nowhere (or, blind, barely moved)."""
    if float(np.hypot(*field)) < params.stuck_field * params.goal_gain:
        return True
    trail = state.trail
    if not trail and len(state.speeds) >= params.window:
        return float(np.mean(state.speeds)) < params.crawl * params.max_v
    if len(trail) < params.window:
        return False
    (x0, y0), (x1, y1) = trail[0], trail[-1]
    return math.hypot(x1 - x0, y1 - y0) < params.min_progress


def _side_toward(points: np.ndarray, goal: np.ndarray, params: FieldParams) -> int:
    """The side whose wall-following tangent heads more toward the goal (left on a tie)."""
    near = _nearest(points, params)
    if near is None:
        return 1
    lean = float(np.dot(_tangent(near[0], 1), goal))
    return -1 if lean < -0.05 * params.goal_gain else 1
