"""One ROS 2 mapping: one table of types per stream, the description's ``ros_type`` the one
choice, followed by the live link, the rosbag2 export and the import alike. Bags are written
and read with ``rosbags``' own writer and reader."""

from __future__ import annotations

import dataclasses
import math
import typing

import numpy as np
import pytest
from rosbags.rosbag2 import Reader

from ima.config import to_plain
from ima.errors import ImaError
from ima.messages import Compass, Header, RangeArray, Twist
from ima.recording import RecordingWriter, read_recording
from ima.recording.importer import import_recording
from ima.recording.ros2_codec import carried, codec, default_type, typestore
from ima.recording.ros_messages import READERS
from ima.recording.rosbag2 import export_rosbag2
from ima.robot import ROS_TYPES, Robot, Sensors, load_robot
from tests.recording.test_import import T0, TS, T, header, vec, write_bag

SCOOTER = load_robot("scooter")


def _with(robot: Robot, **sensors: object) -> Robot:
    changed = {k: dataclasses.replace(getattr(robot.sensors, k), **v) for k, v in sensors.items()}  # type: ignore[arg-type]
    return dataclasses.replace(robot, sensors=dataclasses.replace(robot.sensors, **changed))


def test_every_layer_carries_only_the_tables_types():
    for stream, types in ROS_TYPES.items():
        assert set(carried(stream)) <= set(types), stream  # the live link
        if stream != "pose":
            assert set(types) <= set(READERS[stream]), stream  # the import reads them all
    hints = typing.get_type_hints(Sensors)
    for stream in ("laser", "sonar", "odom", "dmu", "compass"):
        sensor = typing.get_args(hints[stream])[0]
        declared = typing.get_args(typing.get_type_hints(sensor)["ros_type"])
        assert set(declared) == set(ROS_TYPES[stream]), stream  # the description's choices
    base = typing.get_type_hints(type(SCOOTER.base))["cmd_type"]
    assert set(typing.get_args(base)) == set(ROS_TYPES["cmd"])


def test_the_live_link_follows_the_description_and_refuses_what_it_does_not_carry():
    assert default_type(SCOOTER, "sonar") == "sensor_msgs/msg/PointCloud"  # robots/scooter.yaml
    ringed = _with(SCOOTER, sonar={"ros_type": "sensor_msgs/msg/Range"})
    with pytest.raises(ImaError, match="live link does not carry sonar as sensor_msgs/msg/Range"):
        codec(ringed, "sonar")
    try:
        codec(ringed, "sonar")
    except ImaError as exc:
        assert exc.key == "sensors.sonar.ros_type" and "PointCloud" in (exc.hint or "")
    degrees = _with(SCOOTER, compass={"ros_type": "std_msgs/msg/Float64"})
    c = codec(degrees, "compass")
    ros = TS.deserialize_cdr(c.encode(Compass(heading_deg=271.5)), "std_msgs/msg/Float64")
    assert ros.data == 271.5


def test_a_stamped_command_travels_stamped_on_the_live_link():
    stamped = dataclasses.replace(
        SCOOTER, base=dataclasses.replace(SCOOTER.base, cmd_type="geometry_msgs/msg/TwistStamped")
    )
    c = codec(stamped, "cmd")
    payload = c.encode(Twist(v=0.25, omega=-0.5), stamp=3.5)
    ros = typestore().deserialize_cdr(payload, "geometry_msgs/msg/TwistStamped")
    assert (ros.twist.linear.x, ros.twist.angular.z) == (0.25, -0.5)
    assert (ros.header.stamp.sec, ros.header.stamp.nanosec) == (3, 500_000_000)
    assert ros.header.frame_id == SCOOTER.base.frame_id
    back = c.decode(payload)
    assert isinstance(back, Twist) and (back.v, back.omega) == (0.25, -0.5)


def test_a_rosaria_point_cloud_sonar_and_a_bare_heading_import(tmp_path):
    """ROSARIA's /sonar: one PointCloud per sweep, its echo points only (no channel); a compass
    that publishes its heading as a bare Float64 (no header: the log time stamps it)."""
    robot = _with(SCOOTER, compass={"ros_type": "std_msgs/msg/Float64"})
    sonar = robot.sensors.sonar
    assert sonar is not None
    n = 30  # 3 s at 10 Hz
    msgs = []
    for k in range(n):
        t = T0 + 0.1 * k
        ranges = 1.0 + np.arange(17) * 0.25 + 0.01 * k
        points = [
            T["geometry_msgs/msg/Point32"](
                x=float(ox + r * math.cos(a)), y=float(oy + r * math.sin(a)), z=0.0
            )
            for (ox, oy), a, r in zip(sonar.origins, sonar.angles, ranges, strict=True)
        ]
        cloud = T["sensor_msgs/msg/PointCloud"](
            header=header(t, "base_link"), points=points, channels=[]
        )
        msgs.append(("/sonar", "sensor_msgs/msg/PointCloud", t, cloud))
        twist = T["geometry_msgs/msg/Twist"](linear=vec(0.3), angular=vec())
        msgs.append(("/cmd", "geometry_msgs/msg/Twist", t, twist))
        msgs.append(
            ("/compass", "std_msgs/msg/Float64", t, T["std_msgs/msg/Float64"](data=359.0 + k))
        )
    bag = write_bag(tmp_path / "bag", msgs)
    drop = {s: "none" for s in ("laser", "odom", "dmu", "camera")}
    result = import_recording(bag, robot, tmp_path / "trial_000.mcap", overrides=drop)
    assert not result.warnings
    rec = read_recording(tmp_path / "trial_000.mcap")
    sweeps = rec.messages["/sonar"]
    assert len(sweeps) == n and all(isinstance(s, RangeArray) for s in sweeps)
    np.testing.assert_allclose(sweeps[7].ranges, 1.0 + np.arange(17) * 0.25 + 0.07, atol=1e-5)
    assert sweeps[7].header.stamp == pytest.approx(T0 + 0.7)
    assert sweeps[7].field_of_view == pytest.approx(math.radians(sonar.cone_deg))
    headings = [m.heading_deg for m in rec.messages["/compass"]]
    np.testing.assert_allclose(headings, (359.0 + np.arange(n)) % 360.0, atol=1e-9)
    assert rec.messages["/compass"][3].header.stamp == pytest.approx(T0 + 0.3)


def test_the_export_writes_the_descriptions_types(tmp_path):
    robot = _with(SCOOTER, compass={"ros_type": "std_msgs/msg/Float64"})
    sonar = robot.sensors.sonar
    assert sonar is not None
    trial = tmp_path / "trial_000.mcap"
    meta = {"robot": "scooter", "robot_description": to_plain(robot), "trial": 0}
    ranges = (1.0 + 0.5 * np.arange(17)).astype(np.float32)
    with RecordingWriter(trial, meta, epoch=1_700_000_000.0) as w:
        for k in range(3):
            h = Header(stamp=0.5 * k, seq=k, frame_id="sonar")
            w.write("/sonar", RangeArray(header=h, range_min=0.5, range_max=10.0,
                                        field_of_view=0.4, ranges=ranges,
                                        angles=np.asarray(sonar.angles, np.float32)))  # fmt: skip
            w.write("/compass", Compass(header=Header(stamp=0.5 * k, seq=k), heading_deg=12.0 + k))
            w.write("/cmd", Twist(header=Header(stamp=0.5 * k, seq=k), v=0.3))
    bag = export_rosbag2(trial, tmp_path / "bag", storage="sqlite3")
    got: dict[str, list] = {}
    with Reader(bag) as r:
        types = {c.topic: c.msgtype for c in r.connections}
        for c, _, raw in r.messages():
            got.setdefault(c.topic, []).append(TS.deserialize_cdr(raw, c.msgtype))
    assert types["/sonar"] == "sensor_msgs/msg/PointCloud" and len(got["/sonar"]) == 3
    cloud = got["/sonar"][1]
    assert len(cloud.points) == 17 and cloud.channels[0].name == "range"
    np.testing.assert_allclose(cloud.channels[0].values, ranges)
    assert (cloud.header.stamp.sec, cloud.header.stamp.nanosec) == (1_700_000_000, 500_000_000)
    assert types["/compass"] == "std_msgs/msg/Float64"
    assert [m.data for m in got["/compass"]] == [12.0, 13.0, 14.0]
    back = import_recording(
        bag,
        robot,
        tmp_path / "again.mcap",
        overrides={s: "none" for s in ("laser", "odom", "dmu", "camera")},
    )
    assert not [w for w in back.warnings if "sonar" in w or "compass" in w]
    again = read_recording(tmp_path / "again.mcap").messages["/sonar"]
    np.testing.assert_allclose(again[2].ranges, ranges, atol=1e-6)


def test_the_live_imu_is_the_one_the_import_reads():
    from ima.messages import DMU_COMPONENTS, Dmu
    from ima.recording.ros_messages import to_ima

    values = np.linspace(-0.6, 0.6, len(DMU_COMPONENTS))
    payload = codec(SCOOTER, "dmu").encode(Dmu(values=values), stamp=2.0)
    ros = TS.deserialize_cdr(payload, "sensor_msgs/msg/Imu")
    az = values[DMU_COMPONENTS.index("az")]
    assert ros.linear_acceleration.z == pytest.approx(az + 9.80665)  # REP 145, as exported
    read = to_ima("dmu", "sensor_msgs/msg/Imu", ros, 0.0)
    assert isinstance(read, Dmu)
    for name in ("roll", "pitch", "yaw", "roll_rate", "yaw_rate", "ax", "ay", "az"):
        i = DMU_COMPONENTS.index(name)
        assert read.values[i] == pytest.approx(values[i], abs=1e-9), name
