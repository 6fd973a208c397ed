"""ROS 2 and Foxglove messages to ima messages and back, one function per message type.

Reading works on any object with the message's fields as attributes: a ``rosbags`` CDR
message, a Foxglove protobuf message, or a JSON object (wrapped by :func:`as_object`), so one
converter serves every encoding. Stamps: the header's, else the log time (a zero stamp is no
stamp). Planar only: a yaw from each quaternion, the forward speed and the turn rate of each
twist.

* ``geometry_msgs/msg/Twist`` / ``TwistStamped`` -> :class:`~ima.messages.Twist`;
* ``nav_msgs/msg/Odometry``, ``foxglove.Odometry`` -> :class:`~ima.messages.Odometry` (or the
  ground truth's :class:`~ima.messages.Pose2D`); ``geometry_msgs/msg/PoseStamped``,
  ``PoseWithCovarianceStamped`` (nav2's ``/amcl_pose``) and ``foxglove.PoseInFrame`` -> a pose
  (in ``world``, the ground truth's frame, when its header names none);
* ``sensor_msgs/msg/LaserScan``, ``foxglove.LaserScan`` -> :class:`~ima.messages.LaserScan`
  (REP 117: +inf, no return, and NaN, an erroneous reading, kept as they are, as the
  consumers read them; -inf, an object too close, read as ``range_min``: as near as the sensor
  tells);
* ``sensor_msgs/msg/Imu`` -> :class:`~ima.messages.Dmu` (attitude, rates, acceleration; the
  components an IMU message has not, or marks unknown (REP 145), are NaN; gravity, which a ROS
  IMU's z acceleration includes, taken off, as ima's DMU has it);
* ``sensor_msgs/msg/MagneticField`` -> :class:`~ima.messages.Compass`: the heading of magnetic
  north in the body's x-y plane, degrees clockwise from it;
* ``sensor_msgs/msg/Range`` -> one transducer's reading (:class:`RangeReading`), grouped into
  sweeps by the importer;
* ``sensor_msgs/msg/Image``, ``CompressedImage``, ``foxglove.RawImage``,
  ``foxglove.CompressedImage`` -> :class:`~ima.messages.Image` / ``CompressedImage`` (a raw
  image in any encoding of :data:`~ima.recording.schemas.RAW_CHANNELS`; a compressed one whose
  format names jpeg or png, as image_transport's ``"rgb8; jpeg compressed bgr8"`` does).

The live link (:mod:`ima.recording.ros2_codec`) reads through these same functions and adds
only its own checks against the robot description; the rosbag2 export and the live link write
through that module's encoders, with :data:`FIELD_T` for a compass's field.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ima.errors import ImaError
from ima.geometry import wrap_degrees
from ima.messages import (
    DMU_COMPONENTS,
    Compass,
    CompressedImage,
    Dmu,
    Header,
    Image,
    LaserScan,
    Message,
    Odometry,
    Pose2D,
    Twist,
)
from ima.recording.schemas import raw_pixels

FIELD_T = 5e-5  # T: a magnetic field of the Earth's strength, for every compass written out
GRAVITY = 9.80665  # m/s^2: in a ROS IMU's z acceleration (REP 145), not in ima's DMU


class _Obj:
    """Attribute access on a decoded JSON object, for the converters."""

    __slots__ = ("_d",)

    def __init__(self, d: dict[str, Any]) -> None:
        self._d = d

    def __getattr__(self, name: str) -> Any:
        try:
            v = self._d[name]
        except KeyError:
            raise AttributeError(name) from None
        return _Obj(v) if isinstance(v, dict) else v


def as_object(value: Any) -> Any:
    return _Obj(value) if isinstance(value, dict) else value


def ros_name(schema: str) -> str:
    """``pkg/Type``, ``pkg/msg/Type`` or ``pkg.msg.Type`` as ``pkg/msg/Type``; Foxglove and
    ima names (``foxglove.LaserScan``) as they are."""
    if schema.startswith(("foxglove.", "ima.")):
        return schema
    parts = schema.replace(".", "/").split("/")
    if len(parts) == 2:
        return f"{parts[0]}/msg/{parts[1]}"
    return "/".join(parts)


def _get(obj: Any, *path: str, default: Any = None) -> Any:
    for name in path:
        obj = getattr(obj, name, None)
        if obj is None:
            return default
    return obj


def stamp_of(obj: Any, log_time: float) -> float:
    """A message's stamp (s): its header's, a Foxglove ``timestamp``, else the log time."""
    t = _get(obj, "header", "stamp")
    if t is None:
        t = _get(obj, "timestamp")
    if t is None:
        return log_time
    sec = getattr(t, "sec", None)
    if sec is None:
        sec = getattr(t, "seconds", 0)
    nsec = getattr(t, "nanosec", None)
    if nsec is None:
        nsec = getattr(t, "nsec", None)
    if nsec is None:
        nsec = getattr(t, "nanos", 0)
    s = int(sec or 0) + int(nsec or 0) * 1e-9
    return s if s > 0 else log_time


def frame_of(obj: Any) -> str:
    f = _get(obj, "header", "frame_id")
    if f is None:
        f = _get(obj, "frame_id", default="")
    return str(f)


def yaw_of(q: Any) -> float:
    """The yaw of a quaternion (x, y, z, w)."""
    x, y, z, w = (float(getattr(q, k, 0.0) or 0.0) for k in ("x", "y", "z", "w"))
    if x == y == z == w == 0.0:
        return 0.0
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def euler_of(q: Any) -> tuple[float, float, float]:
    """(roll, pitch, yaw) of a quaternion."""
    x, y, z, w = (float(getattr(q, k, 0.0) or 0.0) for k in ("x", "y", "z", "w"))
    if x == y == z == w == 0.0:
        return (0.0, 0.0, 0.0)
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    return roll, pitch, yaw_of(q)


def _header(obj: Any, log_time: float) -> Header:
    return Header(stamp=stamp_of(obj, log_time), frame_id=frame_of(obj))


@dataclass(frozen=True)
class RangeReading:
    """One transducer's ``sensor_msgs/msg/Range``: its frame says which."""

    header: Header
    range: float
    min_range: float
    max_range: float
    field_of_view: float


@dataclass(frozen=True)
class SonarCloud:
    """One sweep of a sonar ring as a ``sensor_msgs/msg/PointCloud`` (ROSARIA's): an echo point
    per transducer, in transducer order, and the ranges themselves where its ``range`` channel
    has them. Read the same by the live link and the import."""

    header: Header
    points: np.ndarray  # (n, 2): each echo's x, y in the cloud's frame
    ranges: np.ndarray | None  # (n,) float32, from the ``range`` channel

    def ranges_from(self, origins: np.ndarray) -> np.ndarray:
        """The ranges: the channel's, else each echo point's distance from its transducer.

        Args:
            origins: (n, 2) the transducers' positions in the cloud's frame.

        Returns:
            (n,) float32 ranges, m.

        Raises:
            ImaError: for a cloud with no ``range`` channel and not one point per transducer.
        """
        if self.ranges is not None:
            return self.ranges
        if len(self.points) != len(origins):
            raise ImaError(
                f"a sonar point cloud of {len(self.points)} points and no 'range' channel, "
                f"for {len(origins)} transducers"
            )
        out: np.ndarray = np.hypot(*(self.points - origins).T).astype(np.float32)
        return out


def sonar_cloud(obj: Any, log_time: float = 0.0) -> SonarCloud:
    """A ``sensor_msgs/msg/PointCloud`` of a sonar ring (any object with its fields)."""
    channels = _get(obj, "channels", default=None) or []
    channel = next((ch for ch in channels if _get(ch, "name") == "range"), None)
    points = [(float(p.x), float(p.y)) for p in (_get(obj, "points", default=None) or [])]
    ranges = None
    if channel is not None:
        ranges = np.asarray(_get(channel, "values", default=[]), dtype=np.float32)
    return SonarCloud(
        _header(obj, log_time), np.asarray(points, dtype=float).reshape(-1, 2), ranges
    )


def _twist(obj: Any, log_time: float) -> Twist:
    t = getattr(obj, "twist", None)
    inner = t if t is not None and hasattr(t, "linear") else obj
    return Twist(
        header=_header(obj, log_time),
        v=float(_get(inner, "linear", "x", default=0.0)),
        omega=float(_get(inner, "angular", "z", default=0.0)),
    )


def _odometry(obj: Any, log_time: float) -> Odometry:
    pose = _get(obj, "pose", "pose")
    twist = _get(obj, "twist", "twist")
    return Odometry(
        header=_header(obj, log_time),
        x=float(_get(pose, "position", "x", default=0.0)),
        y=float(_get(pose, "position", "y", default=0.0)),
        theta=yaw_of(_get(pose, "orientation")),
        v=float(_get(twist, "linear", "x", default=0.0)),
        omega=float(_get(twist, "angular", "z", default=0.0)),
    )


def _pose_stamped(obj: Any, log_time: float) -> Pose2D:
    pose = getattr(obj, "pose", None)
    if pose is not None and hasattr(pose, "pose"):  # nav_msgs/Odometry: pose.pose
        pose = pose.pose
    header = _header(obj, log_time)
    header.frame_id = header.frame_id or "world"  # a ground truth names no frame: the world's
    return Pose2D(
        header=header,
        x=float(_get(pose, "position", "x", default=0.0)),
        y=float(_get(pose, "position", "y", default=0.0)),
        theta=yaw_of(_get(pose, "orientation")),
    )


def _foxglove_odometry(obj: Any, log_time: float) -> Odometry:
    pose = getattr(obj, "pose", None)
    return Odometry(
        header=_header(obj, log_time),
        x=float(_get(pose, "position", "x", default=0.0)),
        y=float(_get(pose, "position", "y", default=0.0)),
        theta=yaw_of(_get(pose, "orientation")),
        v=float(_get(obj, "linear_velocity", "x", default=0.0)),
        omega=float(_get(obj, "angular_velocity", "z", default=0.0)),
    )


def _pose_as_odometry(obj: Any, log_time: float) -> Odometry:
    p = _pose_stamped(obj, log_time)
    return Odometry(header=_header(obj, log_time), x=p.x, y=p.y, theta=p.theta)


def _odometry_as_pose(obj: Any, log_time: float) -> Pose2D:
    o = _odometry(obj, log_time)
    return Pose2D(header=o.header, x=o.x, y=o.y, theta=o.theta)


def _ranges(value: Any) -> np.ndarray:
    return np.asarray(value if value is not None else [], dtype=np.float32).reshape(-1)


def rep117(ranges: np.ndarray, range_min: float) -> np.ndarray:
    """A scan's ranges as the framework holds them (REP 117): +inf (nothing returned) and NaN
    (an erroneous reading) as they are; -inf (an object too close to measure) as ``range_min``.

    Args:
        ranges: the message's ranges.
        range_min: the message's minimum range.

    Returns:
        The ranges, float32, -inf replaced.
    """
    out = np.asarray(ranges, dtype=np.float32).reshape(-1)
    too_close = out == -np.inf
    if too_close.any():
        out = out.copy()
        out[too_close] = np.float32(range_min if math.isfinite(range_min) else 0.0)
    return out


def _laser(obj: Any, log_time: float) -> LaserScan:
    range_min = float(getattr(obj, "range_min", 0.0) or 0.0)
    return LaserScan(
        header=_header(obj, log_time),
        angle_min=float(obj.angle_min),
        angle_max=float(obj.angle_max),
        angle_increment=float(obj.angle_increment),
        range_min=range_min,
        range_max=float(getattr(obj, "range_max", 0.0) or 0.0),
        ranges=rep117(_ranges(getattr(obj, "ranges", None)), range_min),
    )


def _foxglove_laser(obj: Any, log_time: float) -> LaserScan:
    ranges = _ranges(getattr(obj, "ranges", None))
    start, end = float(obj.start_angle), float(obj.end_angle)
    step = (end - start) / (len(ranges) - 1) if len(ranges) > 1 else 0.0
    finite = ranges[np.isfinite(ranges)]
    return LaserScan(
        header=_header(obj, log_time),
        angle_min=start,
        angle_max=end,
        angle_increment=step,
        range_min=0.0,
        range_max=float(finite.max()) if finite.size else 0.0,
        ranges=rep117(ranges, 0.0),
    )


_IMU = {c: i for i, c in enumerate(DMU_COMPONENTS)}


def rep145_unknown(obj: Any, covariance: str) -> bool:
    """REP 145: a covariance whose first element is -1 marks the quantity not measured."""
    cov = getattr(obj, covariance, None)
    if cov is None:
        return False
    try:
        return len(cov) > 0 and float(cov[0]) == -1.0
    except (TypeError, ValueError):
        return False


def _imu(obj: Any, log_time: float) -> Dmu:
    """An IMU reading; what the unit marks unknown (REP 145), and an orientation that is no
    rotation (an all-zero quaternion), is NaN: absent, not zero."""
    values = np.full(len(DMU_COMPONENTS), np.nan)
    got: dict[str, Any] = {}
    q = _get(obj, "orientation")
    no_rotation = q is None or all(float(getattr(q, k, 0.0) or 0.0) == 0.0 for k in "xyzw")
    if not (rep145_unknown(obj, "orientation_covariance") or no_rotation):
        got["roll"], got["pitch"], got["yaw"] = euler_of(q)
    if not rep145_unknown(obj, "angular_velocity_covariance"):
        got["roll_rate"] = _get(obj, "angular_velocity", "x", default=0.0)
        got["pitch_rate"] = _get(obj, "angular_velocity", "y", default=0.0)
        got["yaw_rate"] = _get(obj, "angular_velocity", "z", default=0.0)
    if not rep145_unknown(obj, "linear_acceleration_covariance"):
        got["ax"] = _get(obj, "linear_acceleration", "x", default=0.0)
        got["ay"] = _get(obj, "linear_acceleration", "y", default=0.0)
        got["az"] = float(_get(obj, "linear_acceleration", "z", default=0.0)) - GRAVITY
    for name, value in got.items():
        values[_IMU[name]] = float(value)
    return Dmu(header=_header(obj, log_time), values=values)


def _compass(obj: Any, log_time: float) -> Compass:
    mx = float(_get(obj, "magnetic_field", "x", default=0.0))
    my = float(_get(obj, "magnetic_field", "y", default=0.0))
    heading = float(wrap_degrees(math.degrees(math.atan2(my, mx))))  # [0, 360), never 360
    return Compass(header=_header(obj, log_time), heading_deg=heading)


def _heading(obj: Any, log_time: float) -> Compass:
    """A ``std_msgs/msg/Float64`` compass: the heading itself, degrees clockwise from north."""
    return Compass(header=_header(obj, log_time), heading_deg=float(wrap_degrees(float(obj.data))))


def _range(obj: Any, log_time: float) -> RangeReading:
    return RangeReading(
        header=_header(obj, log_time),
        range=float(obj.range),
        min_range=float(getattr(obj, "min_range", 0.0) or 0.0),
        max_range=float(getattr(obj, "max_range", 0.0) or 0.0),
        field_of_view=float(getattr(obj, "field_of_view", 0.0) or 0.0),
    )


def _bytes(value: Any) -> np.ndarray:
    if isinstance(value, str):  # JSON: base64
        import base64

        value = base64.b64decode(value)
    return np.frombuffer(bytes(value) if not isinstance(value, np.ndarray) else value, np.uint8)


def _raw_image(obj: Any, log_time: float) -> Image:
    enc = str(obj.encoding)
    data = raw_pixels(
        _bytes(obj.data), int(obj.width), int(obj.height), int(getattr(obj, "step", 0)), enc
    )
    return Image(header=_header(obj, log_time), encoding=enc, data=data)


def _compressed(obj: Any, log_time: float) -> CompressedImage:
    fmt = str(getattr(obj, "format", "jpeg") or "jpeg").lower()
    if not any(k in fmt for k in ("jpeg", "jpg", "png")):
        raise ImaError(
            f"compressed image format '{fmt}' is not read",
            hint="jpeg and png are (image_transport's compressed, not theora or compressedDepth)",
        )
    return CompressedImage(
        header=_header(obj, log_time),
        format="png" if "png" in fmt else "jpeg",
        data=_bytes(obj.data).copy(),
    )


Convert = Callable[[Any, float], Any]

#: (stream, message type) -> converter: which types each stream can be read from
READERS: dict[str, dict[str, Convert]] = {
    "cmd": {
        "geometry_msgs/msg/Twist": _twist,
        "geometry_msgs/msg/TwistStamped": _twist,
    },
    "odom": {
        "nav_msgs/msg/Odometry": _odometry,
        "foxglove.Odometry": _foxglove_odometry,
        "geometry_msgs/msg/PoseStamped": _pose_as_odometry,
        "geometry_msgs/msg/PoseWithCovarianceStamped": _pose_as_odometry,
        "foxglove.PoseInFrame": _pose_as_odometry,
    },
    "pose": {
        "geometry_msgs/msg/PoseStamped": _pose_stamped,
        "geometry_msgs/msg/PoseWithCovarianceStamped": _pose_stamped,
        "nav_msgs/msg/Odometry": _odometry_as_pose,
        "foxglove.Odometry": _foxglove_odometry,
        "foxglove.PoseInFrame": _pose_stamped,
    },
    "laser": {"sensor_msgs/msg/LaserScan": _laser, "foxglove.LaserScan": _foxglove_laser},
    "dmu": {"sensor_msgs/msg/Imu": _imu},
    "compass": {"sensor_msgs/msg/MagneticField": _compass, "std_msgs/msg/Float64": _heading},
    "sonar": {"sensor_msgs/msg/Range": _range, "sensor_msgs/msg/PointCloud": sonar_cloud},
    "camera": {
        "sensor_msgs/msg/Image": _raw_image,
        "sensor_msgs/msg/CompressedImage": _compressed,
        "foxglove.RawImage": _raw_image,
        "foxglove.CompressedImage": _compressed,
    },
}
READERS["teleop"] = READERS["cmd"]


def reader_for(stream: str, msgtype: str) -> Convert:
    """The converter of ``msgtype`` for ``stream``; an error naming what it could be."""
    table = READERS.get(stream, {})
    fn = table.get(ros_name(msgtype))
    if fn is None:
        raise ImaError(
            f"a '{stream}' stream cannot be read from {msgtype}",
            hint=f"{stream} is read from {', '.join(table) or 'nothing'}",
        )
    return fn


def to_ima(
    stream: str, msgtype: str, obj: Any, log_time: float
) -> Message | RangeReading | SonarCloud:
    out: Message | RangeReading | SonarCloud = reader_for(stream, msgtype)(as_object(obj), log_time)
    return out
