"""The robot's streams as ROS 2 messages, CDR-serialised: what ``zenoh-bridge-ros2dds`` carries.

Each stream of a robot description travels as a standard ROS 2 message, serialised with the
``rosbags`` typestore (the CDR bytes a DDS writer sends, with their 4-byte encapsulation header),
and each comes back as the framework's own message. The ROS type of a stream is the robot
description's choice, one of the table :data:`ima.robot.ROS_TYPES` (a sensor's ``ros_type``,
the camera's by its encoding, the base's ``cmd_type`` for the command and the operator's
twist); this module carries: a laser as ``sensor_msgs/LaserScan``, odometry as
``nav_msgs/Odometry``, the inertial unit as ``sensor_msgs/Imu`` (its z acceleration with
gravity, REP 145), the compass as
``sensor_msgs/MagneticField`` or a bare heading in degrees (``std_msgs/Float64``), the camera
as ``sensor_msgs/Image`` or ``CompressedImage``, the sonar ring as one
``sensor_msgs/PointCloud`` per sweep (ROSARIA's convention: one echo point per transducer, with
the ranges themselves in the ``range`` channel), the base's command and the operator's twist
as ``geometry_msgs/Twist`` or ``TwistStamped``, a ground-truth pose as
``geometry_msgs/PoseStamped``. A type of the table it does not carry (a ring of ``Range``
messages, one per transducer) is refused by name when the codec is made. The rosbag2 export
writes the scan, the IMU, the compass and the cloud through it (:meth:`StreamCodec.to_ros`).

One mapping: a message is read by the import's converter of its type
(:func:`ima.recording.ros_messages.reader_for`), and the link adds only its own checks. The
rules both follow:

* REP 117: a beam at or past ``range_max`` is written +inf (no return); read, +inf and NaN (an
  erroneous reading) stay as they are, as perception and the features read them, and -inf (too
  close) is ``range_min``.
* A compass's field is written of :data:`~ima.recording.ros_messages.FIELD_T` (50 uT).
* REP 145: an IMU group (attitude, rates, acceleration) with a NaN component is written unknown
  (zeros, covariance[0] = -1); read, an unknown group and an all-zero quaternion are NaN.
* Frames are the header's; a pose naming none is in ``world``, a sweep in the ring's frame.
* A compressed frame is read if its format names jpeg or png anywhere (image_transport's
  ``"rgb8; jpeg compressed bgr8"``); a raw one in any encoding the import reads, handed to the
  graph as rgb8.
* Stamps are the header's; the link agent publishes each message on the graph's clock.

The thesis's DMU measures 15 components; ``sensor_msgs/Imu`` has room for nine (attitude, rates,
acceleration). A DMU whose description lists displacement or velocity components also publishes
a ``nav_msgs/Odometry`` on ``<dmu topic>/odometry`` (position = displacement, twist.linear =
velocity, in the DMU's reset frame); the link joins the two.

Decoding is where a hostile or broken peer is met: anything that does not deserialise as the
expected type, or that disagrees with the description (a scan of another width, a frame of
another size, a non-finite pose or command), raises :class:`BadPayload` and never reaches the
graph.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache
from typing import Any

import numpy as np

from ima.errors import ImaError
from ima.messages import (
    DMU_COMPONENTS,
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
from ima.recording.ros_messages import FIELD_T, GRAVITY, SonarCloud, reader_for, rep145_unknown
from ima.robot import ROS_TYPES, Robot

TWIST = "geometry_msgs/msg/Twist"
TWIST_STAMPED = "geometry_msgs/msg/TwistStamped"
POSE = "geometry_msgs/msg/PoseStamped"
DMU_ODOMETRY = "nav_msgs/msg/Odometry"
DMU_ODOMETRY_SUFFIX = "/odometry"
TRANSLATIONAL = ("x", "y", "z", "vx", "vy", "vz")


class BadPayload(ImaError):
    """A payload that is not the message its topic promises."""


@cache
def typestore() -> Any:
    """The ROS 2 Humble message definitions (those of every later distribution for these
    types)."""
    try:
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise ImaError(
            "the ROS 2 link needs the rosbags package", hint='pip install "ima-scooter[live]"'
        ) from None
    return get_typestore(Stores.ROS2_HUMBLE)


def default_type(robot: Robot, stream: str) -> str:
    """The ROS type of ``stream`` on ``robot``: its description's choice (a sensor's
    ``ros_type``, the camera's by its encoding, the base's ``cmd_type`` for ``cmd`` and
    ``teleop``); a stream the robot lacks, the table's first (:data:`ima.robot.ROS_TYPES`)."""
    return robot.ros_types.get(stream, ROS_TYPES[stream][0])


def carried(stream: str) -> tuple[str, ...]:
    """The types of the table the live link carries ``stream`` as."""
    kind = "twist" if stream in ("cmd", "teleop") else stream
    return tuple(t for t in ROS_TYPES.get(stream, ()) if (kind, t) in _ENCODERS)


def key_of(topic: str, prefix: str = "") -> str:
    """The Zenoh key of a ROS topic as ``zenoh-bridge-ros2dds`` writes it: the name without its
    leading slash, under the bridge's ``namespace`` if one is set."""
    name = topic.strip("/")
    return f"{prefix.strip('/')}/{name}" if prefix.strip("/") else name


# --- time and rotations -------------------------------------------------------------------------


def _stamp(t: float) -> Any:
    """A ``Time`` of ``t`` s, to the nanosecond the export's log times are (0 for no time)."""
    ns = round(t * 1e9) if math.isfinite(t) and t > 0 else 0
    sec, nanosec = divmod(ns, 1_000_000_000)
    return typestore().types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)


def _header(t: float, frame_id: str) -> Any:
    return typestore().types["std_msgs/msg/Header"](stamp=_stamp(t), frame_id=frame_id)


def _quaternion(roll: float, pitch: float, yaw: float) -> Any:
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return typestore().types["geometry_msgs/msg/Quaternion"](
        x=sr * cp * cy - cr * sp * sy,
        y=cr * sp * cy + sr * cp * sy,
        z=cr * cp * sy - sr * sp * cy,
        w=cr * cp * cy + sr * sp * sy,
    )


def _vector(x: float, y: float, z: float) -> Any:
    return typestore().types["geometry_msgs/msg/Vector3"](x=float(x), y=float(y), z=float(z))


def _finite(what: str, *values: float) -> None:
    if not all(math.isfinite(v) for v in values):
        raise BadPayload(f"{what}: non-finite values")


# --- the codec ----------------------------------------------------------------------------------


@dataclass(frozen=True)
class StreamCodec:
    """One stream of one robot: its ROS type and both directions of its mapping."""

    stream: str
    ros_type: str
    robot: Robot

    def encode(self, msg: Message, stamp: float | None = None) -> bytes:
        """CDR bytes of ``msg`` (stamped ``stamp``, else its header's stamp)."""
        return bytes(typestore().serialize_cdr(self.to_ros(msg, stamp), self.ros_type))

    def to_ros(self, msg: Message, stamp: float | None = None) -> Any:
        """The ``rosbags`` message object of ``msg`` (what :meth:`encode` serialises; the
        rosbag2 export writes it)."""
        t = msg.header.stamp if stamp is None else stamp
        return _ENCODERS[(self.stream_kind, self.ros_type)](self, msg, t)

    def decode(self, payload: bytes | bytearray | memoryview) -> Message:
        """The framework's message of a payload; :class:`BadPayload` if it is not one."""
        try:
            ros = typestore().deserialize_cdr(bytes(payload), self.ros_type)
        except Exception as exc:  # rosbags raises SerdeError, struct.error, ValueError, ...
            raise BadPayload(f"{self.stream}: not a {self.ros_type} ({exc})") from None
        try:  # the import's reading (stamped by the header; publishing stamps it again)
            read = reader_for(self.stream, self.ros_type)(ros, 0.0)
            msg: Message = _CHECKS[(self.stream_kind, self.ros_type)](self, ros, read)
            return msg
        except BadPayload:
            raise
        except ImaError as exc:  # the converter's refusal (an encoding it does not read, ...)
            raise BadPayload(f"{self.stream}: {exc.what}", hint=exc.hint) from None
        except (ValueError, TypeError, AttributeError, IndexError) as exc:
            raise BadPayload(f"{self.stream}: malformed {self.ros_type} ({exc})") from None

    def warm(self) -> None:
        """Build the typestore's serialisers for this type now: rosbags compiles them on first
        use, and a first use in several Zenoh threads at once would race."""
        store = typestore()
        store.deserialize_cdr(store.serialize_cdr(_sample(self), self.ros_type), self.ros_type)

    @property
    def stream_kind(self) -> str:
        return "twist" if self.stream in ("cmd", "teleop") else self.stream

    @property
    def sensor(self) -> Any:
        return getattr(self.robot.sensors, self.stream, None)

    @property
    def frame_id(self) -> str:
        s = self.sensor
        return s.frame_id if s is not None else self.robot.base.frame_id


def _sample(c: StreamCodec) -> Any:
    """A ROS message of the codec's type, its fields at their defaults."""
    zero = Dmu(values=np.zeros(len(DMU_COMPONENTS)))
    sample: Message = {
        "sonar": RangeArray(ranges=np.zeros(len(getattr(c.sensor, "transducers", [])), np.float32)),
        "dmu": zero,
        "camera": Image(data=np.zeros((1, 1, 3), np.uint8))
        if c.ros_type.endswith("/Image")
        else CompressedImage(),
    }.get(c.stream) or {
        "laser": LaserScan(),
        "odom": Odometry(),
        "compass": Compass(),
        "pose": Pose2D(),
    }.get(c.stream, Twist())
    return _ENCODERS[(c.stream_kind, c.ros_type)](c, sample, 0.0)


def codec(robot: Robot, stream: str, ros_type: str | None = None) -> StreamCodec:
    """The codec of ``stream`` on ``robot``; ``ros_type`` one of the kind's known types."""
    if stream not in ROS_TYPES:
        raise ImaError(
            f"no ROS 2 mapping for stream '{stream}'", hint=f"streams: {', '.join(ROS_TYPES)}"
        )
    chosen = ros_type or default_type(robot, stream)
    if chosen not in ROS_TYPES[stream]:
        raise ImaError(
            f"stream '{stream}' cannot travel as {chosen}",
            key=f"types.{stream}",
            hint=f"types for it: {', '.join(ROS_TYPES[stream])}",
        )
    if chosen not in carried(stream):
        where = "base.cmd_type" if stream in ("cmd", "teleop") else f"sensors.{stream}.ros_type"
        raise ImaError(
            f"robot '{robot.robot}': the live link does not carry {stream} as {chosen}",
            file=robot.file or None,
            key=where,
            hint=f"the link carries {stream} as {', '.join(carried(stream))}; "
            "describe the stream as the robot publishes it",
        )
    out = StreamCodec(stream, chosen, robot)
    out.warm()
    return out


def warm_dmu_odometry(robot: Robot) -> None:
    """The DMU's companion type compiled before any Zenoh thread needs it (see ``warm``)."""
    store = typestore()
    zero = Dmu(values=np.zeros(len(DMU_COMPONENTS)))
    payload = encode_dmu_odometry(StreamCodec("dmu", "sensor_msgs/msg/Imu", robot), zero, 0.0)
    store.deserialize_cdr(payload, DMU_ODOMETRY)


# --- encoders (framework -> ROS) ----------------------------------------------------------------


def _enc_laser(c: StreamCodec, m: Any, t: float) -> Any:
    assert isinstance(m, LaserScan)
    rate = c.sensor.rate if c.sensor is not None else 10.0
    return typestore().types["sensor_msgs/msg/LaserScan"](
        header=_header(t, m.header.frame_id or c.frame_id),
        angle_min=float(m.angle_min),
        angle_max=float(m.angle_max),
        angle_increment=float(m.angle_increment),
        time_increment=0.0,
        scan_time=1.0 / rate,
        range_min=float(m.range_min),
        range_max=float(m.range_max),
        ranges=no_return_inf(m),
        intensities=np.zeros(0, dtype=np.float32),
    )


def no_return_inf(m: LaserScan) -> np.ndarray:
    """The ranges with every beam at or past ``range_max`` (nothing returned) as +inf (REP 117)."""
    ranges = np.asarray(m.ranges, dtype=np.float32).copy()
    if m.range_max > 0:
        ranges[ranges >= np.float32(m.range_max)] = np.inf
    return ranges


def _enc_sonar(c: StreamCodec, m: Any, t: float) -> Any:
    assert isinstance(m, RangeArray)
    T = typestore().types
    spec = c.sensor
    ranges = np.asarray(m.ranges, dtype=np.float32)
    origins = spec.origins if spec is not None else np.zeros((len(ranges), 2))
    angles = spec.angles if spec is not None else np.asarray(m.angles, dtype=float)
    points = [
        T["geometry_msgs/msg/Point32"](
            x=float(ox + r * math.cos(a)), y=float(oy + r * math.sin(a)), z=0.0
        )
        for (ox, oy), a, r in zip(origins, angles, ranges, strict=True)
    ]
    channel = T["sensor_msgs/msg/ChannelFloat32"](name="range", values=ranges)
    return T["sensor_msgs/msg/PointCloud"](
        header=_header(t, c.robot.base.frame_id), points=points, channels=[channel]
    )


def _covariance() -> np.ndarray:
    return np.zeros(36, dtype=np.float64)


def _enc_odom(c: StreamCodec, m: Any, t: float) -> Any:
    assert isinstance(m, Odometry)
    T = typestore().types
    spec = c.sensor
    pose = T["geometry_msgs/msg/Pose"](
        position=T["geometry_msgs/msg/Point"](x=float(m.x), y=float(m.y), z=0.0),
        orientation=_quaternion(0.0, 0.0, float(m.theta)),
    )
    twist = T["geometry_msgs/msg/Twist"](linear=_vector(m.v, 0, 0), angular=_vector(0, 0, m.omega))
    return T["nav_msgs/msg/Odometry"](
        header=_header(t, m.header.frame_id or c.frame_id),
        child_frame_id=spec.child_frame_id if spec is not None else c.robot.base.frame_id,
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=_covariance()),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=_covariance()),
    )


def _dmu_values(m: Dmu) -> dict[str, float]:
    values = np.asarray(m.values, dtype=float).reshape(-1)
    if values.shape != (len(DMU_COMPONENTS),):
        raise ImaError(f"a DMU message has {len(DMU_COMPONENTS)} values, not {values.shape}")
    return dict(zip(DMU_COMPONENTS, (float(v) for v in values), strict=True))


def _rep145(d: dict[str, float], *names: str) -> tuple[list[float], np.ndarray]:
    """A group's values and covariance: a group with a NaN component is unknown (REP 145: zero
    values, covariance[0] = -1), as the import reads it back."""
    cov = np.zeros(9, dtype=np.float64)
    values = [d[n] for n in names]
    if not all(math.isfinite(v) for v in values):
        cov[0] = -1.0
        values = [0.0] * len(names)
    return values, cov


def _enc_imu(c: StreamCodec, m: Any, t: float) -> Any:
    assert isinstance(m, Dmu)
    T = typestore().types
    d = _dmu_values(m)
    att, att_cov = _rep145(d, "roll", "pitch", "yaw")
    rate, rate_cov = _rep145(d, "roll_rate", "pitch_rate", "yaw_rate")
    acc, acc_cov = _rep145(d, "ax", "ay", "az")
    if acc_cov[0] == 0.0:
        acc[2] += GRAVITY  # a ROS IMU's z acceleration includes gravity (REP 145)
    q = _quaternion(*att)
    if att_cov[0] == -1.0:
        q = T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=0.0)  # REP 145's unknown
    return T["sensor_msgs/msg/Imu"](
        header=_header(t, m.header.frame_id or c.frame_id),
        orientation=q,
        orientation_covariance=att_cov,
        angular_velocity=_vector(*rate),
        angular_velocity_covariance=rate_cov,
        linear_acceleration=_vector(*acc),
        linear_acceleration_covariance=acc_cov,
    )


def encode_dmu_odometry(c: StreamCodec, m: Dmu, t: float) -> bytes:
    """The DMU's displacement and velocity as ``nav_msgs/Odometry`` (see the module's note)."""
    T = typestore().types
    d = _dmu_values(m)
    pose = T["geometry_msgs/msg/Pose"](
        position=T["geometry_msgs/msg/Point"](x=d["x"], y=d["y"], z=d["z"]),
        orientation=_quaternion(d["roll"], d["pitch"], d["yaw"]),
    )
    twist = T["geometry_msgs/msg/Twist"](
        linear=_vector(d["vx"], d["vy"], d["vz"]),
        angular=_vector(d["roll_rate"], d["pitch_rate"], d["yaw_rate"]),
    )
    ros = T["nav_msgs/msg/Odometry"](
        header=_header(t, m.header.frame_id or c.frame_id),
        child_frame_id=c.frame_id,
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=_covariance()),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=_covariance()),
    )
    return bytes(typestore().serialize_cdr(ros, DMU_ODOMETRY))


def decode_dmu_odometry(payload: bytes | memoryview) -> dict[str, float]:
    """Displacement and velocity from the DMU's ``nav_msgs/Odometry``."""
    try:
        ros = typestore().deserialize_cdr(bytes(payload), DMU_ODOMETRY)
    except Exception as exc:
        raise BadPayload(f"dmu odometry: not a {DMU_ODOMETRY} ({exc})") from None
    p, v = ros.pose.pose.position, ros.twist.twist.linear
    out = {"x": p.x, "y": p.y, "z": p.z, "vx": v.x, "vy": v.y, "vz": v.z}
    _finite("dmu odometry", *out.values())
    return out


def _enc_magnetic(c: StreamCodec, m: Any, t: float) -> Any:
    assert isinstance(m, Compass)
    # North in the sensor frame (x forward, y left): heading h clockwise from north puts north
    # h counter-clockwise from x; the field of the Earth's strength, as the export writes it.
    h = math.radians(float(m.heading_deg))
    field = _vector(FIELD_T * math.cos(h), FIELD_T * math.sin(h), 0.0)
    return typestore().types["sensor_msgs/msg/MagneticField"](
        header=_header(t, m.header.frame_id or c.frame_id),
        magnetic_field=field,
        magnetic_field_covariance=np.zeros(9, dtype=np.float64),
    )


def _enc_heading(c: StreamCodec, m: Any, t: float) -> Any:
    assert isinstance(m, Compass)
    return typestore().types["std_msgs/msg/Float64"](data=float(m.heading_deg))


def _enc_image(c: StreamCodec, m: Any, t: float) -> Any:
    assert isinstance(m, Image)
    data = np.ascontiguousarray(m.data, dtype=np.uint8)
    if data.ndim != 3 or data.shape[2] != 3:
        raise ImaError(f"an rgb8 frame is (H, W, 3), not {data.shape}")
    h, w, _ = data.shape
    return typestore().types["sensor_msgs/msg/Image"](
        header=_header(t, m.header.frame_id or c.frame_id),
        height=h,
        width=w,
        encoding="rgb8",
        is_bigendian=0,
        step=w * 3,
        data=data.reshape(-1),
    )


def _enc_compressed(c: StreamCodec, m: Any, t: float) -> Any:
    assert isinstance(m, CompressedImage)
    return typestore().types["sensor_msgs/msg/CompressedImage"](
        header=_header(t, m.header.frame_id or c.frame_id),
        format=m.format,
        data=np.ascontiguousarray(m.data, dtype=np.uint8).reshape(-1),
    )


def _enc_twist(c: StreamCodec, m: Any, t: float) -> Any:
    assert isinstance(m, Twist)
    return typestore().types[TWIST](linear=_vector(m.v, 0, 0), angular=_vector(0, 0, m.omega))


def _enc_twist_stamped(c: StreamCodec, m: Any, t: float) -> Any:
    return typestore().types[TWIST_STAMPED](
        header=_header(t, c.robot.base.frame_id), twist=_enc_twist(c, m, t)
    )


def _enc_pose(c: StreamCodec, m: Any, t: float) -> Any:
    assert isinstance(m, Pose2D)
    T = typestore().types
    pose = T["geometry_msgs/msg/Pose"](
        position=T["geometry_msgs/msg/Point"](x=float(m.x), y=float(m.y), z=0.0),
        orientation=_quaternion(0.0, 0.0, float(m.theta)),
    )
    return T[POSE](header=_header(t, m.header.frame_id or "world"), pose=pose)


# --- the live link's checks, on the import's reading (ROS -> framework) ------------------------


def _laser_ok(c: StreamCodec, r: Any, m: LaserScan) -> LaserScan:
    spec = c.sensor
    if spec is not None and len(m.ranges) != spec.beams:
        raise BadPayload(f"laser: {len(m.ranges)} ranges, the description has {spec.beams} beams")
    _finite("laser", m.angle_min, m.angle_max, m.angle_increment, m.range_min, m.range_max)
    return m


def _sonar_ok(c: StreamCodec, r: Any, cloud: SonarCloud) -> RangeArray:
    """The ring's sweep: the cloud's ranges, else its echo points measured from each mount."""
    spec = c.sensor
    n = len(spec.transducers) if spec is not None else len(cloud.points)
    if cloud.ranges is not None:
        ranges = cloud.ranges
    elif spec is not None and len(cloud.points) == n:
        ranges = cloud.ranges_from(spec.origins)
    else:
        raise BadPayload("sonar: a point cloud with neither a 'range' channel nor one point each")
    if len(ranges) != n:
        raise BadPayload(f"sonar: {len(ranges)} ranges, the description has {n} transducers")
    msg = RangeArray(
        header=cloud.header,
        range_min=spec.range_min if spec is not None else 0.0,
        range_max=spec.range_max if spec is not None else float(np.nanmax(ranges, initial=0)),
        field_of_view=math.radians(spec.cone_deg) if spec is not None else 0.0,
        ranges=ranges,
        angles=np.asarray(spec.angles if spec is not None else np.zeros(n), dtype=np.float32),
    )
    msg.header.frame_id = spec.frame_id if spec is not None else cloud.header.frame_id
    return msg


def _imu_ok(c: StreamCodec, r: Any, m: Dmu) -> Dmu:
    """What the Imu gives must be finite; what it marks unknown (REP 145) is NaN already."""
    for cov, name, axes in (
        ("orientation_covariance", "orientation", "xyzw"),
        ("angular_velocity_covariance", "angular_velocity", "xyz"),
        ("linear_acceleration_covariance", "linear_acceleration", "xyz"),
    ):
        if not rep145_unknown(r, cov):
            _finite("dmu", *(float(getattr(getattr(r, name), k)) for k in axes))
    return m


def _magnetic_ok(c: StreamCodec, r: Any, m: Compass) -> Compass:
    f = r.magnetic_field
    _finite("compass", f.x, f.y)
    if f.x == 0.0 and f.y == 0.0:
        raise BadPayload("compass: a magnetic field with no horizontal component")
    return m


def _image_ok(c: StreamCodec, r: Any, m: Image) -> Image:
    """A frame of the description's size, in rgb8: the graph's camera consumers take rgb8."""
    from ima.recording.images import image_rgb

    spec, (h, w) = c.sensor, m.data.shape[:2]
    if spec is not None and (h, w) != (spec.height, spec.width):
        raise BadPayload(f"camera: a {w}x{h} frame, the description has {spec.width}x{spec.height}")
    return m if m.encoding == "rgb8" else Image(header=m.header, data=image_rgb(m))


def _finite_ok(*fields: str) -> Any:
    def check(c: StreamCodec, r: Any, m: Message) -> Message:
        _finite(c.stream, *(getattr(m, f) for f in fields))
        return m

    return check


def _as_read(c: StreamCodec, r: Any, m: Message) -> Message:
    return m


_ENCODERS: dict[tuple[str, str], Any] = {
    ("laser", "sensor_msgs/msg/LaserScan"): _enc_laser,
    ("sonar", "sensor_msgs/msg/PointCloud"): _enc_sonar,
    ("odom", "nav_msgs/msg/Odometry"): _enc_odom,
    ("dmu", "sensor_msgs/msg/Imu"): _enc_imu,
    ("compass", "sensor_msgs/msg/MagneticField"): _enc_magnetic,
    ("compass", "std_msgs/msg/Float64"): _enc_heading,
    ("camera", "sensor_msgs/msg/Image"): _enc_image,
    ("camera", "sensor_msgs/msg/CompressedImage"): _enc_compressed,
    ("twist", TWIST): _enc_twist,
    ("twist", TWIST_STAMPED): _enc_twist_stamped,
    ("pose", POSE): _enc_pose,
}
#: (stream kind, ROS type) -> the link's check of the import's reading: every carried type
_CHECKS: dict[tuple[str, str], Any] = {
    ("laser", "sensor_msgs/msg/LaserScan"): _laser_ok,
    ("sonar", "sensor_msgs/msg/PointCloud"): _sonar_ok,
    ("odom", "nav_msgs/msg/Odometry"): _finite_ok("x", "y", "theta", "v", "omega"),
    ("dmu", "sensor_msgs/msg/Imu"): _imu_ok,
    ("compass", "sensor_msgs/msg/MagneticField"): _magnetic_ok,
    ("compass", "std_msgs/msg/Float64"): _finite_ok("heading_deg"),
    ("camera", "sensor_msgs/msg/Image"): _image_ok,
    ("camera", "sensor_msgs/msg/CompressedImage"): _as_read,
    ("twist", TWIST): _finite_ok("v", "omega"),
    ("twist", TWIST_STAMPED): _finite_ok("v", "omega"),
    ("pose", POSE): _finite_ok("x", "y", "theta"),
}
