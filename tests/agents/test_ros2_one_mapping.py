"""One reading of each ROS 2 message type: the live link's decoder gives what the import's
converter gives, for messages written by rosbags' own typestore (not the project's encoder),
and the rules the two once disagreed on (REP 117 ranges, REP 145 unknowns, the compass's
field strength, frames, image formats) are one."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from behaviors.perception import Perception
from ima.config import to_plain
from ima.errors import ImaError
from ima.messages import DMU_COMPONENTS, Compass, Dmu, Header, Image, LaserScan, RangeArray
from ima.recording import RecordingWriter
from ima.recording.images import image_rgb
from ima.recording.ros2_codec import _CHECKS, _ENCODERS, BadPayload, codec
from ima.recording.ros_messages import FIELD_T, GRAVITY, SonarCloud, to_ima
from ima.recording.rosbag2 import export_rosbag2
from ima.robot import load_robot

ROBOT = load_robot("scooter")
TS = get_typestore(Stores.ROS2_HUMBLE)  # rosbags' own, not the codec's
T = TS.types

finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False)
unit = st.floats(min_value=-1.0, max_value=1.0, allow_nan=False)
# a range: any float32 a sensor may send, REP 117's +inf, -inf and NaN among them
rng_value = st.one_of(
    st.floats(min_value=0.0, max_value=100.0, width=32),
    st.sampled_from([math.inf, -math.inf, math.nan]),
)


def _header(d, frames=("", "laser", "base_link")):
    stamp = T["builtin_interfaces/msg/Time"](
        sec=d.draw(st.integers(0, 2**31 - 1)), nanosec=d.draw(st.integers(0, 999_999_999))
    )
    return T["std_msgs/msg/Header"](stamp=stamp, frame_id=d.draw(st.sampled_from(frames)))


def _hdr(sec, frame):
    stamp = T["builtin_interfaces/msg/Time"](sec=sec, nanosec=0)
    return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame)


def _v3(x, y, z):
    return T["geometry_msgs/msg/Vector3"](x=x, y=y, z=z)


def _vec(d, values=finite):
    return T["geometry_msgs/msg/Vector3"](x=d.draw(values), y=d.draw(values), z=d.draw(values))


def _quat(d):
    if d.draw(st.booleans()):
        return T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=0.0)  # no rotation
    return T["geometry_msgs/msg/Quaternion"](
        x=d.draw(unit), y=d.draw(unit), z=d.draw(unit), w=d.draw(unit)
    )


def _pose(d):
    point = T["geometry_msgs/msg/Point"](x=d.draw(finite), y=d.draw(finite), z=d.draw(finite))
    return T["geometry_msgs/msg/Pose"](position=point, orientation=_quat(d))


def _laser(d):
    ranges = d.draw(st.lists(rng_value, min_size=181, max_size=181))
    return T["sensor_msgs/msg/LaserScan"](
        header=_header(d),
        angle_min=d.draw(finite),
        angle_max=d.draw(finite),
        angle_increment=d.draw(finite),
        time_increment=0.0,
        scan_time=0.1,
        range_min=d.draw(st.floats(0.0, 1.0)),
        range_max=d.draw(st.floats(0.0, 100.0)),
        ranges=np.asarray(ranges, np.float32),
        intensities=np.zeros(0, np.float32),
    )


def _sonar(d):
    n = len(ROBOT.sensors.sonar.transducers)
    coord = st.floats(-50.0, 50.0)
    points = [
        T["geometry_msgs/msg/Point32"](x=d.draw(coord), y=d.draw(coord), z=0.0) for _ in range(n)
    ]
    channels = []
    if d.draw(st.booleans()):
        values = np.asarray(d.draw(st.lists(rng_value, min_size=n, max_size=n)), np.float32)
        channels.append(T["sensor_msgs/msg/ChannelFloat32"](name="range", values=values))
    return T["sensor_msgs/msg/PointCloud"](header=_header(d), points=points, channels=channels)


def _odom(d):
    cov = np.zeros(36)
    twist = T["geometry_msgs/msg/Twist"](linear=_vec(d), angular=_vec(d))
    return T["nav_msgs/msg/Odometry"](
        header=_header(d),
        child_frame_id="base_link",
        pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=_pose(d), covariance=cov),
        twist=T["geometry_msgs/msg/TwistWithCovariance"](twist=twist, covariance=cov),
    )


def _cov(d):
    cov = np.zeros(9)
    cov[0] = -1.0 if d.draw(st.booleans()) else d.draw(st.floats(0.0, 1.0))  # REP 145's unknown
    return cov


def _imu(d):
    return T["sensor_msgs/msg/Imu"](
        header=_header(d),
        orientation=_quat(d),
        orientation_covariance=_cov(d),
        angular_velocity=_vec(d),
        angular_velocity_covariance=_cov(d),
        linear_acceleration=_vec(d),
        linear_acceleration_covariance=_cov(d),
    )


def _magnetic(d):
    f = st.floats(-1e-3, 1e-3).filter(lambda v: v != 0.0)
    return T["sensor_msgs/msg/MagneticField"](
        header=_header(d), magnetic_field=_vec(d, f), magnetic_field_covariance=np.zeros(9)
    )


def _heading(d):
    return T["std_msgs/msg/Float64"](data=d.draw(st.floats(-1e4, 1e4)))


def _image(d):
    enc, ch = d.draw(st.sampled_from([("rgb8", 3), ("bgr8", 3), ("rgba8", 4), ("mono8", 1)]))
    w, h = ROBOT.sensors.camera.width, ROBOT.sensors.camera.height
    step = w * ch + d.draw(st.sampled_from([0, 4]))  # rows padded, as some drivers send them
    data = np.random.default_rng(d.draw(st.integers(0, 2**32 - 1))).integers(0, 256, step * h)
    return T["sensor_msgs/msg/Image"](
        header=_header(d),
        height=h,
        width=w,
        encoding=enc,
        is_bigendian=0,
        step=step,
        data=data.astype(np.uint8),
    )


def _compressed(d):
    fmt = d.draw(
        st.sampled_from(
            ["jpeg", "png", "JPEG", "rgb8; jpeg compressed bgr8", "bgr8; png compressed bgr8"]
        )
    )
    data = np.frombuffer(d.draw(st.binary(max_size=64)), np.uint8)
    return T["sensor_msgs/msg/CompressedImage"](header=_header(d), format=fmt, data=data)


def _twist(d):
    return T["geometry_msgs/msg/Twist"](linear=_vec(d), angular=_vec(d))


def _twist_stamped(d):
    return T["geometry_msgs/msg/TwistStamped"](header=_header(d), twist=_twist(d))


def _pose_stamped(d):
    return T["geometry_msgs/msg/PoseStamped"](
        header=_header(d, ("", "world", "map")), pose=_pose(d)
    )


#: every (stream kind, ROS type) the live link carries, written by rosbags' typestore
BUILDERS = {
    ("laser", "sensor_msgs/msg/LaserScan"): _laser,
    ("sonar", "sensor_msgs/msg/PointCloud"): _sonar,
    ("odom", "nav_msgs/msg/Odometry"): _odom,
    ("dmu", "sensor_msgs/msg/Imu"): _imu,
    ("compass", "sensor_msgs/msg/MagneticField"): _magnetic,
    ("compass", "std_msgs/msg/Float64"): _heading,
    ("camera", "sensor_msgs/msg/Image"): _image,
    ("camera", "sensor_msgs/msg/CompressedImage"): _compressed,
    ("twist", "geometry_msgs/msg/Twist"): _twist,
    ("twist", "geometry_msgs/msg/TwistStamped"): _twist_stamped,
    ("pose", "geometry_msgs/msg/PoseStamped"): _pose_stamped,
}


def _same(a, b, where=""):
    """Field by field, NaN equal to NaN, arrays element by element."""
    assert type(a) is type(b), where
    if dataclasses.is_dataclass(a):
        for f in dataclasses.fields(a):
            _same(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif isinstance(a, np.ndarray):
        assert a.dtype == b.dtype, where
        np.testing.assert_array_equal(a, b, err_msg=where)
    elif isinstance(a, float) and math.isnan(a):
        assert math.isnan(b), where
    else:
        assert a == b, where


def _as_the_link_hands_it(stream: str, imported):
    """What the import's reading is on the link: a cloud as the ring's sweep, a frame rgb8."""
    if isinstance(imported, SonarCloud):
        spec = ROBOT.sensors.sonar
        ranges = imported.ranges
        if ranges is None:
            ranges = imported.ranges_from(spec.origins)
        header = Header(stamp=imported.header.stamp, frame_id=spec.frame_id)
        return RangeArray(
            header=header,
            range_min=spec.range_min,
            range_max=spec.range_max,
            field_of_view=math.radians(spec.cone_deg),
            ranges=ranges,
            angles=np.asarray(spec.angles, np.float32),
        )
    if isinstance(imported, Image) and imported.encoding != "rgb8":
        return Image(header=imported.header, data=image_rgb(imported))
    return imported


def test_every_carried_type_has_a_reading_and_is_in_the_property():
    assert set(_CHECKS) == set(_ENCODERS) == set(BUILDERS)


@pytest.mark.parametrize("kind, ros_type", sorted(BUILDERS))
@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_the_live_reading_is_the_imports(kind, ros_type, data):
    stream = "cmd" if kind == "twist" else kind
    ros = BUILDERS[kind, ros_type](data)
    payload = TS.serialize_cdr(ros, ros_type)
    imported = to_ima(stream, ros_type, TS.deserialize_cdr(payload, ros_type), 0.0)
    try:
        live = codec(ROBOT, stream, ros_type).decode(payload)
    except BadPayload as exc:  # only the link's own checks may refuse what the import reads
        assert str(exc).startswith(f"{stream}: "), exc
        assert (
            "non-finite" in str(exc)
            or "description" in str(exc)
            or "neither a 'range' channel" in str(exc)
        ), exc
        return
    _same(live, _as_the_link_hands_it(stream, imported), stream)


def _scan(ranges, range_min=0.1, range_max=8.0):
    return T["sensor_msgs/msg/LaserScan"](
        header=_hdr(5, "laser"),
        angle_min=-math.pi / 2,
        angle_max=math.pi / 2,
        angle_increment=math.pi / 180,
        time_increment=0.0,
        scan_time=0.1,
        range_min=range_min,
        range_max=range_max,
        ranges=np.asarray(ranges, np.float32),
        intensities=np.zeros(0, np.float32),
    )


def test_rep117_ranges_read_alike_and_as_perception_reads_them():
    ranges = np.full(181, 2.0, np.float32)
    ranges[:3] = [math.inf, -math.inf, math.nan]  # no return, too close, erroneous
    ros = _scan(ranges)
    payload = TS.serialize_cdr(ros, "sensor_msgs/msg/LaserScan")
    live = codec(ROBOT, "laser").decode(payload)
    imported = to_ima("laser", "sensor_msgs/msg/LaserScan", ros, 0.0)
    for scan in (live, imported):
        assert isinstance(scan, LaserScan)
        assert scan.ranges[0] == np.inf and scan.ranges[1] == np.float32(0.1)
        assert math.isnan(scan.ranges[2]) and (scan.ranges[3:] == 2.0).all()
    points = Perception.from_messages(scan=live).laser_points()
    assert len(points) == 180  # the +inf beam saw nothing: no echo
    near = np.hypot(*points[:2].T)
    assert near[0] == pytest.approx(0.1)  # too close: an obstacle at the minimum range
    assert near[1] == pytest.approx(0.1)  # erroneous: as near as can be, to be safe


def test_rep117_no_return_is_written_inf_by_the_link_and_read_back_inf():
    c = codec(ROBOT, "laser")
    ranges = np.full(181, 3.0, np.float32)
    ranges[10:20] = 8.0  # the simulator's no return: range_max
    scan = LaserScan(
        angle_min=-math.pi / 2,
        angle_max=math.pi / 2,
        angle_increment=math.pi / 180,
        range_max=8.0,
        ranges=ranges,
    )
    written = TS.deserialize_cdr(c.encode(scan), "sensor_msgs/msg/LaserScan")
    assert np.isposinf(written.ranges[10:20]).all() and (written.ranges[20:] == 3.0).all()
    back = c.decode(c.encode(scan))
    assert isinstance(back, LaserScan) and np.isposinf(back.ranges[10:20]).all()


def test_the_compass_field_is_one_strength_on_the_link_and_in_the_export(tmp_path):
    c = codec(ROBOT, "compass", "sensor_msgs/msg/MagneticField")
    f = c.to_ros(Compass(heading_deg=30.0)).magnetic_field
    assert math.hypot(f.x, f.y) == pytest.approx(FIELD_T) and FIELD_T == 5e-5
    trial = tmp_path / "trial_000.mcap"
    meta = {"robot": "scooter", "robot_description": to_plain(ROBOT), "trial": 0}
    topics = ROBOT.topics
    values = np.linspace(0.1, 0.9, len(DMU_COMPONENTS))
    values[DMU_COMPONENTS.index("pitch_rate")] = math.nan  # the unit does not measure it
    with RecordingWriter(trial, meta, epoch=1_700_000_000.0) as w:
        w.write(
            topics["compass"],
            Compass(header=Header(stamp=0.5, frame_id="compass"), heading_deg=30.0),
        )
        w.write(topics["dmu"], Dmu(header=Header(stamp=0.5, frame_id="dmu"), values=values))
    bag = export_rosbag2(trial, tmp_path / "bag", storage="sqlite3")
    with Reader(bag) as r:
        got = {c.topic: (c.msgtype, raw) for c, _, raw in r.messages()}
    msgtype, raw = got[topics["compass"]]
    field = TS.deserialize_cdr(raw, msgtype).magnetic_field
    assert math.hypot(field.x, field.y) == pytest.approx(FIELD_T)
    assert codec(ROBOT, "compass").decode(raw).heading_deg == pytest.approx(30.0)
    # the export's IMU: the unmeasured rates marked unknown (REP 145), read back NaN by both
    msgtype, raw = got[topics["dmu"]]
    imu = TS.deserialize_cdr(raw, msgtype)
    assert imu.angular_velocity_covariance[0] == -1.0 and imu.orientation_covariance[0] == 0.0
    assert imu.linear_acceleration.z == pytest.approx(values[DMU_COMPONENTS.index("az")] + GRAVITY)
    live, imported = codec(ROBOT, "dmu").decode(raw), to_ima("dmu", msgtype, imu, 0.0)
    _same(live, imported)
    rates = [DMU_COMPONENTS.index(n) for n in ("roll_rate", "pitch_rate", "yaw_rate")]
    assert np.isnan(live.values[rates]).all()
    roll = DMU_COMPONENTS.index("roll")
    assert live.values[roll] == pytest.approx(values[roll], abs=1e-9)


def _imu_msg(orientation_cov=0.0, rates_cov=0.0, rate=0.5, q=(0.0, 0.0, 0.0, 1.0)):
    cov = [np.zeros(9), np.zeros(9)]
    cov[0][0], cov[1][0] = orientation_cov, rates_cov
    x, y, z, w = q
    return T["sensor_msgs/msg/Imu"](
        header=_hdr(1, "dmu"),
        orientation=T["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w),
        orientation_covariance=cov[0],
        angular_velocity=_v3(rate, rate, rate),
        angular_velocity_covariance=cov[1],
        linear_acceleration=_v3(0.0, 0.0, GRAVITY),
        linear_acceleration_covariance=np.zeros(9),
    )


def test_rep145_unknowns_are_nan_on_the_link_as_in_the_import():
    c = codec(ROBOT, "dmu")
    i = {n: DMU_COMPONENTS.index(n) for n in DMU_COMPONENTS}
    cases = [
        _imu_msg(rates_cov=-1.0, rate=5.0),
        _imu_msg(orientation_cov=-1.0, q=(0.3, 0.1, 0.2, 0.9)),
        _imu_msg(q=(0.0, 0.0, 0.0, 0.0)),
    ]
    for ros in cases:
        raw = TS.serialize_cdr(ros, "sensor_msgs/msg/Imu")
        live, imported = c.decode(raw), to_ima("dmu", "sensor_msgs/msg/Imu", ros, 0.0)
        _same(live, imported)
        assert live.values[i["az"]] == pytest.approx(0.0)  # gravity off
    rates = c.decode(TS.serialize_cdr(_imu_msg(rates_cov=-1.0, rate=5.0), "sensor_msgs/msg/Imu"))
    assert np.isnan(rates.values[[i["roll_rate"], i["yaw_rate"]]]).all()
    assert rates.values[i["yaw"]] == pytest.approx(0.0)
    no_rotation = c.decode(TS.serialize_cdr(_imu_msg(q=(0.0,) * 4), "sensor_msgs/msg/Imu"))
    assert np.isnan(no_rotation.values[[i["roll"], i["yaw"]]]).all()
    assert no_rotation.values[i["yaw_rate"]] == pytest.approx(0.5)
    # a NaN the unit marks unknown is no fault; one in a group it says it measured is
    c.decode(TS.serialize_cdr(_imu_msg(rates_cov=-1.0, rate=math.nan), "sensor_msgs/msg/Imu"))
    with pytest.raises(BadPayload, match="dmu: non-finite"):
        c.decode(TS.serialize_cdr(_imu_msg(rate=math.nan), "sensor_msgs/msg/Imu"))


def test_an_unmeasured_group_goes_out_unknown_and_comes_back_nan():
    c = codec(ROBOT, "dmu")
    values = np.full(len(DMU_COMPONENTS), 0.2)
    values[DMU_COMPONENTS.index("ax")] = math.nan
    ros = c.to_ros(Dmu(values=values))
    assert ros.linear_acceleration_covariance[0] == -1.0
    assert ros.angular_velocity_covariance[0] == 0.0
    back = c.decode(c.encode(Dmu(values=values)))
    acc = [DMU_COMPONENTS.index(n) for n in ("ax", "ay", "az")]
    assert np.isnan(back.values[acc]).all()
    assert back.values[DMU_COMPONENTS.index("yaw_rate")] == pytest.approx(0.2)


def test_frames_are_the_headers_and_a_pose_naming_none_is_in_the_world():
    pose = T["geometry_msgs/msg/PoseStamped"](
        header=_hdr(3, ""),
        pose=T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=1.0, y=2.0, z=0.0),
            orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
        ),
    )
    raw = TS.serialize_cdr(pose, "geometry_msgs/msg/PoseStamped")
    live = codec(ROBOT, "pose").decode(raw)
    assert live.header.frame_id == "world" and live.header.stamp == 3.0
    assert to_ima("pose", "geometry_msgs/msg/PoseStamped", pose, 0.0).header.frame_id == "world"
    twist = T["geometry_msgs/msg/TwistStamped"](
        header=_hdr(3, "base_link"),
        twist=T["geometry_msgs/msg/Twist"](linear=_v3(0.3, 0.0, 0.0), angular=_v3(0.0, 0.0, -0.1)),
    )
    raw = TS.serialize_cdr(twist, "geometry_msgs/msg/TwistStamped")
    live = codec(ROBOT, "cmd", "geometry_msgs/msg/TwistStamped").decode(raw)
    assert (live.v, live.omega, live.header.frame_id) == (0.3, -0.1, "base_link")


def test_image_transport_formats_and_raw_encodings_read_alike():
    def compressed(fmt):
        return T["sensor_msgs/msg/CompressedImage"](
            header=_hdr(1, "camera"),
            format=fmt,
            data=np.frombuffer(b"\xff\xd8xyz\xff\xd9", np.uint8),
        )

    z = codec(ROBOT, "camera", "sensor_msgs/msg/CompressedImage")
    ros = compressed("rgb8; jpeg compressed bgr8")  # what image_transport's plugin writes
    live = z.decode(TS.serialize_cdr(ros, "sensor_msgs/msg/CompressedImage"))
    assert live.format == "jpeg" and bytes(live.data) == b"\xff\xd8xyz\xff\xd9"
    assert to_ima("camera", "sensor_msgs/msg/CompressedImage", ros, 0.0).format == "jpeg"
    theora = compressed("theora")
    with pytest.raises(BadPayload, match="camera: compressed image format 'theora'"):
        z.decode(TS.serialize_cdr(theora, "sensor_msgs/msg/CompressedImage"))
    with pytest.raises(ImaError, match="theora"):
        to_ima("camera", "sensor_msgs/msg/CompressedImage", theora, 0.0)
    w, h = ROBOT.sensors.camera.width, ROBOT.sensors.camera.height
    bgr = np.zeros((h, w, 3), np.uint8)
    bgr[..., 0] = 200  # blue, in bgr8
    img = T["sensor_msgs/msg/Image"](
        header=_hdr(1, "camera"),
        height=h,
        width=w,
        encoding="bgr8",
        is_bigendian=0,
        step=w * 3,
        data=bgr.reshape(-1),
    )
    live = codec(ROBOT, "camera").decode(TS.serialize_cdr(img, "sensor_msgs/msg/Image"))
    assert live.encoding == "rgb8" and (live.data[..., 2] == 200).all()
    assert (live.data[..., 0] == 0).all()
