"""Emergency stop: forward motion into a close obstacle is cut; turning and backing pass."""

import math

import numpy as np
import pytest
from world2d import RANGES, SONAR_ANGLES, World, box, drive

from behaviors.command import Command
from behaviors.emergency_stop import emergency_stop
from behaviors.perception import Perception
from ima.robot import load_robot

BODY = load_robot("scooter").base.footprint
ANGLES = -math.pi / 2 + np.arange(181) * math.pi / 180


def facing_wall(gap: float, rear: float = 10.0) -> Perception:
    """Scooter square to a wall ``gap`` metres in front of its bumper."""
    x = BODY.half_length + gap
    angles = ANGLES
    with np.errstate(divide="ignore"):
        laser = np.where(np.cos(angles) > 1e-9, x / np.cos(angles), np.inf)
    sonar = np.full(17, 10.0)
    sonar[np.cos(SONAR_ANGLES) < -0.9] = rear
    return Perception(
        **RANGES,
        laser_ranges=np.minimum(laser, 8.0),
        sonar_ranges=sonar,
        sonar_angles=SONAR_ANGLES,
    )


def test_full_speed_forward_is_cut_at_once_but_the_turn_passes() -> None:
    assert emergency_stop(Command(0.5, 0.0), facing_wall(0.45), BODY) == Command(0.0, 0.0)
    assert emergency_stop(Command(0.5, 0.3), facing_wall(0.45), BODY) == Command(0.0, 0.3)


def test_distance_is_measured_from_the_front_bumper() -> None:
    assert emergency_stop(Command(0.5, 0.0), facing_wall(0.49), BODY).v == 0.0
    assert emergency_stop(Command(0.5, 0.0), facing_wall(0.51), BODY).v == 0.5
    assert emergency_stop(Command(0.5, 0.0), facing_wall(0.2), BODY, stop_distance=0.1).v == 0.5


def test_turning_in_place_and_backing_away_stay_possible() -> None:
    close = facing_wall(0.05)
    assert emergency_stop(Command(0.0, -1.0), close, BODY) == Command(0.0, -1.0)
    assert emergency_stop(Command(-0.3, 0.2), close, BODY) == Command(-0.3, 0.2)


def test_backing_is_stopped_by_the_rear_sonar() -> None:
    behind = facing_wall(2.0, rear=BODY.half_length + 0.3)
    assert emergency_stop(Command(-0.3, 0.0), behind, BODY).v == 0.0
    assert emergency_stop(Command(0.5, 0.0), behind, BODY).v == 0.5


def test_an_obstacle_beside_the_path_does_not_stop_the_robot() -> None:
    side = np.full(181, 8.0)
    side[170:181] = 0.5  # a wall 0.5 m to the left, along the robot
    assert emergency_stop(Command(0.5, 0.0), Perception(**RANGES, laser_ranges=side), BODY).v == 0.5


def test_a_direction_no_sensor_sees_is_blocked() -> None:
    laser_only = Perception(**RANGES, laser_ranges=np.full(181, 8.0))
    assert emergency_stop(Command(0.5, 0.0), laser_only, BODY).v == 0.5
    assert emergency_stop(Command(-0.2, 0.0), laser_only, BODY).v == 0.0
    assert emergency_stop(Command(0.5, 0.0), Perception(), BODY).v == 0.0


@pytest.mark.parametrize("offset", [0.0, 0.2, -0.25])
def test_driving_at_a_wall_at_full_speed_stops_short_of_it(offset: float) -> None:
    # the robot sees, then moves 0.1 s (5 cm at full speed): it stops within one step of the
    # stop distance; the sonar's 25-degree cone may stop it up to a centimetre or two early
    world = World(box(4.0, -3.0, 4.2, 3.0))
    run = drive(
        world, (0.0, offset, 0.0), lambda p: emergency_stop(Command(0.5, 0.0), p, BODY), 120
    )
    gap = 4.0 - run.poses[-1][0] - BODY.half_length
    assert run.commands[-1].v == 0.0
    assert 0.5 - 0.05 - 1e-9 <= gap < 0.5 + 0.05
    assert run.min_clearance == pytest.approx(gap)


@pytest.mark.parametrize("blind", [math.nan, -1.0])
def test_a_blind_laser_stops_the_robot(blind: float) -> None:
    """An all-NaN (or all -1) scan is no clear road: forward motion is cut, turning passes."""
    scan = Perception(**RANGES, laser_ranges=np.full(181, blind))
    assert emergency_stop(Command(0.3, 0.1), scan, BODY) == Command(0.0, 0.1)
