"""The robot's streams as CDR ROS 2 messages: exact round trips, and hostile payloads refused."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from agents.resource.simulator import laser_scan, sonar_ring
from ima.errors import ImaError
from ima.messages import (
    DMU_COMPONENTS,
    Compass,
    CompressedImage,
    Dmu,
    Image,
    LaserScan,
    Odometry,
    Pose2D,
    RangeArray,
    Twist,
)
from ima.recording.ros2_codec import (
    BadPayload,
    codec,
    decode_dmu_odometry,
    encode_dmu_odometry,
    key_of,
    typestore,
)
from ima.robot import load_robot

ROBOT = load_robot("scooter")


def test_keys_follow_the_bridge():
    assert key_of("/laser") == "laser"
    assert key_of("/robot1/cmd_vel") == "robot1/cmd_vel"
    assert key_of("/laser", "scooter") == "scooter/laser"


def test_laser_round_trip_is_exact_and_a_standard_laserscan():
    spec = ROBOT.sensors.laser
    ranges = np.linspace(0.5, 7.5, spec.beams).astype(np.float32)
    c = codec(ROBOT, "laser")
    payload = c.encode(laser_scan(spec, ranges), stamp=12.25)
    assert payload[:4] == b"\x00\x01\x00\x00"  # CDR little-endian encapsulation
    ros = typestore().deserialize_cdr(payload, "sensor_msgs/msg/LaserScan")
    assert (ros.header.stamp.sec, ros.header.stamp.nanosec) == (12, 250_000_000)
    assert ros.header.frame_id == "laser"
    back = c.decode(payload)
    assert isinstance(back, LaserScan)
    np.testing.assert_array_equal(back.ranges, ranges)
    assert back.angle_min == pytest.approx(-math.pi / 2) and back.range_max == 8.0


def test_sonar_ring_round_trip_through_a_point_cloud():
    spec = ROBOT.sensors.sonar
    ranges = np.arange(1, len(spec.transducers) + 1, dtype=np.float32) * 0.5
    c = codec(ROBOT, "sonar")
    payload = c.encode(sonar_ring(spec, ranges))
    back = c.decode(payload)
    assert isinstance(back, RangeArray)
    np.testing.assert_array_equal(back.ranges, ranges)
    np.testing.assert_allclose(back.angles, spec.angles, atol=1e-6)
    # the echo points alone (no 'range' channel) give the ranges back from the mounts
    ros = typestore().deserialize_cdr(payload, "sensor_msgs/msg/PointCloud")
    ros.channels = []
    bare = typestore().serialize_cdr(ros, "sensor_msgs/msg/PointCloud")
    np.testing.assert_allclose(c.decode(bare).ranges, ranges, atol=1e-5)


def test_odometry_and_pose_round_trip():
    c = codec(ROBOT, "odom")
    back = c.decode(c.encode(Odometry(x=1.5, y=-2.0, theta=2.5, v=0.3, omega=-0.2)))
    assert isinstance(back, Odometry)
    assert (back.x, back.y, back.v, back.omega) == (1.5, -2.0, 0.3, -0.2)
    assert back.theta == pytest.approx(2.5, abs=1e-12)
    p = codec(ROBOT, "pose")
    pose = p.decode(p.encode(Pose2D(x=3.0, y=4.0, theta=-1.0)))
    assert isinstance(pose, Pose2D) and pose.theta == pytest.approx(-1.0, abs=1e-12)


def test_dmu_travels_as_imu_plus_its_odometry():
    values = np.linspace(-0.7, 0.7, len(DMU_COMPONENTS))
    c = codec(ROBOT, "dmu")
    msg = Dmu(values=values)
    imu = c.decode(c.encode(msg))
    assert isinstance(imu, Dmu)
    for i, name in enumerate(DMU_COMPONENTS):
        if name in ("x", "y", "z", "vx", "vy", "vz"):
            assert math.isnan(imu.values[i])  # not in sensor_msgs/Imu
        else:
            assert imu.values[i] == pytest.approx(values[i], abs=1e-9), name
    extra = decode_dmu_odometry(encode_dmu_odometry(c, msg, 0.0))
    for name in ("x", "y", "z", "vx", "vy", "vz"):
        assert extra[name] == values[DMU_COMPONENTS.index(name)]


@pytest.mark.parametrize("ros_type", ["sensor_msgs/msg/MagneticField", "std_msgs/msg/Float64"])
@pytest.mark.parametrize("heading", [0.0, 45.0, 90.0, 181.5, 359.0])
def test_compass_headings_round_trip(ros_type, heading):
    c = codec(ROBOT, "compass", ros_type)
    back = c.decode(c.encode(Compass(heading_deg=heading)))
    assert isinstance(back, Compass)
    assert back.heading_deg == pytest.approx(heading, abs=1e-9)


def test_camera_raw_and_compressed():
    rng = np.random.default_rng(0)
    frame = rng.integers(0, 255, (120, 160, 3), dtype=np.uint8)
    c = codec(ROBOT, "camera")
    assert c.ros_type == "sensor_msgs/msg/Image"  # the description says rgb8
    back = c.decode(c.encode(Image(data=frame)))
    assert isinstance(back, Image)
    np.testing.assert_array_equal(back.data, frame)
    z = codec(ROBOT, "camera", "sensor_msgs/msg/CompressedImage")
    jpeg = CompressedImage(format="jpeg", data=np.frombuffer(b"\xff\xd8abc\xff\xd9", np.uint8))
    out = z.decode(z.encode(jpeg))
    assert isinstance(out, CompressedImage) and bytes(out.data) == bytes(jpeg.data)


def test_twist_round_trip():
    c = codec(ROBOT, "cmd")
    back = c.decode(c.encode(Twist(v=0.25, omega=-0.5)))
    assert isinstance(back, Twist) and (back.v, back.omega) == (0.25, -0.5)


def test_a_type_a_stream_cannot_travel_as_is_refused():
    with pytest.raises(ImaError, match="cannot travel"):
        codec(ROBOT, "laser", "geometry_msgs/msg/Twist")


def test_wrong_type_on_a_topic_is_refused():
    twist = codec(ROBOT, "cmd").encode(Twist(v=0.1))
    for stream in ("laser", "sonar", "odom", "dmu", "camera", "compass", "pose"):
        with pytest.raises(BadPayload):
            codec(ROBOT, stream).decode(twist)
    scan = codec(ROBOT, "laser").encode(laser_scan(ROBOT.sensors.laser, np.ones(181)))
    with pytest.raises(BadPayload):
        codec(ROBOT, "cmd").decode(scan)


def test_a_scan_of_another_width_and_a_frame_of_another_size_are_refused():
    spec = ROBOT.sensors.laser
    c = codec(ROBOT, "laser")
    narrow = LaserScan(angle_min=-1.0, angle_max=1.0, angle_increment=0.1, range_max=8.0,
                       ranges=np.ones(21, np.float32))  # fmt: skip
    with pytest.raises(BadPayload, match="181 beams"):
        c.decode(c.encode(narrow))
    cam = codec(ROBOT, "camera")
    with pytest.raises(BadPayload, match="160x120"):
        cam.decode(cam.encode(Image(data=np.zeros((10, 10, 3), np.uint8))))
    assert spec.beams == 181


def test_non_finite_values_are_refused():
    t = codec(ROBOT, "cmd")
    with pytest.raises(BadPayload, match="non-finite"):
        t.decode(t.encode(Twist(v=math.nan, omega=0.0)))
    o = codec(ROBOT, "odom")
    with pytest.raises(BadPayload, match="non-finite"):
        o.decode(o.encode(Odometry(x=math.inf)))


STREAMS = ["laser", "sonar", "odom", "dmu", "compass", "camera", "cmd", "pose"]


@settings(max_examples=60, deadline=None)
@given(stream=st.sampled_from(STREAMS), payload=st.binary(max_size=400))
def test_garbage_is_a_bad_payload_never_a_crash(stream, payload):
    c = codec(ROBOT, stream)
    try:
        msg = c.decode(payload)
    except BadPayload:
        return
    # the rare garbage that parses must still be a sound message of the stream
    assert type(msg).__name__ in {"LaserScan", "RangeArray", "Odometry", "Dmu", "Compass",
                                  "Image", "Twist", "Pose2D"}  # fmt: skip


@settings(max_examples=40, deadline=None)
@given(cut=st.integers(min_value=0, max_value=780), flip=st.integers(min_value=0, max_value=255))
def test_damaged_scans_are_bad_payloads_or_sound_scans(cut, flip):
    c = codec(ROBOT, "laser")
    good = bytearray(c.encode(laser_scan(ROBOT.sensors.laser, np.full(181, 2.0))))
    damaged = bytes(good[:cut]) + bytes([flip]) + bytes(good[cut + 1 :])
    try:
        msg = c.decode(damaged)
    except BadPayload:
        return
    assert isinstance(msg, LaserScan) and len(msg.ranges) == 181
