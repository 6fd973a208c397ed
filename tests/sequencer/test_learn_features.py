"""Candidate features: known counts, any T, the registry, and long batches."""

from __future__ import annotations

import numpy as np
import pytest

from ima.errors import ImaError
from ima.robot import load_robot
from sequencer.features.candidates import (
    SensorLayout,
    candidates,
    compute_features,
    longest_run,
)


def test_longest_run():
    b = np.array([[0, 1, 1, 0, 1, 1, 1, 0], [0] * 8, [1] * 8], dtype=bool)
    assert longest_run(b).tolist() == [3, 0, 8]


def test_laser_segment_threshold_is_a_parameter():
    ranges = np.full((2, 181), 2.0)
    ranges[0, 10:40] = 5.0
    ranges[1, 100:181] = np.inf
    tab = compute_features(
        {"cmd": np.zeros((2, 2)), "laser": ranges}, names=["laser.longest_segment"]
    )
    assert tab["laser.longest_segment"].tolist() == [30.0, 81.0]


def test_camera_counts_on_a_known_image():
    img = np.full((1, 10, 20, 3), 90, np.uint8)  # grey: no hue, not saturated, not bright
    img[0, :, 0:5] = (200, 10, 10)  # red: hue band 0, saturated
    img[0, :, 10:12] = (10, 10, 200)  # blue: hue 240 deg -> band 6
    img[0, 0:2, 15:20] = 255  # white: bright, no hue
    tab = compute_features({}, img)
    assert tab["hue.0"][0] == 50 and tab["hue.6"][0] == 20
    assert sum(tab[f"hue.{k}"][0] for k in range(10)) == 70
    assert tab["saturation"][0] == 70
    assert tab["brightness"][0] == 10 + 70  # white, and red / blue at value 200 >= 192
    assert tab["edges.vertical"][0] > 0


def test_every_sensor_component_is_a_candidate_and_cmd_is_not():
    names = set(candidates(SensorLayout.of(load_robot("scooter"))))
    assert "sonar.17" not in names
    assert {"sonar.0", "sonar.16", "odom.theta", "dmu.yaw", "dmu.yaw_rate", "compass"} <= names
    assert {f"hue.{k}" for k in range(10)} <= names
    assert not any(n.startswith("cmd") for n in names)
    assert candidates()["compass"].circular == 360.0


def test_one_sample_at_run_time():
    sig = {
        "sonar": np.arange(17.0)[None],
        "compass": np.array([12.0]),
        "dmu": np.arange(15.0)[None],
        "odom": np.array([[1.0, 2.0, 0.5]]),
        "laser": np.full((1, 181), 9.0),
    }
    tab = compute_features(sig, np.zeros((1, 8, 8, 3), np.uint8))
    assert all(v.shape == (1,) for v in tab.values.values())
    assert tab["dmu.yaw"][0] == 11.0 and tab["sonar.3"][0] == 3.0
    assert tab["laser.longest_segment"][0] == 181


def test_requested_feature_without_its_signal():
    with pytest.raises(ImaError, match="needs laser"):
        compute_features({"sonar": np.zeros((3, 17))}, names=["laser.longest_segment"])
    with pytest.raises(ImaError, match="unknown candidate"):
        compute_features({}, names=["os.system"])


@pytest.mark.slow
def test_camera_features_of_a_long_batch_equal_those_frame_by_frame():
    """Long batches are processed in chunks; chunking must not change a single count."""
    rng = np.random.default_rng(0)
    frames = rng.integers(0, 256, (1500, 120, 160, 3), dtype=np.uint8)
    tab = compute_features({}, frames)
    assert len(tab["hue.0"]) == 1500
    for k in (0, 777, 1499):
        one = compute_features({}, frames[k : k + 1])
        for name in ("hue.0", "hue.9", "saturation", "brightness", "edges.vertical"):
            assert tab[name][k] == one[name][0]
    hues = np.stack([tab[f"hue.{i}"] for i in range(10)])
    assert np.all(hues.sum(axis=0) <= 120 * 160)


def test_features_come_from_the_robots_sensors():
    tb3 = SensorLayout.of(load_robot("turtlebot3"))
    names = candidates(tb3)
    assert not [n for n in names if n.startswith("sonar") or n == "compass"]
    assert [n for n in names if n.startswith("dmu.")] == [
        "dmu.ax", "dmu.ay", "dmu.az", "dmu.roll", "dmu.pitch", "dmu.yaw",
        "dmu.roll_rate", "dmu.pitch_rate", "dmu.yaw_rate",
    ]  # fmt: skip
    assert {"laser.front", "laser.left", "laser.right", "hue.0", "odom.theta"} <= set(names)
    ring = SensorLayout(sonar=24)
    assert [n for n in candidates(ring) if n.startswith("sonar.")][-1] == "sonar.23"
    assert "laser.front" not in candidates(SensorLayout())


def test_laser_sectors_are_by_bearing_on_a_full_turn_scan():
    """360 beams from 0 to 359 degrees: ahead is beams 355..359 and 0..5, left 85..95."""
    tb3 = SensorLayout.of(load_robot("turtlebot3"))
    ranges = np.full((1, 360), 3.0)
    ranges[0, list(range(355, 360)) + list(range(6))] = 1.0  # a wall ahead
    ranges[0, 85:96] = 2.0
    ranges[0, 265:276] = 0.5
    tab = compute_features({"laser": ranges}, layout=tb3)
    assert tab["laser.front"][0] == 1.0 and tab["laser.left"][0] == 2.0
    assert tab["laser.right"][0] == 0.5
    # a run of far beams across the first beam wraps round: 350..359 and 0..9
    ranges = np.full((1, 360), 1.0)
    ranges[0, list(range(350, 360)) + list(range(10))] = 3.4
    tab = compute_features({"laser": ranges}, names=["laser.longest_segment"], layout=tb3)
    assert tab["laser.longest_segment"][0] == 20
    with pytest.raises(ImaError, match="181 beams and the robot's description 360"):
        compute_features({"laser": np.ones((1, 181))}, names=["laser.front"], layout=tb3)


def test_scooter_sectors_are_those_of_the_beam_indices():
    """Scooter's 181 beams one degree apart: the sectors by angle are beams 85..95, 175..180
    and 0..5, as they were by index."""
    scooter = SensorLayout.of(load_robot("scooter"))
    rng = np.random.default_rng(1)
    ranges = rng.uniform(0.5, 9.0, (50, 181))
    tab = compute_features({"laser": ranges}, layout=scooter)
    np.testing.assert_array_equal(tab["laser.front"], np.median(np.minimum(ranges[:, 85:96], 8), 1))
    np.testing.assert_array_equal(tab["laser.left"], np.median(np.minimum(ranges[:, 175:], 8), 1))
    np.testing.assert_array_equal(tab["laser.right"], np.median(np.minimum(ranges[:, :6], 8), 1))
