"""A recording of a robot written by ROS 2 or Foxglove tools, as one ima trial.

The robot's description says which stream is on which topic (its sensors', ``cmd`` its
command's, ``teleop`` the operator's own); ``topics`` overrides any (``none`` leaves a
described sensor out); the simulator's ground truth, when a file has it, is read from
``/pose``. Each message becomes the ima message of its stream (:mod:`ima.recording.ros_messages`),
stamped with its header stamp, else its log time, on the wall-clock epoch, and the trial is
written with the description it was read with, so ``ima learn`` derives its features from the
sensors that were there.

Honest about what it does not use or cannot read:

* a file without the command topic, or without a sensor the description names, is an error
  naming the file, the topic and the topics it has (``--topic NAME=TOPIC`` to read another);
* a topic of a type its stream cannot be read from is an error (a required stream) or a
  warning (an optional one), naming topic, type and what the stream is read from;
* every channel no stream reads is a warning naming its topic, encoding and schema;
* a scan whose beam count or angles differ from the description's, a compressed frame that
  does not decode, a message that does not convert: dropped, with one warning per topic
  saying how many and from when; all of a stream dropped is an error;
* stamps out of order are sorted, with a warning naming the topic and how many.

Sensor data the message type cannot carry is left out of the trial's description (a
``sensor_msgs/msg/Imu`` has no displacement: an IMU described with it keeps only the
components the message has), with a warning.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import struct
import time
from collections import defaultdict
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, cast

import cv2
import numpy as np

from ima.config import to_plain
from ima.errors import ImaError
from ima.messages import (
    DMU_COMPONENTS,
    CompressedImage,
    Dmu,
    Header,
    Image,
    LaserScan,
    Message,
    Odometry,
    RangeArray,
    Twist,
)
from ima.recording.images import encode_jpeg, image_rgb
from ima.recording.ros_messages import RangeReading, SonarCloud, as_object, reader_for
from ima.recording.sources import Source, open_source
from ima.recording.writer import TRIAL_RECORD, RecordingWriter
from ima.robot import IMU_MESSAGE_COMPONENTS, STREAMS, Robot

TRUTH_TOPIC = "/pose"
OPTIONAL = ("teleop", "pose")
OFF = ("none", "")
ANGLE_TOLERANCE = 1e-3  # rad: a scan's start and step against the description's
_YAW = DMU_COMPONENTS.index("yaw")
_CHECK = cv2.IMREAD_REDUCED_GRAYSCALE_8  # a frame decodes: checked at an eighth of its size


CLOCKS = ("header", "log")
CLOCK_TOLERANCE = 1.0  # s: header stamps this far from the log times are on another clock
LONGEST = 86_400.0  # s: a trial longer than a day is streams on different clocks
SHORTEST = 2.5  # s: a shorter recording is named: it holds hardly an episode


@dataclass(frozen=True)
class Clock:
    """The one clock a trial's stamps are read on: ``header`` (each message's header stamp; a
    message without one at its log time plus ``offset``) or ``log`` (when the recorder logged
    it); ``offset`` is the median of header stamp minus log time, ``why`` how it was chosen."""

    name: str
    offset: float = 0.0
    why: str = ""


def choose_clock(
    collected: Mapping[str, list[tuple[float, float, Any]]],
    topics: Mapping[str, str],
    wanted: str | None,
    path: Path,
    said: list[str],
) -> Clock:
    """The clock of a trial: ``wanted`` if given, else the header stamps where they agree with
    the log times (within :data:`CLOCK_TOLERANCE`), else the log times, which every message has
    (a robot with ``use_sim_time`` stamps in simulated time and its recorder logs wall time)."""
    if wanted is not None and wanted not in CLOCKS:
        raise ImaError(f"unknown clock '{wanted}'", key="--clock", hint="header or log")
    offsets = [s - log for pairs in collected.values() for s, log, _ in pairs if s != log]
    stamped = sorted(st for st, pairs in collected.items() if any(p[0] != p[1] for p in pairs))
    offset = float(np.median(offsets)) if offsets else 0.0
    apart = abs(offset) > CLOCK_TOLERANCE
    unstamped = [st for st in topics if collected.get(st) and st not in stamped]
    if not apart:
        name = wanted or "header"
        headed = offsets or any(collected.get(st) for st in topics if st not in ("cmd", "teleop"))
        why = "header stamps and log times agree" if headed else "no message has a header stamp"
        return Clock(name, 0.0 if name == "log" else offset, why)
    gap = f"header stamps are {_span(abs(offset))} {'ahead of' if offset > 0 else 'behind'} "
    gap += "the log times (simulated time against the wall clock?)"
    listed = ", ".join(f"'{topics[st]}'" for st in unstamped)
    if wanted == "header":
        moved = f"; {listed} ha{'s' if len(unstamped) == 1 else 've'} no header: put at log "
        moved += "time plus that offset" if unstamped else ""
        said.append(f"{gap}: read on the header clock as asked{moved if unstamped else ''}")
        return Clock("header", offset, f"{gap}; --clock header")
    said.append(
        f"{gap}: every stream read on the log clock"
        + (f" ({listed} carr{'ies' if len(unstamped) == 1 else 'y'} no header stamp)"
           if unstamped else "")
        + "; --clock header reads the header stamps instead"
    )  # fmt: skip
    return Clock("log", 0.0, f"{gap}; --clock log" if wanted else gap)


def _span(seconds: float) -> str:
    if seconds >= 2 * 365.25 * 86400:
        return f"{seconds / (365.25 * 86400):.0f} years"
    if seconds >= 2 * 86400:
        return f"{seconds / 86400:.0f} days"
    return f"{seconds:.1f} s"


@dataclass
class StreamReport:
    topic: str
    msgtype: str
    read: int = 0
    kept: int = 0


@dataclass
class ImportResult:
    """What one source gave: the trial written, the streams read, what was said about it."""

    source: str
    kind: str
    out: str
    robot: str
    messages: int  # messages read and converted
    written: int
    seconds: float  # recorded time span
    wall_seconds: float
    clock: str = "header"
    clock_why: str = ""
    streams: dict[str, StreamReport] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)


def stream_topics(robot: Robot, overrides: Mapping[str, str] | None = None) -> dict[str, str]:
    """Stream -> the topic it is read from: the description's, the ground truth's ``/pose``,
    then ``overrides`` (``none`` drops a stream)."""
    topics = {**robot.topics, "pose": TRUTH_TOPIC}
    for name, topic in (overrides or {}).items():
        if name not in topics and name not in STREAMS:
            known = ", ".join(topics)
            raise ImaError(f"unknown stream '{name}'", key="--topic", hint=f"streams: {known}")
        if name not in topics:
            raise ImaError(
                f"robot '{robot.name}' has no {name}",
                key="--topic",
                hint="describe the sensor in the robot's description first",
            )
        topics[name] = topic
    return {k: v for k, v in topics.items() if v not in OFF}


def import_recording(
    source: str | Path,
    robot: Robot,
    out: str | Path,
    overrides: Mapping[str, str] | None = None,
    metadata: Mapping[str, Any] | None = None,
    clock: str | None = None,
) -> ImportResult:
    """Read ``source`` (a rosbag2 folder or an MCAP file) as a recording of ``robot`` and
    write it as the ima trial ``out``.

    Args:
        source: a rosbag2 folder, a ROS 1 ``.bag`` or an MCAP file.
        robot: the description that says which topic is which stream.
        out: the trial file to write.
        overrides: stream -> topic, over the description's (``none`` leaves one out).
        metadata: written into the trial's metadata (world, route, ...).
        clock: ``header`` or ``log``; None chooses (:func:`choose_clock`).

    Returns:
        What was read, written and said.
    """
    wall0 = time.perf_counter()
    given_robot = robot
    src = open_source(source)
    path = Path(source)
    said: list[str] = []
    topics = stream_topics(robot, overrides)
    dropped = [n for n in robot.present if n not in topics]
    robot = _without(robot, dropped)
    chosen = _choose(src, robot, topics, said)
    by_topic = {t: s for s, t in chosen.items()}
    for ch in src.channels.values():
        if ch.topic not in by_topic:
            said.append(
                f"channel '{ch.topic}' skipped: no stream of robot '{robot.name}' reads it "
                f"(encoding '{ch.encoding}', schema '{ch.msgtype}')"
            )
    readers = {s: reader_for(s, src.channels[t].msgtype) for s, t in chosen.items()}
    collected: dict[str, list[tuple[float, float, Any]]] = defaultdict(list)
    failed: dict[str, list[float]] = defaultdict(list)
    why: dict[str, str] = {}
    reports = {s: StreamReport(t, src.channels[t].msgtype) for s, t in chosen.items()}
    count = 0
    fast = {  # plain CDR Twists, the commonest message, parsed without the generic decoder
        t
        for s, t in chosen.items()
        if s in ("cmd", "teleop")
        and src.channels[t].encoding == "cdr"
        and src.channels[t].msgtype == "geometry_msgs/msg/Twist"
    }
    for topic, log_ns, obj in src.messages(by_topic, raw=fast):
        stream = by_topic[topic]
        log_time = log_ns * 1e-9
        count += 1
        try:
            msg: Message
            if topic in fast:
                msg = cdr_twist(obj, log_time)
            elif isinstance(obj, Message):
                msg = obj
            else:
                msg = readers[stream](_wrap(obj), log_time)
        except (AttributeError, TypeError, ValueError, ImaError, struct.error) as exc:
            if stream not in failed:
                why[stream] = str(exc) if not isinstance(exc, ImaError) else exc.what
                if isinstance(exc, ImaError) and exc.hint:
                    why[stream] += f"; {exc.hint}"
            failed[stream].append(log_time)
            continue
        collected[stream].append((msg.header.stamp, log_time, msg))
    for stream, times in failed.items():
        said.append(
            f"{len(times)} message(s) on '{chosen[stream]}' do not convert to {stream} "
            f"(first at log time {min(times):.3f} s: {why[stream]}): dropped"
        )
    on = choose_clock(collected, chosen, clock, path, said)
    streams: dict[str, list[Message]] = {}
    for stream in chosen:
        pairs = collected.get(stream, [])
        if on.name == "log":
            for _, log, m in pairs:
                m.header.stamp = log
            pairs = [(p[1], p[1], p[2]) for p in pairs]
        elif on.offset:  # header stamps: the unstamped messages moved onto their clock
            pairs = [(s + on.offset if s == log else s, log, m) for s, log, m in pairs]
            for s_, _, m in pairs:
                m.header.stamp = s_
        stamps = np.array([p[0] for p in pairs])
        back = int(np.sum(np.diff(stamps) < 0)) if len(stamps) > 1 else 0
        if back:
            said.append(
                f"'{chosen[stream]}': {back} stamp(s) out of order (a stamp before the one "
                "ahead of it in the file): sorted by stamp"
            )
        order = np.argsort(stamps, kind="stable") if back else range(len(pairs))
        msgs = [pairs[i][2] for i in order]
        reports[stream].read = len(msgs)
        streams[stream] = _check(stream, msgs, robot, chosen[stream], said)
        reports[stream].kept = len(streams[stream])
        if not streams[stream] and (stream not in OPTIONAL):
            raise ImaError(
                f"no usable '{stream}' message on '{chosen[stream]}'",
                file=path,
                key=chosen[stream],
                hint="; ".join(said[-2:]) or "the topic holds no messages",
            )
    if "dmu" in streams:
        _unwrap_yaw(cast(list[Dmu], streams["dmu"]))
        robot = _imu_as_carried(robot, chosen["dmu"], said)
        robot = _imu_as_measured(robot, cast(list[Dmu], streams["dmu"]), chosen["dmu"], said)
    if "odom" in streams:
        _rejoin_odometry(cast(list[Odometry], streams["odom"]), robot, chosen["odom"], said)
    firsts = [m[0].header.stamp for m in streams.values() if m]
    lasts = [m[-1].header.stamp for m in streams.values() if m]
    span = max(lasts) - min(firsts) if firsts else 0.0
    if span > LONGEST:
        ends = ", ".join(
            f"'{chosen[st]}' {m[0].header.stamp:.1f} .. {m[-1].header.stamp:.1f} s"
            for st, m in streams.items()
            if m
        )
        raise ImaError(
            f"the streams span {_span(span)} on the {on.name} clock: they are on different "
            f"clocks ({ends})",
            file=path,
            hint=f"import with --clock {'header' if on.name == 'log' else 'log'}",
        )
    if 0 < span < SHORTEST:
        on_what = f"'{chosen['cmd']}' and the sensors" if "cmd" in chosen else "the sensors"
        said.append(
            f"only {span:.1f} s recorded on {on_what}: a trial this "
            "short holds hardly an episode; record the whole route, start to end"
        )
    trial_meta = _metadata(src, robot, metadata, streams)
    trial_meta["robot_given"] = to_plain(given_robot)
    trial_meta["clock"] = on.name
    trial_meta["clock_offset"] = on.offset
    written = _write(Path(out), trial_meta, streams, robot)
    return ImportResult(
        source=str(path),
        kind=src.kind,
        out=str(out),
        robot=robot.name,
        messages=count,
        written=written,
        seconds=span,
        wall_seconds=time.perf_counter() - wall0,
        clock=on.name,
        clock_why=on.why,
        streams=reports,
        warnings=said,
    )


_LE, _BE = struct.Struct("<6d"), struct.Struct(">6d")


def cdr_twist(raw: bytes | memoryview, log_time: float) -> Twist:
    """A CDR ``geometry_msgs/msg/Twist`` (linear x y z, angular x y z after the 4-byte
    encapsulation header) as a Twist stamped with its log time."""
    little = raw[1] & 1  # representation identifier: CDR_LE is 0x0001
    values = (_LE if little else _BE).unpack_from(raw, 4)
    return Twist(header=Header(stamp=log_time), v=values[0], omega=values[5])


def _wrap(obj: Any) -> Any:
    return as_object(obj)


def _without(robot: Robot, streams: list[str]) -> Robot:
    if not streams:
        return robot
    sensors = dataclasses.replace(robot.sensors, **dict.fromkeys(streams))
    return dataclasses.replace(robot, sensors=sensors)


def _choose(src: Source, robot: Robot, topics: dict[str, str], said: list[str]) -> dict[str, str]:
    """Stream -> topic of the source for each stream there is; errors for what must be."""
    chosen: dict[str, str] = {}
    have = ", ".join(f"{c.topic} ({c.msgtype})" for c in src.channels.values()) or "none"
    missing = [
        (stream, topic)
        for stream, topic in topics.items()
        if stream not in OPTIONAL and topic not in src.channels
    ]
    if missing:
        what = ", ".join(
            f"its {'command' if s == 'cmd' else s + ' sensor'} on '{t}'" for s, t in missing
        )
        sensors = [s for s, _ in missing if s != "cmd"]
        raise ImaError(
            f"robot '{robot.name}' has {what}, and the recording has no "
            + ", no ".join(f"'{t}'" for _, t in missing),
            file=src.path,
            key=missing[0][1],
            hint=f"topics there: {have}; read a stream from another topic with "
            + " ".join(f"--topic {s}=TOPIC" for s, _ in missing)
            + (
                f", or leave a sensor out with {' '.join(f'--topic {s}=none' for s in sensors)}"
                if sensors
                else ""
            ),
        )
    for stream, topic in topics.items():
        ch = src.channels.get(topic)
        required = stream not in OPTIONAL
        if ch is None:
            continue
        problem = ""
        if not ch.readable:
            problem = f"'{topic}' ({ch.msgtype}, {ch.encoding}) cannot be decoded: {ch.why}"
        else:
            try:
                reader_for(stream, ch.msgtype)
            except ImaError as exc:
                problem = f"'{topic}' is {ch.msgtype}: {exc.what} ({exc.hint})"
        if problem:
            if required:
                raise ImaError(
                    problem,
                    file=src.path,
                    key=topic,
                    hint=f"give the {stream} topic with --topic {stream}=TOPIC",
                )
            said.append(f"{problem}: {stream} not imported")
            continue
        chosen[stream] = topic
    return chosen


def _check(stream: str, msgs: list[Any], robot: Robot, topic: str, said: list[str]) -> list[Any]:
    """The messages of a stream that agree with the description; one warning per kind of
    disagreement."""
    if stream == "laser" and robot.sensors.laser is not None:
        spec = robot.sensors.laser
        start, step = math.radians(spec.angle_min_deg), spec.increment
        good: list[LaserScan] = []
        bad: list[LaserScan] = []
        for m in msgs:
            ok = (
                len(m.ranges) == spec.beams
                and abs(m.angle_min - start) <= ANGLE_TOLERANCE
                and abs(m.angle_increment - step) <= ANGLE_TOLERANCE
            )
            (good if ok else bad).append(m)
        if bad:
            b = bad[0]
            said.append(
                f"'{topic}': {len(bad)} scan(s) of {len(b.ranges)} beams from "
                f"{math.degrees(b.angle_min):.1f} deg by {math.degrees(b.angle_increment):.3f} "
                f"deg (first at {b.header.stamp:.3f} s), where the description has "
                f"{spec.beams} from {spec.angle_min_deg:g} by {math.degrees(step):.3f}: dropped; "
                "describe the laser as it scans (beams, angle_min_deg, angle_max_deg)"
            )
        return good
    if stream == "sonar" and robot.sensors.sonar is not None:
        if any(isinstance(m, SonarCloud) for m in msgs):
            return _clouds(msgs, robot, topic, said)
        return _sweeps(msgs, robot, topic, said)
    if stream == "camera":
        out = []
        bad_at: list[float] = []
        quality = robot.sensors.camera.jpeg_quality if robot.sensors.camera else 90
        for m in msgs:
            if isinstance(m, CompressedImage):
                arr = np.asarray(m.data, dtype=np.uint8)
                if arr.size == 0 or cv2.imdecode(arr, _CHECK) is None:
                    bad_at.append(m.header.stamp)
                    continue
                out.append(m)
            elif isinstance(m, Image):
                try:
                    out.append(encode_jpeg(image_rgb(m), m.header, quality))
                except ImaError:
                    bad_at.append(m.header.stamp)
        if bad_at:
            said.append(
                f"'{topic}': {len(bad_at)} frame(s) do not decode (first at {bad_at[0]:.3f} s): "
                "dropped"
            )
        return out
    return msgs


def _sweeps(
    readings: list[RangeReading], robot: Robot, topic: str, said: list[str]
) -> list[RangeArray]:
    """``Range`` readings, one per transducer, as ring sweeps: a sweep closes when a transducer
    it already holds reads again; a transducer not heard in a sweep keeps its last reading."""
    sonar = robot.sensors.sonar
    assert sonar is not None
    n = len(sonar.transducers)
    index = {sonar.frame_of(i): i for i in range(n)}
    unknown = sorted({r.header.frame_id for r in readings} - set(index))
    if unknown:
        said.append(
            f"'{topic}': readings in frames {', '.join(unknown[:5])} are no transducer of the "
            f"description (frames {sonar.frame_of(0)} .. {sonar.frame_of(n - 1)}): dropped"
        )
    last = np.full(n, np.nan, dtype=np.float32)
    seen: set[int] = set()
    out: list[RangeArray] = []
    first = None
    for r in readings:
        i = index.get(r.header.frame_id)
        if i is None:
            continue
        if i in seen:
            out.append(_sweep(first, last, sonar))
            seen.clear()
        if not seen:
            first = r
        seen.add(i)
        last[i] = r.range
    if seen:
        out.append(_sweep(first, last, sonar))
    return [s for s in out if np.isfinite(s.ranges).all()]


def _clouds(
    clouds: list[SonarCloud], robot: Robot, topic: str, said: list[str]
) -> list[RangeArray]:
    """``PointCloud`` sweeps as ring sweeps: one range per transducer of the description."""
    sonar = robot.sensors.sonar
    assert sonar is not None
    n = len(sonar.transducers)
    out: list[RangeArray] = []
    bad: list[SonarCloud] = []
    for c in clouds:
        try:
            ranges = c.ranges_from(sonar.origins)
        except ImaError:
            ranges = np.zeros(0, np.float32)
        if len(ranges) != n or not np.isfinite(ranges).all():
            bad.append(c)
            continue
        msg = RangeArray(
            range_min=sonar.range_min,
            range_max=sonar.range_max,
            field_of_view=math.radians(sonar.cone_deg),
            ranges=np.asarray(ranges, dtype=np.float32),
            angles=np.asarray(sonar.angles, dtype=np.float32),
        )
        msg.header.stamp = c.header.stamp
        msg.header.frame_id = sonar.frame_id
        out.append(msg)
    if bad:
        said.append(
            f"'{topic}': {len(bad)} point cloud(s) (first at {bad[0].header.stamp:.3f} s) give "
            f"no finite range for each of the description's {n} transducers: dropped"
        )
    return out


def _sweep(first: RangeReading | None, ranges: np.ndarray, sonar: Any) -> RangeArray:
    assert first is not None
    msg = RangeArray(
        range_min=first.min_range,
        range_max=first.max_range,
        field_of_view=first.field_of_view,
        ranges=ranges.copy(),
        angles=np.asarray(sonar.angles, dtype=np.float32),
    )
    msg.header.stamp = first.header.stamp
    msg.header.frame_id = sonar.frame_id
    return msg


def _imu_as_carried(robot: Robot, topic: str, said: list[str]) -> Robot:
    """The description with only the IMU components a ``sensor_msgs/msg/Imu`` carries."""
    imu = robot.sensors.dmu
    assert imu is not None
    keep = [c for c in imu.components if c in IMU_MESSAGE_COMPONENTS]
    lost = [c for c in imu.components if c not in keep]
    if not lost:
        return robot
    said.append(
        f"'{topic}': a sensor_msgs/msg/Imu has no {', '.join(lost)}: the trial's IMU keeps "
        f"{', '.join(keep)}"
    )
    sensors = dataclasses.replace(robot.sensors, dmu=dataclasses.replace(imu, components=keep))
    return dataclasses.replace(robot, sensors=sensors)


def _imu_as_measured(robot: Robot, msgs: list[Dmu], topic: str, said: list[str]) -> Robot:
    """The description without the IMU components no message measured: an orientation,
    angular velocity or acceleration the unit marks unknown (REP 145: covariance[0] = -1) is
    NaN in every reading, absent, not zero."""
    imu = robot.sensors.dmu
    assert imu is not None
    values = np.array([m.values for m in msgs], dtype=float).reshape(len(msgs), -1)
    index = {c: i for i, c in enumerate(DMU_COMPONENTS)}
    unknown = [c for c in imu.components if not np.isfinite(values[:, index[c]]).any()]
    if not unknown:
        return robot
    keep = [c for c in imu.components if c not in unknown]
    said.append(
        f"'{topic}': the IMU marks {', '.join(unknown)} unknown (REP 145: covariance[0] = -1) "
        f"in every message: absent from the trial, which keeps {', '.join(keep) or 'none'}"
    )
    sensors = dataclasses.replace(robot.sensors, dmu=dataclasses.replace(imu, components=keep))
    return dataclasses.replace(robot, sensors=sensors)


def _rejoin_odometry(msgs: list[Odometry], robot: Robot, topic: str, said: list[str]) -> None:
    """Odometry that jumps between two messages further than the base can drive (a reset of
    the wheel odometry mid-trial) is made continuous: the part after each jump is laid on at
    the pose before it, as if the robot stood still through the jump."""
    if len(msgs) < 2:
        return
    xy = np.array([(m.x, m.y) for m in msgs])
    th = np.array([m.theta for m in msgs])
    t = np.array([m.header.stamp for m in msgs])
    dt = np.diff(t)
    step = np.hypot(*np.diff(xy, axis=0).T)
    turn = np.abs(np.angle(np.exp(1j * np.diff(th))))
    reach = 2.0 * robot.base.max_v * dt + 0.25
    swing = 2.0 * robot.base.max_omega * dt + 0.5
    jumps = np.flatnonzero((step > reach) | (turn > swing)) + 1
    if not len(jumps):
        return
    for j in jumps:
        bx, by, bth = msgs[j - 1].x, msgs[j - 1].y, msgs[j - 1].theta
        ax, ay, ath = msgs[j].x, msgs[j].y, msgs[j].theta
        c0, s0 = math.cos(bth - ath), math.sin(bth - ath)
        for m in msgs[j:]:
            dx, dy = m.x - ax, m.y - ay
            m.x = bx + c0 * dx - s0 * dy
            m.y = by + s0 * dx + c0 * dy
            m.theta = bth + (m.theta - ath)
    first = int(jumps[0])
    said.append(
        f"'{topic}': the odometry jumps {step[first - 1]:.2f} m and "
        f"{math.degrees(turn[first - 1]):.0f} deg at {t[first]:.2f} s"
        + (f" ({len(jumps)} jumps)" if len(jumps) > 1 else "")
        + ", further than the base drives (a reset mid-trial?): rejoined, the odometry after "
        "each jump laid on at the pose before it; if the robot moved through it, record the "
        "trial again"
    )


def _unwrap_yaw(msgs: list[Dmu]) -> None:
    """The IMU's yaw continuous along the trial, as the recorder keeps it."""
    yaw = np.array([m.values[_YAW] for m in msgs])
    ok = np.isfinite(yaw)
    if ok.sum() > 1:
        yaw[ok] = np.unwrap(yaw[ok])
    for m, y in zip(msgs, yaw, strict=True):
        values = np.array(m.values, dtype=float)
        values[_YAW] = y
        m.values = values


def _metadata(
    src: Source, robot: Robot, given: Mapping[str, Any] | None, streams: dict[str, list[Any]]
) -> dict[str, Any]:
    """The trial's metadata: what the source says of itself (an ima trial's record, or what
    ``ima teach --export rosbag2`` put in the bag), then ``given``, then the robot read."""
    meta: dict[str, Any] = {}
    custom = src.metadata.get("custom_data", {})
    if isinstance(custom, dict) and isinstance(custom.get(TRIAL_RECORD), str):
        with contextlib.suppress(ValueError):
            meta.update(json.loads(custom[TRIAL_RECORD]))
    if TRIAL_RECORD in src.metadata:
        from ima.recording.schemas import decode_metadata

        meta.update(decode_metadata(src.metadata[TRIAL_RECORD], str(src.path)))
    for key in ("robot_description", "robot_given", "log_epoch", "format", "software"):
        meta.pop(key, None)
    meta.update(given or {})
    meta.update(
        {
            "robot": robot.name,
            "robot_description": to_plain(robot),
            "source": str(src.path),
            "source_kind": src.kind,
        }
    )
    meta.setdefault("sample_period", 1.0 / 3.0)
    meta.setdefault("operator", "imported")
    return meta


def _write(out: Path, meta: dict[str, Any], streams: dict[str, list[Any]], robot: Robot) -> int:
    """Every stream under the description's topic, in stamp order, numbered per topic."""
    topics = {**robot.topics, "pose": TRUTH_TOPIC}
    merged = sorted(
        ((m.header.stamp, k, name, m) for name, msgs in streams.items() for k, m in
         enumerate(msgs)),
        key=lambda e: e[0],
    )  # fmt: skip
    with RecordingWriter(out, meta, epoch=0.0) as writer:
        for _, k, name, msg in merged:
            msg.header.seq = k
            writer.write(topics[name], msg)
        return writer.message_count
