"""Basic behaviours: corridor centring, heading holding at an open side, turn, follow heading."""

import math

import numpy as np
import pytest
from world2d import World, box, drive

from behaviors.basic import (
    FollowHeadingParams,
    MoveForwardParams,
    StopParams,
    TurnParams,
    corridor_walls,
    follow_heading,
    move_forward,
    stop,
    turn,
)
from behaviors.command import STOP, Command
from behaviors.perception import Perception
from ima.errors import ImaError

# a 2.4 m wide corridor along +x, its centre line at y = 0
CORRIDOR = World(box(-2.0, 1.2, 30.0, 1.4) + box(-2.0, -1.4, 30.0, -1.2))


def test_walls_are_fitted_where_they_are() -> None:
    left, right = corridor_walls(CORRIDOR.perceive(np.array([0.0, 0.3, 0.1])), MoveForwardParams())
    assert left is not None and right is not None
    # seen from a robot 0.3 m left of centre, turned 0.1 rad left
    assert left.slope == pytest.approx(math.tan(-0.1), abs=1e-3)
    assert left.offset == pytest.approx(0.9 / math.cos(0.1), abs=1e-3)
    assert right.offset == pytest.approx(-1.5 / math.cos(0.1), abs=1e-3)


@pytest.mark.parametrize("y, sign", [(0.5, -1), (-0.5, 1)])
def test_an_offset_robot_steers_back_toward_the_centre(y: float, sign: int) -> None:
    cmd, _ = move_forward(CORRIDOR.perceive(np.array([0.0, y, 0.0])), MoveForwardParams(), None)
    assert cmd.v == 0.4 and sign * cmd.omega > 0.2


def test_centred_and_aligned_drives_straight() -> None:
    cmd, state = move_forward(CORRIDOR.perceive(np.zeros(3)), MoveForwardParams(), None)
    assert cmd == Command(0.4, pytest.approx(0.0, abs=1e-6))
    assert state.heading == pytest.approx(0.0, abs=1e-6)


def test_centring_converges_in_closed_loop() -> None:
    state = [None]

    def ctl(p: Perception) -> Command:
        cmd, state[0] = move_forward(p, MoveForwardParams(), state[0])
        return cmd

    run = drive(CORRIDOR, (0.0, -0.6, 0.3), ctl, 150)  # 15 s, 6 m
    tail = run.poses[-30:]
    assert np.max(np.abs(tail[:, 1])) < 0.05 and np.max(np.abs(tail[:, 2])) < 0.03
    # never nearer a wall (but for the rear corner, which swings 4 mm out as the 1 m body turns
    # parallel to the corridor)
    assert run.min_clearance >= CORRIDOR.clearance(run.poses[0]) - 0.005
    # well damped: it crosses the centre line at most once
    crossings = np.sum(np.diff(np.sign(run.poses[:, 1] + 1e-9)) != 0)
    assert crossings <= 1


def test_heading_is_held_past_an_open_side() -> None:
    # the left wall has a 3 m gap (a side corridor) from x = 3 to 6
    world = World(box(-2.0, 1.2, 3.0, 1.4) + box(6.0, 1.2, 30.0, 1.4) + box(-2.0, -1.4, 30.0, -1.2))
    state = [None]
    headings = []

    def ctl(p: Perception) -> Command:
        cmd, state[0] = move_forward(p, MoveForwardParams(), state[0])
        headings.append(state[0].heading)
        return cmd

    run = drive(world, (0.0, 0.0, 0.0), ctl, 200)
    passing = (run.poses[:, 0] > 2.0) & (run.poses[:, 0] < 6.0)
    assert passing.sum() > 5
    assert np.max(np.abs(run.poses[passing, 1])) < 0.05  # no lurch into the side corridor
    assert np.max(np.abs(run.poses[passing, 2])) < 0.02


def test_put_down_askew_beside_an_open_side_it_turns_parallel_to_the_one_wall() -> None:
    # only the right wall for the first 6 m (a lounge opens on the left), then both
    world = World(box(-2.0, -1.4, 30.0, -1.2) + box(6.0, 1.2, 30.0, 1.4))
    state = [None]

    def ctl(p: Perception) -> Command:
        cmd, state[0] = move_forward(p, MoveForwardParams(), state[0])
        return cmd

    run = drive(world, (0.0, 0.0, -0.2), ctl, 60)  # 11 degrees towards the wall, 2.4 m
    assert abs(run.poses[-1, 2]) < 0.03  # along the wall, not holding the error
    assert run.min_clearance > 0.7  # held off the wall it was heading for (start: 0.85 m)
    assert state[0].heading == pytest.approx(0.0, abs=0.03) and not state[0].known


def test_turn_and_stop() -> None:
    p = Perception()
    assert turn(p, TurnParams(omega=-0.4), None) == (Command(0.0, -0.4), None)
    assert turn(p, TurnParams(omega=0.5, v=0.1), None) == (Command(0.1, 0.5), None)
    assert stop(p, StopParams(), None) == (STOP, None)


@pytest.mark.parametrize("start", [0.0, 1.0, -2.5, 3.1])
def test_follow_heading_converges(start: float) -> None:
    target = 0.7
    params = FollowHeadingParams(heading=target, v=0.3)
    open_field = World([(100.0, 100.0, 100.0, 101.0)])
    run = drive(open_field, (0.0, 0.0, start), lambda p: follow_heading(p, params, None)[0], 100)
    error = (run.poses[-20:, 2] - target + math.pi) % (2 * math.pi) - math.pi
    assert np.max(np.abs(error)) < 1e-3
    assert run.commands[-1].v == pytest.approx(0.3)


def test_follow_heading_turns_on_the_spot_when_facing_away() -> None:
    cmd, _ = follow_heading(Perception(yaw=0.0), FollowHeadingParams(heading=math.pi - 0.1), None)
    assert cmd.v == 0.0 and cmd.omega == pytest.approx(0.8)


def test_follow_heading_needs_a_heading() -> None:
    with pytest.raises(ImaError) as err:
        follow_heading(Perception(), FollowHeadingParams(), None)
    assert err.value.key == "yaw"
