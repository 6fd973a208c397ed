"""Robot descriptions: the two built-ins as the makers specify them, and bad files refused."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from ima.errors import ImaError
from ima.recording.transforms import TransformTree, static_transforms
from ima.robot import builtin_robots, load_robot


def test_the_turtlebot3_burger_as_robotis_specifies_it():
    r = load_robot("turtlebot3")
    assert r.base.max_v == 0.22 and r.base.max_omega == 2.84
    assert (r.base.footprint.length, r.base.footprint.width) == (0.14, 0.18)
    laser = r.sensors.laser
    assert laser.beams == 360 and laser.full_circle and laser.range_max == 3.5
    assert math.degrees(laser.increment) == pytest.approx(1.0)
    assert r.sensors.sonar is None and r.sensors.compass is None
    assert (r.sensors.camera.width, r.sensors.camera.height) == (320, 240)
    assert r.ros_types["camera"] == "sensor_msgs/msg/CompressedImage"
    assert r.ros_types["cmd"] == "geometry_msgs/msg/Twist"
    assert {"scooter", "turtlebot3"} <= set(builtin_robots())
    assert not load_robot("scooter").sensors.laser.full_circle


def test_the_transform_tree_from_the_description():
    r = load_robot("turtlebot3")
    static = {t["child"]: t for t in static_transforms(r)}
    assert static["base_scan"]["parent"] == "base_footprint"
    assert static["base_scan"]["x"] == pytest.approx(-0.032)
    assert set(static) == {"base_scan", "imu_link", "camera_link"}
    tree = TransformTree(r)
    assert tree.on_truth(1.0, 2.0, 0.0) == []  # the odometry frame is placed once it spoke
    (odom,) = tree.on_odometry(1.0, 0.0, math.pi / 2)
    assert (odom["parent"], odom["child"]) == ("odom", "base_footprint")
    (world,) = tree.on_truth(3.0, 5.0, math.pi)  # base at (3, 5, pi) = world_T_odom (+) odom
    # world_T_odom composed with the odometry pose gives the true pose back
    c, s = math.cos(world["yaw"]), math.sin(world["yaw"])
    assert world["x"] + c * 1.0 == pytest.approx(3.0)
    assert world["y"] + s * 1.0 == pytest.approx(5.0)
    assert math.remainder(world["yaw"] + math.pi / 2 - math.pi, math.tau) == pytest.approx(0.0)
    sonar = {t["child"] for t in static_transforms(load_robot("scooter"))}
    assert {"sonar_0", "sonar_16", "laser", "camera", "dmu", "compass"} <= sonar


@pytest.mark.parametrize(
    ("edit", "key"),
    [
        ("angle_max_deg: 359", "angle_max_deg"),
        ("ros_type: sensor_msgs/msg/Image", "ros_type"),
    ],
)
def test_a_bad_description_names_the_key(tmp_path, edit, key):
    text = Path(load_robot("turtlebot3").file).read_text()
    if key == "angle_max_deg":
        text = text.replace("angle_min_deg: 0", "angle_min_deg: -1")  # 360 degrees of beams
    else:
        text = text.replace("ros_type: sensor_msgs/msg/CompressedImage", edit)
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ImaError) as err:
        load_robot(path)
    assert key in str(err.value)
