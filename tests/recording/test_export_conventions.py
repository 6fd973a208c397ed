"""``ima teach --export rosbag2`` bags follow ROS conventions, read back by the rosbags reader
(not by ima's import): no-return beams +inf (REP 117), gravity in the IMU's z acceleration
(REP 145), /tf_static offered transient-local, odometry with its child frame."""

from __future__ import annotations

import numpy as np
import pytest
from rosbags.interfaces import QosDurability
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from ima.config import to_plain
from ima.messages import DMU_COMPONENTS, Dmu, Header, LaserScan, Odometry, Twist
from ima.recording import RecordingWriter
from ima.recording.rosbag2 import export_rosbag2
from ima.recording.schemas import FrameTransforms
from ima.recording.transforms import TF_STATIC_TOPIC
from ima.robot import load_robot

TB3 = load_robot("turtlebot3")
TS = get_typestore(Stores.ROS2_HUMBLE)


def test_an_exported_bag_follows_the_ros_conventions(tmp_path):
    trial = tmp_path / "trial_000.mcap"
    meta = {"robot": "turtlebot3", "robot_description": to_plain(TB3), "trial": 0}
    with RecordingWriter(trial, meta, epoch=1_700_000_000.0) as w:
        static = FrameTransforms(header=Header(stamp=0.0), transforms=[
            {"parent": "base_footprint", "child": "base_scan", "x": -0.032, "y": 0.0,
             "z": 0.182, "yaw": 0.0}])  # fmt: skip
        w.write(TF_STATIC_TOPIC, static)
        for k in range(5):
            t = 0.2 * k
            ranges = np.full(360, 1.0, np.float32)
            ranges[:10] = 3.5  # nothing within range_max: the simulator's no return
            w.write("/scan", LaserScan(header=Header(stamp=t, seq=k, frame_id="base_scan"),
                    angle_min=0.0, angle_max=np.radians(359), angle_increment=np.radians(1),
                    range_min=0.12, range_max=3.5, ranges=ranges))  # fmt: skip
            values = np.zeros(len(DMU_COMPONENTS))
            w.write("/imu", Dmu(header=Header(stamp=t, seq=k, frame_id="imu_link"), values=values))
            w.write("/odom", Odometry(header=Header(stamp=t, seq=k, frame_id="odom"), x=0.1 * k))
            w.write("/cmd_vel", Twist(header=Header(stamp=t, seq=k), v=0.1))
    bag = export_rosbag2(trial, tmp_path / "bag", storage="sqlite3")
    with Reader(bag) as r:
        conns = {c.topic: c for c in r.connections}
        qos = conns[TF_STATIC_TOPIC].ext.offered_qos_profiles
        assert qos and qos[0].durability is QosDurability.TRANSIENT_LOCAL and qos[0].depth == 1
        got: dict[str, list] = {}
        for c, _, raw in r.messages():
            got.setdefault(c.topic, []).append(TS.deserialize_cdr(raw, c.msgtype))
    scan = got["/scan"][0]
    assert np.isinf(scan.ranges[:10]).all() and scan.ranges[10] == pytest.approx(1.0)
    assert got["/imu"][0].linear_acceleration.z == pytest.approx(9.80665)
    assert got["/odom"][0].child_frame_id == "base_footprint"
