"""ROS 2 and Foxglove recordings written by independent libraries (the rosbags writer, mcap with
mcap-ros2-support, the Foxglove SDK) imported as ima trials: known values back, bad input named."""

from __future__ import annotations

import json
import math
import warnings
from pathlib import Path

import cv2
import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from ima.errors import ImaError
from ima.recording import read_recording
from ima.recording.importer import import_recording
from ima.robot import load_robot
from sequencer.learn.dataset import load_trial

TS = get_typestore(Stores.ROS2_HUMBLE)
T = TS.types
TB3 = load_robot("turtlebot3")
T0 = 1_765_000_000.0  # s: a wall-clock epoch
N = 30  # 3 s at 10 Hz


def header(t: float, frame: str = "") -> object:
    ns = round(t * 1e9)
    stamp = T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
    return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)


def vec(x=0.0, y=0.0, z=0.0):
    return T["geometry_msgs/msg/Vector3"](x=x, y=y, z=z)


def quat(yaw: float):
    return T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))


def jpeg(k: int) -> np.ndarray:
    img = np.zeros((240, 320, 3), np.uint8)
    img[:, : 10 * (k + 1)] = (0, 0, 255)
    return np.frombuffer(cv2.imencode(".jpg", img)[1].tobytes(), np.uint8)


def ros_messages(beams: int = 360, stamped_cmd: bool = True):
    """(topic, type, t, message) of a TurtleBot 3 driving 3 s: v = 0.1 k, omega = -0.05 k."""
    out = []
    for k in range(N):
        t = T0 + 0.1 * k
        twist = T["geometry_msgs/msg/Twist"](linear=vec(0.01 * k), angular=vec(z=-0.05 * k))
        out.append(("/cmd_vel", "geometry_msgs/msg/Twist", t, twist))
        scan = T["sensor_msgs/msg/LaserScan"](
            header=header(t, "base_scan"),
            angle_min=0.0,
            angle_max=math.radians(359),
            angle_increment=math.radians(1),
            time_increment=0.0,
            scan_time=0.2,
            range_min=0.12,
            range_max=3.5,
            ranges=np.full(beams, 1.0 + 0.01 * k, np.float32),
            intensities=np.zeros(0, np.float32),
        )
        out.append(("/scan", "sensor_msgs/msg/LaserScan", t, scan))
        cov = np.zeros(36)
        odom = T["nav_msgs/msg/Odometry"](
            header=header(t, "odom"),
            child_frame_id="base_footprint",
            pose=T["geometry_msgs/msg/PoseWithCovariance"](
                pose=T["geometry_msgs/msg/Pose"](
                    position=T["geometry_msgs/msg/Point"](x=0.01 * k, y=0.0, z=0.0),
                    orientation=quat(0.1 * k),
                ),
                covariance=cov,
            ),
            twist=T["geometry_msgs/msg/TwistWithCovariance"](
                twist=T["geometry_msgs/msg/Twist"](linear=vec(0.1), angular=vec(z=0.2)),
                covariance=cov,
            ),
        )
        out.append(("/odom", "nav_msgs/msg/Odometry", t, odom))
        imu = T["sensor_msgs/msg/Imu"](
            header=header(t, "imu_link"),
            orientation=quat(0.3 * k),  # wraps past pi at k = 11: read back continuous
            orientation_covariance=np.zeros(9),
            angular_velocity=vec(z=3.0),
            angular_velocity_covariance=np.zeros(9),
            linear_acceleration=vec(0.5, 0.0, 9.8),
            linear_acceleration_covariance=np.zeros(9),
        )
        out.append(("/imu", "sensor_msgs/msg/Imu", t, imu))
        image = T["sensor_msgs/msg/CompressedImage"](
            header=header(t, "camera_link"), format="jpeg", data=jpeg(k)
        )
        out.append(("/camera/image_raw/compressed", "sensor_msgs/msg/CompressedImage", t, image))
    return out


def write_bag(path: Path, messages, storage=StoragePlugin.SQLITE3) -> Path:
    with Writer(path, version=9, storage_plugin=storage) as w:
        conns = {}
        for topic, msgtype, t, msg in messages:
            if topic not in conns:
                conns[topic] = w.add_connection(topic, msgtype, typestore=TS)
            w.write(conns[topic], round(t * 1e9), TS.serialize_cdr(msg, msgtype))
    return path


def check_trial(out: Path) -> None:
    rec = read_recording(out)
    assert rec.complete and rec.trial
    assert rec.metadata["robot"] == "turtlebot3"
    cmd = rec.messages["/cmd_vel"]
    assert len(cmd) == N
    np.testing.assert_allclose([m.v for m in cmd], 0.01 * np.arange(N), atol=1e-12)
    np.testing.assert_allclose([m.omega for m in cmd], -0.05 * np.arange(N), atol=1e-12)
    np.testing.assert_allclose([m.header.stamp for m in cmd], T0 + 0.1 * np.arange(N), atol=1e-6)
    scans = rec.messages["/scan"]
    assert len(scans) == N and scans[5].ranges.shape == (360,)
    assert scans[5].ranges[0] == pytest.approx(1.05)
    odom = rec.messages["/odom"]
    assert odom[10].theta == pytest.approx(1.0) and odom[10].v == pytest.approx(0.1)
    yaw = np.array([m.values[11] for m in rec.messages["/imu"]])
    np.testing.assert_allclose(yaw, 0.3 * np.arange(N), atol=1e-9)  # unwrapped
    assert len(rec.messages["/camera/image_raw/compressed"]) == N
    trial = load_trial(out)
    assert trial.frames is not None and trial.frames.shape[1:] == (240, 320, 3)
    assert trial.metadata["sensor_layout"].imu == (
        "ax", "ay", "az", "roll", "pitch", "yaw", "roll_rate", "pitch_rate", "yaw_rate"
    )  # fmt: skip


@pytest.mark.parametrize("storage", [StoragePlugin.SQLITE3, StoragePlugin.MCAP])
def test_a_rosbag2_of_either_storage_imports_with_its_values(tmp_path, storage):
    bag = write_bag(tmp_path / "bag", ros_messages(), storage)
    result = import_recording(bag, TB3, tmp_path / "trial_000.mcap")
    assert result.kind == f"rosbag2 ({'sqlite3' if storage is StoragePlugin.SQLITE3 else 'mcap'})"
    assert result.messages == 5 * N and not result.warnings
    check_trial(tmp_path / "trial_000.mcap")


def test_an_mcap_written_with_mcap_ros2_support_imports(tmp_path):
    from mcap_ros2.writer import Writer as Ros2Writer

    path = tmp_path / "run.mcap"
    with path.open("wb") as f:
        w = Ros2Writer(f)
        schemas = {}
        for topic, msgtype, t, msg in ros_messages():
            if msgtype not in schemas:
                schemas[msgtype] = w.register_msgdef(
                    msgtype, TS.generate_msgdef(msgtype, ros_version=2)[0]
                )
            w.write_message(topic, schemas[msgtype], _plain(msg), round(t * 1e9), round(t * 1e9))
        w.finish()
    result = import_recording(path, TB3, tmp_path / "trial_000.mcap")
    assert result.kind == "MCAP" and result.messages == 5 * N
    check_trial(tmp_path / "trial_000.mcap")


def _plain(msg):
    """A rosbags message as the dict mcap-ros2-support serialises."""
    if hasattr(msg, "__dataclass_fields__"):
        return {k: _plain(getattr(msg, k)) for k in msg.__dataclass_fields__ if k != "__msgtype__"}
    if isinstance(msg, np.ndarray):
        return msg.tobytes() if msg.dtype == np.uint8 else msg.tolist()
    return msg


def test_a_foxglove_sdk_recording_imports_protobuf_and_json(tmp_path):
    import foxglove
    from foxglove.channels import LaserScanChannel, OdometryChannel, RawImageChannel
    from foxglove.messages import (
        LaserScan,
        Odometry,
        Pose,
        Quaternion,
        RawImage,
        Timestamp,
        Vector3,
    )

    path = tmp_path / "sdk.mcap"
    with foxglove.open_mcap(path):
        scan_ch = LaserScanChannel("/scan")
        odom_ch = OdometryChannel("/odom")
        cam_ch = RawImageChannel("/camera/image_raw/compressed")
        cmd_ch = foxglove.Channel("/cmd_vel", message_encoding="json", schema={
            "type": "object", "title": "geometry_msgs/msg/Twist"})  # fmt: skip
        for k in range(N):
            t = T0 + 0.1 * k
            ns = round(t * 1e9)
            ts = Timestamp(sec=ns // 10**9, nsec=ns % 10**9)
            scan_ch.log(
                LaserScan(timestamp=ts, frame_id="base_scan", start_angle=0.0,
                          end_angle=math.radians(359), ranges=[1.0 + 0.01 * k] * 360),
                log_time=ns,
            )  # fmt: skip
            q = Quaternion(x=0.0, y=0.0, z=math.sin(0.05 * k), w=math.cos(0.05 * k))
            odom_ch.log(
                Odometry(timestamp=ts, frame_id="odom", body_frame_id="base_footprint",
                         pose=Pose(position=Vector3(x=0.01 * k, y=0.0, z=0.0), orientation=q),
                         linear_velocity=Vector3(x=0.1, y=0.0, z=0.0),
                         angular_velocity=Vector3(x=0.0, y=0.0, z=0.2)),
                log_time=ns,
            )  # fmt: skip
            pixels = np.full((240, 320, 3), 8 * k, np.uint8)
            cam_ch.log(
                RawImage(timestamp=ts, frame_id="camera_link", width=320, height=240,
                         encoding="rgb8", step=960, data=pixels.tobytes()),
                log_time=ns,
            )  # fmt: skip
            msg = {"linear": {"x": 0.01 * k, "y": 0, "z": 0}, "angular": {"x": 0, "y": 0, "z": 0}}
            cmd_ch.log(json.dumps(msg).encode(), log_time=ns)
    result = import_recording(path, TB3, tmp_path / "trial_000.mcap", overrides={"dmu": "none"})
    assert result.messages == 4 * N
    rec = read_recording(tmp_path / "trial_000.mcap")
    assert rec.metadata["robot_description"]["sensors"]["dmu"] is None
    assert rec.messages["/odom"][10].theta == pytest.approx(1.0)
    np.testing.assert_allclose([m.header.stamp for m in rec.messages["/cmd_vel"]],
                               T0 + 0.1 * np.arange(N), atol=1e-6)  # fmt: skip
    trial = load_trial(tmp_path / "trial_000.mcap")
    assert (
        trial.frames is not None and abs(int(trial.frames[-1, 0, 0, 0]) - 8 * 26) < 6
    )  # the frame at 2.6 s


def test_bad_input_is_named_and_the_intact_data_used(tmp_path):
    msgs = ros_messages()
    # a bag with no command topic: an error naming the file, the topic and what to do
    bag = write_bag(tmp_path / "nocmd", [m for m in msgs if m[0] != "/cmd_vel"])
    with pytest.raises(ImaError) as err:
        import_recording(bag, TB3, tmp_path / "x.mcap")
    assert "'/cmd_vel'" in err.value.what and "--topic cmd=" in (err.value.hint or "")
    assert "nocmd" in str(err.value)
    # a described sensor the file lacks: an error naming both
    bag = write_bag(tmp_path / "noimu", [m for m in msgs if m[0] != "/imu"])
    with pytest.raises(ImaError, match="dmu sensor on '/imu'"):
        import_recording(bag, TB3, tmp_path / "x.mcap")
    # scans of another beam count, stamps out of order, a frame that does not decode
    bad = list(msgs)
    short = ros_messages(beams=180)
    bad[1] = short[1]  # the first scan has 180 beams
    bad[4 + 5 * 3][3].data = np.frombuffer(b"\xff\xd8 not a jpeg", np.uint8)
    a, b = bad[5 * 7 + 2][3], bad[5 * 8 + 2][3]  # two odometry stamps swapped: out of order
    a.header, b.header = b.header, a.header
    bag = write_bag(tmp_path / "bad", bad)
    result = import_recording(bag, TB3, tmp_path / "trial_000.mcap")
    said = " | ".join(result.warnings)
    assert "'/scan': 1 scan(s) of 180 beams" in said and "where the description has 360" in said
    assert "'/camera/image_raw/compressed': 1 frame(s) do not decode" in said
    assert "'/odom': 1 stamp(s) out of order" in said
    rec = read_recording(tmp_path / "trial_000.mcap")
    assert len(rec.messages["/scan"]) == N - 1 and len(rec.messages["/cmd_vel"]) == N
    stamps = [m.header.stamp for m in rec.messages["/odom"]]
    assert stamps == sorted(stamps)
    # a topic of a type its stream cannot be read from
    wrong = [m for m in msgs if m[0] != "/scan"] + [
        ("/scan", "sensor_msgs/msg/Imu", m[2], m[3]) for m in msgs if m[0] == "/imu"
    ]
    bag = write_bag(tmp_path / "wrong", wrong)
    with pytest.raises(ImaError, match=r"'/scan' is sensor_msgs/msg/Imu"):
        import_recording(bag, TB3, tmp_path / "x.mcap")


def test_every_skipped_channel_is_a_warning_and_topics_can_be_remapped(tmp_path):
    msgs = [("/teleop/cmd" if m[0] == "/cmd_vel" else m[0], *m[1:]) for m in ros_messages()]
    log = T["std_msgs/msg/String"](data="hello")
    msgs.append(("/chatter", "std_msgs/msg/String", T0, log))
    bag = write_bag(tmp_path / "bag", msgs)
    result = import_recording(bag, TB3, tmp_path / "t.mcap", overrides={"cmd": "/teleop/cmd"})
    assert result.warnings == [
        "channel '/chatter' skipped: no stream of robot 'turtlebot3' reads it "
        "(encoding 'cdr', schema 'std_msgs/msg/String')"
    ]
    assert len(read_recording(tmp_path / "t.mcap").messages["/cmd_vel"]) == N


def test_an_mcap_with_ima_schemas_but_no_ima_stamp_takes_the_log_time(tmp_path):
    from mcap.writer import Writer as McapWriter

    path = tmp_path / "trial_000.mcap"
    with path.open("wb") as f:
        w = McapWriter(f)
        w.start()
        w.add_metadata("ima.trial", {"robot": "scooter"})
        sid = w.register_schema("ima.Twist", "jsonschema", b"{}")
        cid = w.register_channel("/cmd", "json", sid)
        for k in range(5):
            w.add_message(cid, (7 + k) * 10**9, b'{"v": 0.5, "omega": 0.0}', (7 + k) * 10**9)
        sid = w.register_schema("other.Thing", "jsonschema", b"{}")
        cid = w.register_channel("/thing", "json", sid)
        w.add_message(cid, 7 * 10**9, b"{}", 7 * 10**9)
        w.add_metadata("ima.trial.end", {})
        w.finish()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rec = read_recording(path)
    assert [m.header.stamp for m in rec.messages["/cmd"]] == [7.0, 8.0, 9.0, 10.0, 11.0]
    assert any("'/thing' skipped: encoding 'json', schema 'other.Thing'" in str(w.message)
               for w in caught)  # fmt: skip


def test_a_third_party_mcap_is_not_an_ima_trial_rather_than_incomplete(tmp_path):
    import foxglove
    from foxglove.channels import LaserScanChannel
    from foxglove.messages import LaserScan

    path = tmp_path / "sdk.mcap"
    with foxglove.open_mcap(path):
        LaserScanChannel("/scan").log(LaserScan(start_angle=0.0, end_angle=1.0, ranges=[1.0, 2.0]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rec = read_recording(path)
    assert not rec.trial and rec.status == "not an ima trial" and rec.damage is None
    from commands.inspect import summarize

    s = summarize(path)
    assert s.status == "not an ima trial" and "ima import" in (s.note or "")


def test_a_scooter_bag_of_range_sonars_and_a_magnetometer_imports(tmp_path):
    """17 transducers as one Range each per sweep (frames sonar_0 .. sonar_16), the compass as
    the magnetic field whose heading it reads, the command stamped (TwistStamped)."""
    scooter = load_robot("scooter")
    sonar = scooter.sensors.sonar
    msgs = []
    for k in range(N):
        t = T0 + 0.1 * k
        twist = T["geometry_msgs/msg/TwistStamped"](
            header=header(t, "base_link"),
            twist=T["geometry_msgs/msg/Twist"](linear=vec(0.3), angular=vec(z=0.1 * k)),
        )
        msgs.append(("/cmd", "geometry_msgs/msg/TwistStamped", t, twist))
        for i in range(17):
            r = T["sensor_msgs/msg/Range"](
                header=header(t + 1e-3 * i, sonar.frame_of(i)), radiation_type=0,
                field_of_view=0.4, min_range=0.5, max_range=10.0, range=1.0 + i + 0.01 * k,
            )  # fmt: skip
            msgs.append(("/sonar", "sensor_msgs/msg/Range", t + 1e-3 * i, r))
        h = math.radians(350.0 + 2.0 * k)  # passes north at k = 5
        field = T["sensor_msgs/msg/MagneticField"](
            header=header(t, "compass"),
            magnetic_field=vec(5e-5 * math.cos(h), 5e-5 * math.sin(h), -3e-5),
            magnetic_field_covariance=np.zeros(9),
        )
        msgs.append(("/compass", "sensor_msgs/msg/MagneticField", t, field))
    bag = write_bag(tmp_path / "bag", msgs)
    drop = {n: "none" for n in ("laser", "odom", "dmu", "camera")}
    result = import_recording(bag, scooter, tmp_path / "trial_000.mcap", overrides=drop)
    assert not result.warnings
    rec = read_recording(tmp_path / "trial_000.mcap")
    sweeps = rec.messages["/sonar"]
    assert len(sweeps) == N and sweeps[0].ranges.shape == (17,)
    np.testing.assert_allclose(sweeps[4].ranges, 1.0 + np.arange(17) + 0.04, rtol=1e-6)
    assert sweeps[4].header.stamp == pytest.approx(T0 + 0.4)
    headings = [m.heading_deg for m in rec.messages["/compass"]]
    np.testing.assert_allclose(headings, (350.0 + 2.0 * np.arange(N)) % 360.0, atol=1e-9)
    assert rec.messages["/cmd"][7].omega == pytest.approx(0.7)
    layout = load_trial(tmp_path / "trial_000.mcap", frames=False).metadata["sensor_layout"]
    assert layout.sonar == 17 and layout.compass and layout.laser_bearings is None
