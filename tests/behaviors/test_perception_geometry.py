"""Perception: echoes become points in the robot frame; the swept corridor is measured right."""

import math

import numpy as np
import pytest
from world2d import RANGES

from behaviors.perception import Perception
from ima.errors import ImaError
from ima.messages import DMU_COMPONENTS, Dmu, LaserScan, Odometry, RangeArray
from ima.robot import load_robot


def scan_with(beams: dict[int, float]) -> np.ndarray:
    r = np.full(181, 8.0)
    for i, value in beams.items():
        r[i] = value
    return r


LASER_ANGLES = -math.pi / 2 + np.arange(181) * (math.pi / 180)


def test_scooter_laser_beams_follow_the_convention() -> None:
    angles = load_robot("scooter").sensors.laser.angles
    assert angles[0] == pytest.approx(-math.pi / 2)
    assert angles[90] == pytest.approx(0.0, abs=1e-12)
    assert angles[180] == pytest.approx(math.pi / 2)
    np.testing.assert_allclose(angles, LASER_ANGLES, atol=1e-12)


def test_obstacles_are_echoes_in_the_robot_frame_and_max_range_is_no_echo() -> None:
    p = Perception(
        **RANGES,
        laser_ranges=scan_with({90: 2.0, 180: 1.0}),
        sonar_ranges=np.array([3.0, 10.0, math.inf]),
        sonar_angles=np.array([math.pi, 0.0, 0.5]),
    )
    pts = p.obstacles()
    assert pts.shape == (3, 2)
    np.testing.assert_allclose(pts, [[2.0, 0.0], [0.0, 1.0], [-3.0, 0.0]], atol=1e-12)


@pytest.mark.parametrize("bad", [math.nan, -1.0, -math.inf, 0.1])
def test_a_reading_that_cannot_be_trusted_is_an_obstacle_at_the_minimum_range(bad) -> None:
    """NaN, negative, or below the sensor's minimum: an echo at the minimum, never free space."""
    p = Perception(
        **RANGES,
        laser_ranges=scan_with({90: bad}),
        laser_min=0.2,
        laser_origin=(0.3, 0.0),
        sonar_ranges=np.array([bad, 10.0]),
        sonar_angles=np.array([math.pi, 0.0]),
        sonar_min=0.5,
    )
    np.testing.assert_allclose(p.obstacles(), [[0.5, 0.0], [-0.5, 0.0]], atol=1e-12)
    assert p.min_range_ahead(1, 0.35, 0.5) == 0.0  # at the bumper: the emergency stop holds


def test_min_range_ahead_is_the_nearest_echo_in_the_swept_corridor() -> None:
    # an echo 1 m ahead and 0.2 m left is in the corridor; 0.5 m ahead but 1 m right is not
    ahead = math.degrees(math.atan2(0.2, 1.0))
    p = Perception(
        **RANGES,
        laser_ranges=scan_with({90 + round(ahead): math.hypot(1.0, 0.2), 45: math.sqrt(2) * 0.5}),
        sonar_ranges=np.array([0.8]),
        sonar_angles=np.array([math.pi]),
    )
    assert p.min_range_ahead(1, half_width=0.32) == pytest.approx(1.0, abs=0.01)
    assert p.min_range_ahead(1, half_width=0.32, half_length=0.39) == pytest.approx(0.61, abs=0.01)
    assert p.min_range_ahead(-1, half_width=0.32) == pytest.approx(0.8)
    assert p.min_range_ahead(1, half_width=0.1) == math.inf


def test_shape_errors_name_the_field() -> None:
    with pytest.raises(ImaError) as err:
        Perception(**RANGES, laser_ranges=np.ones(90))
    assert err.value.key == "laser_angles"
    with pytest.raises(ImaError) as err:
        Perception(sonar_ranges=np.ones(17), sonar_angles=np.ones(16))
    assert err.value.key == "sonar_angles"


def test_from_messages_reads_each_sensor() -> None:
    values = np.zeros(15)
    values[DMU_COMPONENTS.index("yaw")] = 0.3
    scan = LaserScan(
        angle_min=-math.pi / 2,
        angle_increment=math.pi / 180,
        range_max=8.0,
        ranges=scan_with({90: 2.0}).astype(np.float32),
    )
    sonar = RangeArray(range_max=10.0, ranges=np.array([1.0]), angles=np.array([math.pi]))
    p = Perception.from_messages(scan, sonar, Dmu(values=values), None, Odometry(x=1.0, theta=0.2))
    assert p.yaw == pytest.approx(0.3) and p.heading == pytest.approx(0.3)
    assert p.odom == (1.0, 0.0, 0.2) and p.compass_deg is None
    np.testing.assert_allclose(p.obstacles(), [[2.0, 0.0], [-1.0, 0.0]], atol=1e-6)
