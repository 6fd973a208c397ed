"""An ima trial as a rosbag2, for ROS 2 tools: ``ros2 bag play``, RViz, Foxglove, ``ima import``.

Each stream goes out under its topic as the ROS 2 message type the robot's description gives
it (the command as ``Twist`` or ``TwistStamped``, the scan as ``LaserScan``, the sonar ring as
one ``Range`` per transducer in its own frame or one ``PointCloud`` per sweep, odometry as
``nav_msgs/Odometry``, the IMU as ``Imu``, the compass as the ``MagneticField`` whose heading
it read or the bare degrees, the camera as ``Image`` or ``CompressedImage``; the scan, the IMU,
the compass and a cloud as the live link carries them, :mod:`ima.recording.ros2_codec`), the
ground truth as a ``PoseStamped`` on ``/pose``, and the transform tree on ``/tf`` and
``/tf_static``, the ROS conventions kept: a beam that saw nothing is +inf (REP 117), the IMU's
linear acceleration includes gravity and a group it lacks is marked unknown (REP 145; ima's DMU
has gravity removed, and the import takes it off again),
``/tf_static`` is offered transient-local so that ``ros2 bag play`` latches it, and odometry
names its child frame. Stamps and log times are the trial's wall-clock times (its
``log_epoch`` plus each simulated stamp). The trial's metadata travels in the bag's
``custom_data`` (``ima.trial``), so importing the bag gives the trial back with its world,
route and start. Written with the ``rosbags`` writer, sqlite3 or MCAP storage.
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from ima.config import to_plain, validate
from ima.errors import ImaError
from ima.messages import (
    Compass,
    CompressedImage,
    Dmu,
    Image,
    LaserScan,
    Message,
    Odometry,
    Pose2D,
    RangeArray,
    Twist,
)
from ima.recording.images import decode_image
from ima.recording.reader import read_recording
from ima.recording.ros2_codec import StreamCodec, codec, default_type
from ima.recording.schemas import FrameTransforms
from ima.recording.transforms import TF_STATIC_TOPIC, TF_TOPIC
from ima.recording.writer import TRIAL_RECORD
from ima.robot import Robot, load_robot

STORAGES = ("mcap", "sqlite3")
#: the stream whose mapping writes each kind of message
_STREAM_OF: dict[type, str] = {
    LaserScan: "laser",
    RangeArray: "sonar",
    Odometry: "odom",
    Dmu: "dmu",
    Compass: "compass",
    Image: "camera",
    CompressedImage: "camera",
    Pose2D: "pose",
}


def export_rosbag2(
    trial: str | Path, out: str | Path, storage: str = "mcap", robot: Robot | None = None
) -> Path:
    """Write the ima trial ``trial`` as the rosbag2 folder ``out`` (replaced if there)."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    if storage not in STORAGES:
        raise ImaError(f"unknown rosbag2 storage '{storage}'", hint=f"one of {STORAGES}")
    rec = read_recording(trial)
    if not rec.trial:
        raise ImaError("not an ima trial: nothing to export", file=trial)
    meta = rec.metadata
    if robot is None:
        described = meta.get("robot_description")
        if isinstance(described, dict):
            robot = validate(Robot, described, file=trial)
        else:
            robot = load_robot(str(meta.get("robot") or "scooter"))
    epoch = float(meta.get("log_epoch", 0.0) or 0.0)
    ts = get_typestore(Stores.ROS2_HUMBLE)
    make = _Maker(ts, robot, epoch)
    out = Path(out)
    if out.exists():
        shutil.rmtree(out)
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    streams = {t: n for n, t in {**robot.topics, "pose": "/pose"}.items()}
    entries: list[tuple[int, str, str, Any]] = []
    for topic, msgs in rec.messages.items():
        name = streams.get(topic)
        for m in msgs:
            for ros_topic, msgtype, obj in make.convert(name, topic, m):
                entries.append((make.ns(m.header.stamp), ros_topic, msgtype, obj))
    entries.sort(key=lambda e: e[0])
    writer = Writer(out, version=9, storage_plugin=plugin)
    custom = {**meta, "robot_description": to_plain(robot)}
    writer.set_custom_data(TRIAL_RECORD, json.dumps(custom, separators=(",", ":")))
    with writer:
        conns: dict[str, Any] = {}
        for ns, topic, msgtype, obj in entries:
            conn = conns.get(topic)
            if conn is None:
                qos = [_latched()] if topic == TF_STATIC_TOPIC else []
                conn = conns[topic] = writer.add_connection(
                    topic, msgtype, typestore=ts, offered_qos_profiles=qos
                )
            writer.write(conn, ns, ts.serialize_cdr(obj, msgtype))
    return out


def _latched() -> Any:
    """The QoS ``/tf_static`` is published with: reliable, transient local, keep last 1."""
    from rosbags.interfaces import (
        Qos,
        QosDurability,
        QosHistory,
        QosLiveliness,
        QosReliability,
        QosTime,
    )

    never = QosTime(sec=0, nsec=0)
    return Qos(
        history=QosHistory.KEEP_LAST,
        depth=1,
        reliability=QosReliability.RELIABLE,
        durability=QosDurability.TRANSIENT_LOCAL,
        deadline=never,
        lifespan=never,
        liveliness=QosLiveliness.AUTOMATIC,
        liveliness_lease_duration=never,
        avoid_ros_namespace_conventions=False,
    )


class _Maker:
    """ima messages to ``rosbags`` message objects of the description's types."""

    def __init__(self, ts: Any, robot: Robot, epoch: float) -> None:
        self.t = ts.types
        self.robot = robot
        self.epoch = epoch
        self.codecs: dict[str, StreamCodec] = {}

    def ns(self, stamp: float) -> int:
        return round((self.epoch + stamp) * 1e9)

    def chosen(self, stream: str) -> str:
        """The ROS type the description gives a stream (the one mapping's choice)."""
        return default_type(self.robot, stream)

    def mapped(self, stream: str, topic: str, m: Message) -> list[tuple[str, str, Any]]:
        """``m`` as the live link carries it (:mod:`ima.recording.ros2_codec`), on the trial's
        wall clock."""
        if stream not in self.codecs:
            self.codecs[stream] = codec(self.robot, stream)
        c = self.codecs[stream]
        return [(topic, c.ros_type, c.to_ros(m, self.epoch + m.header.stamp))]

    def header(self, stamp: float, frame: str) -> Any:
        ns = self.ns(stamp)
        time = self.t["builtin_interfaces/msg/Time"](sec=ns // 1_000_000_000,
                                                      nanosec=ns % 1_000_000_000)  # fmt: skip
        return self.t["std_msgs/msg/Header"](stamp=time, frame_id=frame)

    def vec(self, x: float = 0.0, y: float = 0.0, z: float = 0.0) -> Any:
        return self.t["geometry_msgs/msg/Vector3"](x=float(x), y=float(y), z=float(z))

    def quat(self, roll: float = 0.0, pitch: float = 0.0, yaw: float = 0.0) -> Any:
        cr, sr = math.cos(roll / 2), math.sin(roll / 2)
        cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
        cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
        return self.t["geometry_msgs/msg/Quaternion"](
            x=sr * cp * cy - cr * sp * sy,
            y=cr * sp * cy + sr * cp * sy,
            z=cr * cp * sy - sr * sp * cy,
            w=cr * cp * cy + sr * sp * sy,
        )

    def convert(self, name: str | None, topic: str, m: Message) -> list[tuple[str, str, Any]]:
        """The ROS messages of ``m``: the live link's mapping, one ``Range`` per transducer
        where the description says so, the transform tree as a ``TFMessage``."""
        t, h = self.t, m.header
        if isinstance(m, Twist):  # the command or the operator's: no other twist goes out
            return self.mapped(name, topic, m) if name in ("cmd", "teleop") else []
        if isinstance(m, RangeArray) and self.chosen("sonar") == "sensor_msgs/msg/Range":
            sonar = self.robot.sensors.sonar
            out = []
            for i, r in enumerate(np.asarray(m.ranges, dtype=float)):
                frame = sonar.frame_of(i) if sonar is not None else f"{h.frame_id}_{i}"
                out.append(
                    (
                        topic,
                        "sensor_msgs/msg/Range",
                        t["sensor_msgs/msg/Range"](
                            header=self.header(h.stamp, frame),
                            radiation_type=0,
                            field_of_view=m.field_of_view,
                            min_range=m.range_min,
                            max_range=m.range_max,
                            range=float(r),
                        ),
                    )
                )
            return out
        if isinstance(m, CompressedImage) and self.chosen("camera").endswith("/Image"):
            m = Image(header=h, data=decode_image(m))  # recorded as JPEG, described raw
        stream = _STREAM_OF.get(type(m))
        if stream is not None:
            return self.mapped(stream, topic, m)
        if isinstance(m, FrameTransforms) and topic in (TF_TOPIC, TF_STATIC_TOPIC):
            tfs = [
                t["geometry_msgs/msg/TransformStamped"](
                    header=self.header(h.stamp, tr["parent"]),
                    child_frame_id=tr["child"],
                    transform=t["geometry_msgs/msg/Transform"](
                        translation=self.vec(tr["x"], tr["y"], tr["z"]),
                        rotation=self.quat(yaw=tr["yaw"]),
                    ),
                )
                for tr in m.transforms
            ]
            return [(topic, "tf2_msgs/msg/TFMessage", t["tf2_msgs/msg/TFMessage"](transforms=tfs))]
        return []  # contacts and the recorder's gap notes have no ROS message here
