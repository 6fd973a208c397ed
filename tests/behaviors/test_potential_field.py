"""Potential field: analytic directions, goal arrival, and escape from a U-shaped trap."""

import math

import numpy as np
import pytest
from world2d import RANGES, SCOOTER, World, box, drive, integrate

from behaviors.command import STOP, Command
from behaviors.emergency_stop import emergency_stop
from behaviors.perception import Perception
from behaviors.potential_field import FieldParams, FieldState, potential_field, repulsion
from ima.errors import ImaError


def clear_scan() -> np.ndarray:
    return np.full(181, 8.0)


def test_goal_straight_ahead_and_no_obstacle_drives_straight_at_full_speed() -> None:
    p = Perception(**RANGES, laser_ranges=clear_scan(), odom=(0.0, 0.0, 0.0))
    cmd, state = potential_field(p, FieldParams(goal_x=5.0, goal_y=0.0), None)
    assert cmd == Command(0.5, 0.0)
    assert state.mode == "seek"


def test_goal_to_the_left_turns_left_and_goal_behind_turns_on_the_spot() -> None:
    p = Perception(**RANGES, laser_ranges=clear_scan(), odom=(0.0, 0.0, 0.0))
    left, _ = potential_field(p, FieldParams(goal_x=3.0, goal_y=1.0), None)
    bearing = math.atan2(1.0, 3.0)
    assert left.omega == pytest.approx(1.5 * bearing)
    assert left.v == pytest.approx(0.5 * math.cos(bearing))
    behind, _ = potential_field(p, FieldParams(goal_heading=math.pi - 0.2), None)
    assert behind.v == 0.0 and behind.omega == 1.0


def test_an_obstacle_ahead_left_steers_right() -> None:
    scan = clear_scan()
    scan[110:121] = 1.0  # 20-30 degrees left, 1 m away
    p = Perception(**RANGES, laser_ranges=scan, yaw=0.0)
    cmd, _ = potential_field(p, FieldParams(goal_heading=0.0), None)
    assert cmd.omega < -0.05 and cmd.v > 0.0
    mirrored = Perception(**RANGES, laser_ranges=scan[::-1].copy(), yaw=0.0)
    assert potential_field(mirrored, FieldParams(goal_heading=0.0), None)[0].omega == pytest.approx(
        -cmd.omega
    )


def test_repulsion_follows_arkins_linear_falloff() -> None:
    params = FieldParams(goal_heading=0.0, influence=1.5, safety=0.5, obstacle_gain=1.0, swirl=0)
    at = lambda d: repulsion(np.array([[0.0, d]]), params)  # noqa: E731  (on the left)
    assert at(2.0) == pytest.approx([0.0, 0.0])
    assert at(1.0) == pytest.approx([0.0, -0.5])
    assert at(0.5) == pytest.approx([0.0, -1.0])
    assert at(0.25)[1] < -5.0  # steep inside the safety radius


def test_the_rotational_part_turns_away_from_an_echo_ahead() -> None:
    params = FieldParams(goal_heading=0.0, influence=1.5, safety=0.5, obstacle_gain=1.0, swirl=2)
    b = math.radians(30.0)  # 1 m away, 30 degrees left: pushed back and to the right
    push = repulsion(np.array([[math.cos(b), math.sin(b)]]), params)
    radial = -0.5 * np.array([math.cos(b), math.sin(b)])
    sideways = 2.0 * 0.5 * math.cos(b) * np.array([math.sin(b), -math.cos(b)])
    assert push == pytest.approx(radial + sideways)
    assert repulsion(np.array([[0.0, 1.0]]), params) == pytest.approx([0.0, -0.5])  # beside: none


def test_a_wall_seen_as_many_echoes_repels_like_a_few_obstacles() -> None:
    params = FieldParams(goal_heading=0.0, swirl=0.0)
    wall = np.column_stack([np.full(181, 1.0), np.linspace(-0.9, 0.9, 181)])
    each = repulsion(wall, FieldParams(goal_heading=0.0, sector_deg=0.01, swirl=0.0))
    binned = repulsion(wall, params)
    assert binned[0] < 0 and abs(binned[1]) < 0.05 * abs(binned[0])
    assert abs(binned[0]) < abs(each[0]) / 10  # ~10 sectors, not 181 echoes


def test_the_goal_reached_stops_the_robot() -> None:
    p = Perception(**RANGES, laser_ranges=clear_scan(), odom=(4.9, 0.1, 1.0))
    cmd, state = potential_field(p, FieldParams(goal_x=5.0, goal_y=0.0), FieldState(mode="escape"))
    assert cmd == STOP and state.mode == "seek"


def test_params_need_exactly_one_goal_and_the_sensor_it_implies() -> None:
    with pytest.raises(ImaError):
        FieldParams()
    with pytest.raises(ImaError):
        FieldParams(goal_x=1.0, goal_y=0.0, goal_heading=0.0)
    with pytest.raises(ImaError):
        FieldParams(goal_x=1.0)
    with pytest.raises(ImaError) as err:
        potential_field(Perception(), FieldParams(goal_x=1.0, goal_y=0.0), None)
    assert err.value.key == "goal_x"


def u_trap(depth: float, half: float, base_x: float = 3.0, t: float = 0.1) -> World:
    """A U open toward -x: two arms ``depth`` long, ``2 * half`` apart, a base at ``base_x``."""
    return World(
        box(base_x - depth, half, base_x, half + t)
        + box(base_x, -half - t, base_x + t, half + t)
        + box(base_x - depth, -half - t, base_x, -half)
    )


def run_field(world: World, start, params: FieldParams, steps: int, reached):
    state: list[FieldState | None] = [None]
    modes = []

    def ctl(p: Perception) -> Command:
        cmd, state[0] = potential_field(p, params, state[0])
        modes.append(state[0].mode)
        return emergency_stop(cmd, p, SCOOTER)

    return drive(world, start, ctl, steps, until=reached), state[0], modes


@pytest.mark.slow
@pytest.mark.parametrize(
    "depth, half, y0, goal_y",
    [(2.0, 1.5, 0.0, 0.0), (2.4, 1.25, 0.3, -0.6), (1.6, 1.7, -0.4, 0.9)],
)
def test_the_robot_escapes_a_u_trap_and_reaches_the_goal(depth, half, y0, goal_y) -> None:
    # the goal lies behind the base of the U: the summed field has its minimum inside it
    world = u_trap(depth, half)
    params = FieldParams(goal_x=6.0, goal_y=goal_y)
    run, state, modes = run_field(
        world,
        (0.0, y0, 0.0),
        params,
        steps=900,  # 90 s at 10 Hz
        reached=lambda q: math.hypot(q[0] - 6.0, q[1] - goal_y) < params.goal_tolerance + 0.05,
    )
    assert len(run.commands) < 900, "did not reach the goal"
    assert "escape" in modes and 1 <= state.escapes <= 2
    assert run.min_clearance > 0.2
    # without the escape the same field stays in the trap
    plain = FieldParams(goal_x=6.0, goal_y=goal_y, escape_steps=1)
    trapped, _, _ = run_field(world, (0.0, y0, 0.0), plain, 900, None)
    assert np.max(trapped.poses[:, 0]) < 3.0


def test_escape_without_odometry_is_bounded_in_time() -> None:
    world = u_trap(2.0, 1.5)
    params = FieldParams(goal_heading=0.0, escape_steps=50)
    state = FieldState()
    pose = np.array([0.0, 0.0, 0.0])
    escaping, worst = [], world.clearance(pose)
    for _ in range(600):
        seen = world.perceive(pose)
        blind = Perception(
            **RANGES,
            laser_ranges=seen.laser_ranges,
            sonar_ranges=seen.sonar_ranges,
            sonar_angles=seen.sonar_angles,
            yaw=seen.yaw,
        )
        cmd, state = potential_field(blind, params, state)
        escaping.append(state.steps if state.mode == "escape" else 0)
        pose = integrate(pose, emergency_stop(cmd, blind, SCOOTER), 0.1)
        worst = min(worst, world.clearance(pose))
    assert state.escapes >= 1
    assert max(escaping) == params.escape_steps - 1  # each escape ends on its time bound
    assert worst > 0.1


@pytest.mark.parametrize("box_y", [0.35, -0.3, 0.6])
def test_avoidance_gets_around_a_box_in_a_corridor(box_y: float) -> None:
    # a 2.4 m corridor with a 0.5 m box in the way, the goal 10 m down it
    walls = box(-2.0, 1.2, 14.0, 1.4) + box(-2.0, -1.4, 14.0, -1.2)
    world = World(walls + box(4.0, box_y - 0.25, 4.5, box_y + 0.25))
    params = FieldParams(goal_x=10.0, goal_y=0.0)
    run, _, _ = run_field(
        world, (0.0, 0.0, 0.0), params, 400, lambda q: math.hypot(q[0] - 10.0, q[1]) < 0.35
    )
    assert len(run.commands) < 400, "did not reach the goal"
    assert run.min_clearance > 0.1


def wall_on_the_right(y: float = -0.8) -> np.ndarray:
    """A laser scan of a straight wall along the robot, ``-y`` metres to its right."""
    a = np.radians(np.arange(181) - 90.0)
    with np.errstate(divide="ignore"):
        r = np.where(a < 0.0, y / np.sin(a), np.inf)
    return np.minimum(r, 8.0)


@pytest.mark.parametrize("max_detour, still_escaping", [(3.0, False), (20.0, True)])
def test_an_escape_that_has_lost_ground_ends_and_flips_the_side(max_detour, still_escaping):
    # the robot began its escape 5 m from the goal; the followed wall has led it to 10 m off
    params = FieldParams(goal_x=10.0, goal_y=0.0, max_detour=max_detour)
    escaping = FieldState(mode="escape", side=-1, entry=-5.0, steps=50, escapes=1)
    seen = Perception(**RANGES, laser_ranges=wall_on_the_right(), odom=(0.0, 0.0, 0.0))
    _, state = potential_field(seen, params, escaping)
    assert (state.mode == "escape") == still_escaping
    assert state.side == (-1 if still_escaping else 1)


def test_max_detour_must_be_positive() -> None:
    with pytest.raises(ImaError) as err:
        FieldParams(goal_x=1.0, goal_y=0.0, max_detour=0.0)
    assert err.value.key == "max_detour"


@pytest.mark.parametrize("turned_before, still_escaping", [(0.0, True), (3 * math.pi - 0.1, False)])
def test_an_escape_that_has_gone_round_a_loop_ends_and_flips_the_side(
    turned_before: float, still_escaping: bool
) -> None:
    # neither nearer the goal nor lost: only the heading summed over the escape differs
    params = FieldParams(goal_x=10.0, goal_y=0.0)
    escaping = FieldState(
        mode="escape", side=-1, entry=-10.0, steps=50, escapes=1, turned=turned_before, heading=0.0
    )
    seen = Perception(**RANGES, laser_ranges=wall_on_the_right(), odom=(0.0, 0.0, 0.2))
    _, state = potential_field(seen, params, escaping)
    assert (state.mode == "escape") == still_escaping
    assert state.side == (-1 if still_escaping else 1)
    if still_escaping:
        assert state.turned == pytest.approx(0.2) and state.heading == pytest.approx(0.2)
