"""A TurtleBot 3 driven along an L-shaped corridor, recorded as a real one records: rosbag2 bags
written by the ``rosbags`` writer and an MCAP by ``mcap-ros2-support``, never by ima's own export.

What a real robot gives and nothing more: ``/cmd_vel`` (Twist, 10 Hz, a straight, a left turn
with a clear step, a straight), ``/odom`` (Odometry in the odom frame, starting at zero, with a
little drift), ``/imu`` (orientation unknown the REP 145 way: ``orientation_covariance[0] =
-1``; gravity in ``linear_acceleration.z``), ``/scan`` (360 beams over 0..2pi, +inf where
nothing returns, 5 Hz) and ``/camera/image_raw/compressed`` (JPEG, 5 Hz). No ground-truth pose.
Header stamps are simulated time (a Gazebo run: ``use_sim_time``); log times are the wall clock.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

TS = get_typestore(Stores.ROS2_HUMBLE)
T = TS.types
SIM0 = 250.0  # s: the simulator's clock when the recording starts
WALL0 = 1_781_000_000.0  # s: the wall clock then
G = 9.80665
# the corridor: 1.2 m wide, east 2.6 m, then north; (x0, y0, x1, y1) wall segments
WALLS = np.array(
    [
        (-0.5, -0.6, 2.6, -0.6),  # south wall, to the far corner
        (2.6, -0.6, 2.6, 3.5),  # east wall
        (-0.5, 0.6, 1.4, 0.6),  # north wall, to the inner corner
        (1.4, 0.6, 1.4, 3.5),  # west wall of the north leg
        (-0.5, -0.6, -0.5, 0.6),  # the start's back wall
    ]
)
RANGE_MAX = 3.5


@dataclass(frozen=True)
class Drive:
    """One teleoperated run: speeds and where the operator turned."""

    v: float = 0.2  # m/s on the straights
    turn_at: float = 2.0  # m along x where the turn starts
    omega: float = 0.8  # rad/s in the turn
    v_turn: float = 0.04  # m/s while turning
    after: float = 2.2  # m along the second straight
    seed: int = 0


def commands(drive: Drive, rate: float = 10.0) -> list[tuple[float, float, float]]:
    """(t from start, v, omega) at ``rate``: 1 s standing, straight, turn, straight, 1 s
    standing; steps between them, as keys on a teleop pad give."""
    dt = 1.0 / rate
    out: list[tuple[float, float, float]] = []
    t = 0.0
    phases = [
        (1.0, 0.0, 0.0),
        (drive.turn_at / drive.v, drive.v, 0.0),
        ((math.pi / 2) / drive.omega, drive.v_turn, drive.omega),
        (drive.after / drive.v, drive.v, 0.0),
        (1.0, 0.0, 0.0),
    ]
    for span, v, w in phases:
        for _ in range(round(span / dt)):
            out.append((t, v, w))
            t += dt
    return out


def scan_ranges(x: float, y: float, theta: float, beams: int = 360) -> np.ndarray:
    """Ranges of a 360-beam scan from (x, y, theta), beam i at i * 2pi / beams; +inf past
    ``RANGE_MAX`` (no return, REP 117)."""
    ang = theta + np.arange(beams) * (2 * math.pi / beams)
    dx, dy = np.cos(ang)[:, None], np.sin(ang)[:, None]
    x0, y0, x1, y1 = (WALLS[:, i][None, :] for i in range(4))
    ex, ey = x1 - x0, y1 - y0
    den = dx * ey - dy * ex
    with np.errstate(divide="ignore", invalid="ignore"):
        t = ((x0 - x) * ey - (y0 - y) * ex) / den
        u = ((x0 - x) * dy - (y0 - y) * dx) / den
    hit = (np.abs(den) > 1e-12) & (t > 0) & (u >= 0) & (u <= 1)
    r = np.where(hit, t, np.inf).min(axis=1)
    r[r > RANGE_MAX] = np.inf
    return r.astype(np.float32)


def header(t: float, frame: str) -> Any:
    ns = round(t * 1e9)
    stamp = T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
    return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)


def vec(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> Any:
    return T["geometry_msgs/msg/Vector3"](x=x, y=y, z=z)


def quat(yaw: float) -> Any:
    return T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))


def frame(theta: float) -> np.ndarray:
    img = np.zeros((60, 80, 3), np.uint8)
    img[:, :] = (40, 40 + int(100 * (math.cos(theta) + 1)), 200)
    img[20:40, 30:50] = (255, 255, 255)
    return np.frombuffer(cv2.imencode(".jpg", img)[1].tobytes(), np.uint8)


TOPICS = ("/cmd_vel", "/odom", "/imu", "/scan", "/camera/image_raw/compressed")
Message = tuple[str, str, float, float, Any]  # topic, type, header stamp, log time, message


def messages(
    drive: Drive,
    beams: int = 360,
    odom_jump_at: float | None = None,
    topics: tuple[str, ...] = TOPICS,
) -> list[Message]:
    """The run's messages in log-time order; ``odom_jump_at`` (s) resets the odometry to zero
    there, as a base that reboots mid-run does."""
    rng = np.random.default_rng(drive.seed)
    cmds = commands(drive)
    dt = 0.005  # s: the physics step (the IMU's 200 Hz)
    end = cmds[-1][0] + 0.1
    n = int(end / dt)
    x = y = th = 0.0  # the truth, in the world
    ox = oy = oth = 0.0  # the odometry
    drift = 1.0 + 0.01 * rng.standard_normal()
    k_cmd = 0
    v = w = 0.0
    out: list[Message] = []
    jumped = False

    def emit(topic: str, msgtype: str, t: float, msg: Any) -> None:
        if topic in topics:
            lag = 0.002 + 0.001 * rng.random()
            out.append((topic, msgtype, SIM0 + t, WALL0 + t + lag, msg))

    for i in range(n):
        t = i * dt
        while k_cmd < len(cmds) and cmds[k_cmd][0] <= t + 1e-9:
            _, v, w = cmds[k_cmd]
            twist = T["geometry_msgs/msg/Twist"](linear=vec(v), angular=vec(z=w))
            emit("/cmd_vel", "geometry_msgs/msg/Twist", t, twist)
            k_cmd += 1
        x += v * math.cos(th) * dt
        y += v * math.sin(th) * dt
        th += w * dt
        ox += drift * v * math.cos(oth) * dt
        oy += drift * v * math.sin(oth) * dt
        oth += drift * w * dt
        if odom_jump_at is not None and not jumped and t >= odom_jump_at:
            ox = oy = oth = 0.0
            jumped = True
        if i % 40 == 0:  # 5 Hz
            ranges = scan_ranges(x, y, th, beams)
            noisy = ranges + np.float32(0.005) * rng.standard_normal(beams).astype(np.float32)
            scan = T["sensor_msgs/msg/LaserScan"](
                header=header(SIM0 + t, "base_scan"),
                angle_min=0.0,
                angle_max=2 * math.pi * (beams - 1) / beams,
                angle_increment=2 * math.pi / beams,
                time_increment=0.0,
                scan_time=0.2,
                range_min=0.12,
                range_max=RANGE_MAX,
                ranges=noisy.astype(np.float32),
                intensities=np.zeros(0, np.float32),
            )
            emit("/scan", "sensor_msgs/msg/LaserScan", t, scan)
            image = T["sensor_msgs/msg/CompressedImage"](
                header=header(SIM0 + t, "camera_link"), format="jpeg", data=frame(th)
            )
            emit("/camera/image_raw/compressed", "sensor_msgs/msg/CompressedImage", t, image)
        if i % 7 == 0:  # ~30 Hz
            cov = np.zeros(36)
            odom = T["nav_msgs/msg/Odometry"](
                header=header(SIM0 + t, "odom"),
                child_frame_id="base_footprint",
                pose=T["geometry_msgs/msg/PoseWithCovariance"](
                    pose=T["geometry_msgs/msg/Pose"](
                        position=T["geometry_msgs/msg/Point"](x=ox, y=oy, z=0.0),
                        orientation=quat(oth),
                    ),
                    covariance=cov,
                ),
                twist=T["geometry_msgs/msg/TwistWithCovariance"](
                    twist=T["geometry_msgs/msg/Twist"](linear=vec(v), angular=vec(z=w)),
                    covariance=cov,
                ),
            )
            emit("/odom", "nav_msgs/msg/Odometry", t, odom)
        if i % 2 == 0:  # 100 Hz
            unknown = np.zeros(9)
            unknown[0] = -1.0
            imu = T["sensor_msgs/msg/Imu"](
                header=header(SIM0 + t, "imu_link"),
                orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=0.0),
                orientation_covariance=unknown,
                angular_velocity=vec(z=w + 0.01 * rng.standard_normal()),
                angular_velocity_covariance=np.zeros(9),
                linear_acceleration=vec(0.02 * rng.standard_normal(), v * w, G),
                linear_acceleration_covariance=np.zeros(9),
            )
            emit("/imu", "sensor_msgs/msg/Imu", t, imu)
    out.sort(key=lambda m: m[3])
    return out


def write_bag(path: Path, msgs: list[Message], storage: Any = StoragePlugin.SQLITE3) -> Path:
    """A rosbag2 by the rosbags writer: each message at its wall-clock log time."""
    with Writer(path, version=9, storage_plugin=storage) as w:
        conns: dict[str, Any] = {}
        for topic, msgtype, _, log, msg in msgs:
            if topic not in conns:
                conns[topic] = w.add_connection(topic, msgtype, typestore=TS)
            w.write(conns[topic], round(log * 1e9), TS.serialize_cdr(msg, msgtype))
    return path


def write_mcap(path: Path, msgs: list[Message]) -> Path:
    """An MCAP by mcap-ros2-support's writer, log and publish times the wall clock."""
    from mcap_ros2.writer import Writer as Ros2Writer

    with path.open("wb") as f:
        w = Ros2Writer(f)
        schemas: dict[str, Any] = {}
        for topic, msgtype, _, log, msg in msgs:
            if msgtype not in schemas:
                schemas[msgtype] = w.register_msgdef(
                    msgtype, TS.generate_msgdef(msgtype, ros_version=2)[0]
                )
            ns = round(log * 1e9)
            w.write_message(topic, schemas[msgtype], plain(msg), ns, ns)
        w.finish()
    return path


def plain(msg: Any) -> Any:
    """A rosbags message as the dict mcap-ros2-support serialises."""
    if hasattr(msg, "__dataclass_fields__"):
        return {k: plain(getattr(msg, k)) for k in msg.__dataclass_fields__ if k != "__msgtype__"}
    if isinstance(msg, np.ndarray):
        return msg.tobytes() if msg.dtype == np.uint8 else msg.tolist()
    return msg


#: three runs of one route, each a little different, as a person drives
RUNS = (
    Drive(seed=1),
    Drive(v=0.19, turn_at=2.05, omega=0.75, after=2.1, seed=2),
    Drive(v=0.21, turn_at=1.95, omega=0.85, after=2.3, seed=3),
)
