"""A robot described as data: its base and each of its sensors, one YAML file per robot.

Every layer that needs a dimension reads it here: the simulator builds the body and the sensor
models from it, the reflexes take the footprint and where the range sensors sit, the recorder
writes each sensor under its topic and frame, the learner derives the candidate features from the
sensors that are there. A differential-drive base (a skid-steer one drives the same way) with
at most one sensor of each kind below, any of them absent; ``robots/scooter.yaml`` is the
thesis's robot.

Frames follow ROS: x forward, y left, z up, angles counter-clockwise; a mount is the sensor's
pose in ``base_link``, whose origin is the centre of rotation. Angles are written in degrees
(``*_deg``) and held in radians. Each sensor names the ROS 2 message type it publishes
(``ros_type``), which ``ima import`` reads and ``ima teach --export rosbag2`` writes.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from functools import cached_property
from importlib import resources
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from ima.config import Located, ParamError, read_yaml, validate
from ima.config.types import (
    Hz,
    NonNegative,
)
from ima.errors import ImaError
from ima.messages import DMU_COMPONENTS
from ima.registry import ROBOT_GROUP, group

Degrees = Annotated[float, Field(ge=-360.0, le=360.0)]
# Physical bounds on what a safety layer reads from a description: a typo here would let the
# base run away (a deadman of 1e6 s, 100 m/s) or the emergency stop look in the wrong place.
MAX_BODY = 20.0  # m: a footprint side
MAX_MOUNT = 10.0  # m: a sensor's offset from the centre of rotation, any axis
MAX_SPEED = 5.0  # m/s: the fastest base a learned route is driven on
MAX_TURN = 10.0  # rad/s
MAX_CMD_TIMEOUT = 2.0  # s: a base that drives on longer after its last command is not stopped
MAX_RANGE = 200.0  # m: the longest range sensor
MountOffset = Annotated[float, Field(ge=-MAX_MOUNT, le=MAX_MOUNT)]
BodySide = Annotated[float, Field(gt=0, le=MAX_BODY)]
BaseSpeed = Annotated[float, Field(gt=0, le=MAX_SPEED)]
BaseTurn = Annotated[float, Field(gt=0, le=MAX_TURN)]
Range = Annotated[float, Field(ge=0, le=MAX_RANGE)]
PositiveRange = Annotated[float, Field(gt=0, le=MAX_RANGE)]
Topic = Annotated[str, Field(pattern=r"^/[A-Za-z0-9_/]*$")]

#: The one ROS 2 mapping's table: the message types each stream may travel as. Which one a
#: robot's stream does is its description's choice (a sensor's ``ros_type``, the base's
#: ``cmd_type`` for the command and the operator's twist); the live link
#: (:mod:`ima.recording.ros2_codec`), the rosbag2 export and the import all follow it, and each
#: refuses by name a type it does not carry. The import also reads the types nav2 and Foxglove
#: give a stream (:data:`ima.recording.ros_messages.READERS`).
ROS_TYPES: dict[str, tuple[str, ...]] = {
    "cmd": ("geometry_msgs/msg/Twist", "geometry_msgs/msg/TwistStamped"),
    "teleop": ("geometry_msgs/msg/Twist", "geometry_msgs/msg/TwistStamped"),
    "laser": ("sensor_msgs/msg/LaserScan",),
    # one Range per transducer in its own frame, or one PointCloud per sweep (ROSARIA's: an
    # echo point per transducer, the ranges in its ``range`` channel)
    "sonar": ("sensor_msgs/msg/Range", "sensor_msgs/msg/PointCloud"),
    "odom": ("nav_msgs/msg/Odometry",),
    "dmu": ("sensor_msgs/msg/Imu",),
    "compass": ("sensor_msgs/msg/MagneticField", "std_msgs/msg/Float64"),  # or the bare degrees
    "camera": ("sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage"),
    "pose": ("geometry_msgs/msg/PoseStamped",),  # the ground truth
}
#: The components of :data:`DMU_COMPONENTS` a ``sensor_msgs/msg/Imu`` carries: attitude (from
#: its orientation quaternion), angular velocity and linear acceleration.
IMU_MESSAGE_COMPONENTS: tuple[str, ...] = (
    "ax", "ay", "az", "roll", "pitch", "yaw", "roll_rate", "pitch_rate", "yaw_rate",
)  # fmt: skip


@dataclass(frozen=True)
class Mount:
    """A sensor's pose on the body, in ``base_link`` (m, degrees)."""

    x: MountOffset = 0.0
    y: MountOffset = 0.0
    z: MountOffset = 0.0
    yaw_deg: Degrees = 0.0

    @property
    def yaw(self) -> float:
        return math.radians(self.yaw_deg)

    @property
    def xy(self) -> tuple[float, float]:
        return (self.x, self.y)


@dataclass(frozen=True)
class Footprint:
    """The body as a box centred on the centre of rotation: ``length`` along x, ``width``."""

    length: BodySide
    width: BodySide

    @property
    def half_length(self) -> float:
        return self.length / 2

    @property
    def half_width(self) -> float:
        return self.width / 2


@dataclass(frozen=True)
class Base:
    """The drive base: its body, its limits, and the command it takes (``geometry_msgs/Twist``
    on ``cmd_topic``). A base controller stops by itself ``cmd_timeout`` s after the last
    command, whoever stopped sending (diff_drive_controller's ``cmd_vel_timeout``)."""

    footprint: Footprint
    max_v: BaseSpeed
    max_omega: BaseTurn
    max_v_back: BaseSpeed | None = None
    mass: Annotated[float, Field(gt=0, le=10_000)] = 20.0
    cmd_topic: Topic = "/cmd_vel"
    cmd_timeout: Annotated[float, Field(gt=0, le=MAX_CMD_TIMEOUT)] = 0.5
    frame_id: str = "base_link"
    cmd_type: Literal["geometry_msgs/msg/Twist", "geometry_msgs/msg/TwistStamped"] = (
        "geometry_msgs/msg/Twist"
    )

    @property
    def reverse_limit(self) -> float:
        return self.max_v if self.max_v_back is None else self.max_v_back


@dataclass(frozen=True)
class _Sensor:
    topic: Topic
    rate: Hz
    frame_id: str
    mount: Mount = field(default_factory=Mount)


@dataclass(frozen=True)
class Laser(_Sensor):
    """A planar laser: ``beams`` from ``angle_min_deg`` to ``angle_max_deg``
    (``sensor_msgs/LaserScan``)."""

    beams: Annotated[int, Field(ge=2, le=100_000)] = 181
    angle_min_deg: Degrees = -90.0
    angle_max_deg: Degrees = 90.0
    range_min: Range = 0.0
    range_max: PositiveRange = 8.0
    # an open field: every beam may come back empty without the sensor being broken
    may_see_nothing: bool = False
    resolution: NonNegative = 0.0
    noise: NonNegative = 0.0
    ros_type: Literal["sensor_msgs/msg/LaserScan"] = "sensor_msgs/msg/LaserScan"

    def __post_init__(self) -> None:
        if self.angle_max_deg <= self.angle_min_deg:
            what = f"angle_max_deg {self.angle_max_deg} is not beyond angle_min_deg"
            raise ParamError(f"{what} {self.angle_min_deg}", "angle_max_deg")
        if self.angle_max_deg - self.angle_min_deg >= 360.0:
            raise ParamError(
                f"the beams span {self.angle_max_deg - self.angle_min_deg:g} degrees: a full "
                "turn ends one increment short of 360 (0 to 359 for 360 beams)",
                "angle_max_deg",
            )
        if self.range_max <= self.range_min:
            raise ParamError("range_max must be beyond range_min", "range_max")

    @cached_property
    def angles(self) -> np.ndarray:
        """Beam i's direction from the laser's own x axis (rad)."""
        a = np.linspace(math.radians(self.angle_min_deg), math.radians(self.angle_max_deg),
                        self.beams)  # fmt: skip
        a.setflags(write=False)
        return a

    @property
    def increment(self) -> float:
        return math.radians(self.angle_max_deg - self.angle_min_deg) / (self.beams - 1)

    @property
    def full_circle(self) -> bool:
        """Whether the beams go all the way round (the last one increment short of the
        first), so that runs of beams wrap from the last beam to the first."""
        return abs(self.beams * self.increment - math.tau) <= 0.5 * self.increment

    @cached_property
    def bearings(self) -> np.ndarray:
        """Beam i's direction in ``base_link`` (rad, in [-pi, pi)): its angle plus the
        mount's yaw."""
        b: np.ndarray = np.remainder(self.angles + self.mount.yaw + math.pi, math.tau) - math.pi
        b.setflags(write=False)
        return b


@dataclass(frozen=True)
class Sonar(_Sensor):
    """A ring of ultrasonic transducers, each at its own mount, read as one sweep."""

    transducers: Annotated[list[Mount], Field(min_length=1)] = field(default_factory=list)
    cone_deg: Annotated[float, Field(gt=0, le=180)] = 25.0
    range_min: Range = 0.0
    range_max: PositiveRange = 10.0
    resolution: NonNegative = 0.0
    ros_type: Literal["sensor_msgs/msg/Range", "sensor_msgs/msg/PointCloud"] = (
        "sensor_msgs/msg/Range"
    )
    may_see_nothing: bool = False  # as the laser's

    def __post_init__(self) -> None:
        if self.range_max <= self.range_min:
            raise ParamError("range_max must be beyond range_min", "range_max")

    def frame_of(self, i: int) -> str:
        """Transducer i's frame (``sonar_3``): a ring is published as one ``Range`` per
        transducer on the ring's topic, each in its own frame."""
        return f"{self.frame_id}_{i}"

    @cached_property
    def origins(self) -> np.ndarray:
        """(N, 2) transducer positions in ``base_link``."""
        return np.array([m.xy for m in self.transducers], dtype=float).reshape(-1, 2)

    @cached_property
    def angles(self) -> np.ndarray:
        """(N,) transducer directions in ``base_link`` (rad)."""
        return np.array([m.yaw for m in self.transducers], dtype=float)


@dataclass(frozen=True)
class Imu(_Sensor):
    """An inertial unit; ``components`` are those of :data:`DMU_COMPONENTS` it measures (the
    thesis's DMU gives all 15; a ``sensor_msgs/Imu`` gives attitude, rates and acceleration)."""

    components: list[str] = field(default_factory=lambda: list(DMU_COMPONENTS))
    ros_type: Literal["sensor_msgs/msg/Imu"] = "sensor_msgs/msg/Imu"

    def __post_init__(self) -> None:
        for i, c in enumerate(self.components):
            if c not in DMU_COMPONENTS:
                known = ", ".join(DMU_COMPONENTS)
                raise ParamError(
                    f"unknown IMU component '{c}' (known: {known})", f"components[{i}]"
                )
        if len(set(self.components)) != len(self.components):
            raise ParamError("an IMU component is listed twice", "components")

    @property
    def ros_components(self) -> tuple[str, ...]:
        """The components its ROS message carries (a ``sensor_msgs/msg/Imu`` has no
        displacement or velocity), in :data:`DMU_COMPONENTS` order."""
        return tuple(c for c in DMU_COMPONENTS if c in self.components and c in
                     IMU_MESSAGE_COMPONENTS)  # fmt: skip


@dataclass(frozen=True)
class Compass(_Sensor):
    """An absolute heading: degrees clockwise from magnetic north."""

    noise_deg: NonNegative = 0.0
    ros_type: Literal["sensor_msgs/msg/MagneticField", "std_msgs/msg/Float64"] = (
        "sensor_msgs/msg/MagneticField"
    )


@dataclass(frozen=True)
class Odometry(_Sensor):
    """Wheel odometry (``nav_msgs/Odometry``): pose in ``frame_id``, of ``child_frame_id``."""

    child_frame_id: str = "base_link"
    ros_type: Literal["nav_msgs/msg/Odometry"] = "nav_msgs/msg/Odometry"


@dataclass(frozen=True)
class Camera(_Sensor):
    """An RGB camera looking along its mount's x axis; frames raw (``rgb8``) or compressed."""

    width: Annotated[int, Field(ge=8, le=8192)] = 160
    height: Annotated[int, Field(ge=8, le=8192)] = 120
    hfov_deg: Annotated[float, Field(gt=1, lt=180)] = 85.0
    encoding: Literal["rgb8", "jpeg", "png"] = "rgb8"
    jpeg_quality: Annotated[int, Field(ge=1, le=100)] = 90
    ros_type: Literal["sensor_msgs/msg/Image", "sensor_msgs/msg/CompressedImage"] | None = None

    def __post_init__(self) -> None:
        raw = self.encoding == "rgb8"
        if self.ros_type is not None and (self.ros_type == "sensor_msgs/msg/Image") != raw:
            want = "sensor_msgs/msg/Image" if raw else "sensor_msgs/msg/CompressedImage"
            raise ParamError(
                f"a camera of encoding '{self.encoding}' publishes {want}, not {self.ros_type}",
                "ros_type",
            )

    @property
    def message_type(self) -> str:
        """Its ROS message type: raw frames as ``Image``, JPEG or PNG as ``CompressedImage``."""
        if self.ros_type is not None:
            return self.ros_type
        return "sensor_msgs/msg/Image" if self.encoding == "rgb8" else (
            "sensor_msgs/msg/CompressedImage")  # fmt: skip


@dataclass(frozen=True)
class Sensors:
    """The robot's sensors, one of each kind the framework knows, each optional. The field
    name is the sensor's stream: in a graph, a recording and the learner's features
    (``laser.front``, ``dmu.yaw`` ...); ``dmu`` is the inertial unit (the thesis's DMU, or any
    IMU)."""

    laser: Laser | None = None
    sonar: Sonar | None = None
    odom: Odometry | None = None
    dmu: Imu | None = None
    compass: Compass | None = None
    camera: Camera | None = None


STREAMS = tuple(f.name for f in dataclasses.fields(Sensors))


@dataclass(frozen=True)
class Robot:
    """A validated robot description."""

    robot: str
    base: Base
    sensors: Sensors
    description: str = ""
    teleop_topic: Topic = "/teleop"
    # s after a person's last teleop command during which the route's commands stay held off
    teleop_hold: Annotated[float, Field(ge=0.0, le=10.0)] = 1.5
    file: str = ""

    @property
    def name(self) -> str:
        return self.robot

    @property
    def present(self) -> dict[str, _Sensor]:
        """The sensors the robot has, by stream name."""
        return {n: s for n in STREAMS if (s := getattr(self.sensors, n)) is not None}

    @property
    def topics(self) -> dict[str, str]:
        """Stream name -> topic: every sensor's, the command's (``cmd``) and the operator's
        own command before the safety layers (``teleop``)."""
        out = {name: s.topic for name, s in self.present.items()}
        out["cmd"] = self.base.cmd_topic
        out["teleop"] = self.teleop_topic
        return out

    @property
    def ros_types(self) -> dict[str, str]:
        """Stream name -> the ROS 2 message type it is published as (``cmd`` and ``teleop``
        as the base's command type)."""
        out: dict[str, str] = {}
        for name, s in self.present.items():
            out[name] = s.message_type if isinstance(s, Camera) else str(s.ros_type)  # type: ignore[attr-defined]
        out["cmd"] = out["teleop"] = self.base.cmd_type
        return out


def builtin_robots() -> dict[str, Path]:
    """Robot descriptions shipped by installed packages (entry-point group ``ima.robots``)."""
    out: dict[str, Path] = {}
    for ep in group(ROBOT_GROUP).values():
        for item in sorted(resources.files(ep.value).iterdir(), key=lambda i: i.name):
            if item.name.endswith(".yaml"):
                out.setdefault(item.name.removesuffix(".yaml"), Path(str(item)))
    return out


def load_robot(name_or_path: str | Path) -> Robot:
    """A built-in robot by name (``"scooter"``) or a description file by path."""
    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        known = builtin_robots()
        if str(name_or_path) not in known:
            raise ImaError(
                f"no built-in robot '{name_or_path}'",
                hint=f"built-in robots: {', '.join(sorted(known)) or 'none'}; or give a .yaml",
            )
        path = known[str(name_or_path)]
    return _cached(str(path.resolve()) if path.exists() else str(path))


_CACHE: dict[str, tuple[float, Robot]] = {}


def _cached(path: str) -> Robot:
    p = Path(path)
    try:
        mtime = p.stat().st_mtime
    except OSError:
        raise ImaError(f"robot description '{path}' does not exist", file=path) from None
    hit = _CACHE.get(path)
    if hit is not None and hit[0] == mtime:
        return hit[1]
    robot = parse_robot(read_yaml(p, what="robot description"))
    _CACHE[path] = (mtime, robot)
    return robot


def parse_robot(doc: Located) -> Robot:
    """A robot from a read YAML document; errors name the file, line and key."""
    if not isinstance(doc.value, dict):
        raise doc.error("a robot description is a mapping: robot, base, sensors", ())
    data = {**doc.value, "file": doc.file or ""}
    return validate(Robot, data, doc)
