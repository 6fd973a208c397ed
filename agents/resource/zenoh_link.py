"""A real robot's hardware as one resource agent: ROS 2 over Zenoh, sensors in, the twist out.

On the robot, ``zenoh-bridge-ros2dds`` puts every ROS 2 topic on a Zenoh network under the
topic's name without its leading slash, each message as its CDR bytes (see
:mod:`ima.recording.ros2_codec`). This agent joins that network (by default connecting to
``tcp/127.0.0.1:7447``, multicast scouting off), subscribes to the topic of every sensor of the
robot description and publishes each reading on the output of its stream, as the simulator agent
does; what arrives on ``cmd`` (the drive's command, after its arbitration, deadman and emergency
stop) goes out as ``geometry_msgs/Twist`` on the base's command topic. It takes the simulator's
place in a graph and nothing upstream changes: the drive still sits between the sequencer and
the robot.

A reading is published from the Zenoh thread the moment it arrives (a tick would add up to a
period of delay to every round trip); the agent's own lock keeps its publishes one at a time,
and nothing is published before the graph has started. So the link belongs in a wall-clock
graph, whose time is the robot's.

What can go wrong on a network is met here: a payload that does not deserialise as the topic's
type or disagrees with the description is counted, logged (once per stream per few seconds) and
dropped; when the range sensors fall silent for ``stale_after`` seconds (the link dropped, the
robot's drivers died) the commands going out are replaced by a stop, and when the graph stops
sending commands the robot's own base controller stops (its ``cmd_timeout``). Every
``status_period`` a :class:`~ima.messages.Status` says what was received, dropped and why.

The contract of every base agent (``docs/safety.md``): the base stops within the robot's
``cmd_timeout`` of the last command, whoever died. A killed link stops nothing, so on the robot
the base controller's own command watchdog must be set to the description's ``cmd_timeout``.
"""

from __future__ import annotations

import math
import threading
import time
from collections import Counter
from dataclasses import dataclass, field
from typing import Any, ClassVar

from agents.resource.zenoh_session import DEFAULT_ENDPOINT, Auth, open_session, unauthenticated
from ima.agent import Agent, AgentKind, Input
from ima.config import ParamError
from ima.config.types import Hz, PositiveSeconds
from ima.geometry import compose, unwrap_next
from ima.messages import (
    DMU_COMPONENTS,
    Compass,
    Dmu,
    LaserScan,
    Message,
    Odometry,
    Pose2D,
    RangeArray,
    Status,
    Twist,
)
from ima.recording.ros2_codec import (
    DMU_ODOMETRY_SUFFIX,
    TRANSLATIONAL,
    BadPayload,
    StreamCodec,
    codec,
    decode_dmu_odometry,
    key_of,
    warm_dmu_odometry,
)
from ima.robot import Robot, load_robot

SENSOR_STREAMS = ("laser", "sonar", "odom", "dmu", "compass", "camera")
RANGE_STREAMS = ("laser", "sonar")
LOG_INTERVAL = 5.0  # s between two warnings about the same stream


@dataclass
class LinkCounts:
    """What the link has seen, per stream: for the status message, the tests and the bench."""

    received: Counter[str] = field(default_factory=Counter)
    published: Counter[str] = field(default_factory=Counter)
    dropped: Counter[str] = field(default_factory=Counter)  # bad payloads, by stream
    early: Counter[str] = field(default_factory=Counter)  # before the graph started
    commands_sent: int = 0
    commands_stopped: int = 0  # commands replaced by a stop: the range sensors were stale
    commands_refused: int = 0  # non-finite commands from the graph


class ZenohLinkAgent(Agent):
    """The robot over Zenoh: each described sensor's stream out, ``cmd`` to the base."""

    kind = AgentKind.RESOURCE
    inputs: ClassVar[dict[str, Input]] = {"cmd": Input(Twist)}
    base_input: ClassVar[str | None] = "cmd"  # the wheels: only the drive may feed it
    outputs: ClassVar[dict[str, type[Message]]] = {
        "laser": LaserScan,
        "sonar": RangeArray,
        "odom": Odometry,
        "dmu": Dmu,
        "compass": Compass,
        "camera": Message,  # sensor_msgs/Image as Image, CompressedImage as CompressedImage
        "teleop": Twist,
        "pose": Pose2D,
        "status": Status,
    }

    @dataclass
    class Params:
        """``connect`` the robot's Zenoh endpoints (its bridge), ``listen`` endpoints of our own,
        ``scouting`` multicast discovery (off: only the endpoints given are reached); ``prefix``
        the bridge's ``namespace`` (each stream's ROS type is the robot description's
        ``ros_type``, the one choice); ``streams`` the sensors to
        subscribe (all of the description's if empty); ``teleop`` subscribes the robot's teleop
        topic (the operator's twist from the robot side, ``teleop`` out); ``truth`` subscribes
        a ground-truth pose on ``/pose`` (a simulator's, a motion-capture system's), else
        ``pose`` is odometry placed at ``start`` (where the robot was set down); commands stop
        while the range sensors are ``stale_after`` seconds old."""

        robot: str = "scooter"
        connect: list[str] = field(default_factory=lambda: [DEFAULT_ENDPOINT])
        listen: list[str] = field(default_factory=list)
        scouting: bool = False
        prefix: str = ""
        streams: list[str] = field(default_factory=list)
        teleop: bool = False
        truth: bool = False
        start: tuple[float, float, float] | None = None
        stale_after: PositiveSeconds = 0.5
        rate: Hz = 10.0
        status_period: PositiveSeconds = 1.0
        auth: Auth | None = None  # how peers of a listen beyond loopback authenticate

        def __post_init__(self) -> None:
            if not self.connect and not self.listen and not self.scouting:
                raise ParamError("the link needs an endpoint to connect to or listen on", "connect")
            for key in ("connect", "listen"):
                for i, end in enumerate(getattr(self, key)):
                    if "/" not in end:
                        what = f"'{end}' is not a Zenoh endpoint (e.g. tcp/192.0.2.7:7447)"
                        raise ParamError(what, f"{key}[{i}]")
            for i, end in enumerate(self.listen):
                if unauthenticated([end], self.auth):
                    what = (
                        f"listening on '{end}' without authentication: any peer on the "
                        "network could publish this robot's sensors (give auth: user and "
                        "password, or a tls/ endpoint with certificates, or listen on 127.0.0.1)"
                    )
                    raise ParamError(what, f"listen[{i}]")
            for i, name in enumerate(self.streams):
                if name not in SENSOR_STREAMS:
                    raise ParamError(f"unknown sensor stream '{name}'", f"streams[{i}]")

    # --- lifecycle -------------------------------------------------------------------------------
    def setup(self) -> None:
        p = self.params
        self.robot: Robot = load_robot(p.robot)
        present = self.robot.present
        wanted = [s for s in (p.streams or SENSOR_STREAMS) if s in present]
        self.counts = LinkCounts()
        self._lock = threading.Lock()
        self._live = False
        self._last_warning: dict[str, float] = {}
        self._heard: dict[str, float] = {}  # stream -> monotonic time of its last good message
        self._started = time.monotonic()
        self._stale = False
        self._dmu_extra: dict[str, float] | None = None
        self._dmu_yaw: float | None = None
        self._dmu_needs_extra = False
        self._odom_yaw: float | None = None
        self.codecs: dict[str, StreamCodec] = {
            s: codec(self.robot, s) for s in [*wanted, "cmd", "teleop", "pose"]
        }
        self.session = open_session(p.connect, p.listen, p.scouting, auth=p.auth)
        self._subs: list[Any] = []
        self.keys: dict[str, str] = {}
        for stream in wanted:
            self._subscribe(stream, present[stream].topic)
        dmu = self.robot.sensors.dmu
        if "dmu" in wanted and dmu is not None:
            self._dmu_needs_extra = any(c in TRANSLATIONAL for c in dmu.components)
            if self._dmu_needs_extra:
                warm_dmu_odometry(self.robot)
                key = key_of(dmu.topic + DMU_ODOMETRY_SUFFIX, p.prefix)
                self._subs.append(self.session.declare_subscriber(key, self._on_dmu_extra))
        if p.teleop:
            self._subscribe("teleop", self.robot.teleop_topic)
        if p.truth:
            self._subscribe("pose", "/pose")
        self.cmd_key = key_of(self.robot.base.cmd_topic, p.prefix)
        self._cmd_pub = self.session.declare_publisher(self.cmd_key)
        self._range = [s for s in RANGE_STREAMS if s in wanted]
        self._status_at = 0.0

    def _subscribe(self, stream: str, topic: str) -> None:
        key = key_of(topic, self.params.prefix)
        self.keys[stream] = key

        def on_sample(sample: Any) -> None:
            try:
                self._on_sample(stream, sample.payload.to_bytes())
            except Exception:  # Zenoh's thread would swallow it: say it, and go on
                self.counts.dropped[stream] += 1
                self.log.exception("failed on a message of '%s'", stream)

        self._subs.append(self.session.declare_subscriber(key, on_sample))

    def teardown(self) -> None:
        with self._lock:
            self._live = False
        try:
            stop = self.codecs["cmd"].encode(Twist(), time.time())
            for _ in range(3):  # the base stops now rather than at its own timeout
                self._cmd_pub.put(stop)
        except Exception as exc:  # a closed session: the base's own timeout stops it
            self.log.warning("could not send the final stop: %s", exc)
        for sub in self._subs:
            sub.undeclare()
        self._cmd_pub.undeclare()
        self.session.close()

    # --- the robot's side ------------------------------------------------------------------------
    def _on_sample(self, stream: str, payload: bytes) -> None:
        """A Zenoh sample of ``stream``: decoded, checked and published (Zenoh's thread)."""
        self.counts.received[stream] += 1
        msg: Message | None
        try:
            msg = self.codecs[stream].decode(payload)
            if stream == "dmu":
                msg = self._join_dmu(msg)
            elif stream == "odom":
                msg = self._continuous_odom(msg)
        except BadPayload as exc:
            self.counts.dropped[stream] += 1
            self._warn(stream, f"dropped a message on '{self.keys[stream]}': {exc}")
            return
        if msg is None:
            return
        self._heard[stream] = time.monotonic()
        with self._lock:
            if not self._live:
                self.counts.early[stream] += 1
                return
            self.publish(stream, msg)
            self.counts.published[stream] += 1
            if isinstance(msg, Odometry) and not self.params.truth:
                self.publish("pose", self._odom_pose(msg))

    def _on_dmu_extra(self, sample: Any) -> None:
        try:
            self._dmu_extra = decode_dmu_odometry(sample.payload.to_bytes())
        except BadPayload as exc:
            self.counts.dropped["dmu"] += 1
            self._warn("dmu", f"dropped the DMU's odometry: {exc}")

    def _join_dmu(self, msg: Message) -> Message | None:
        """The Imu's nine components with the DMU's displacement and velocity; yaw continuous
        (the thesis's DMU yaw is unwrapped, a quaternion's is not)."""
        assert isinstance(msg, Dmu)
        values = msg.values.copy()
        yaw_i = DMU_COMPONENTS.index("yaw")
        if math.isfinite(values[yaw_i]):  # an attitude the unit marks unknown stays NaN
            if self._dmu_yaw is not None:
                values[yaw_i] = unwrap_next(self._dmu_yaw, float(values[yaw_i]))
            self._dmu_yaw = float(values[yaw_i])
        if self._dmu_needs_extra:
            extra = self._dmu_extra
            if extra is None:
                return None  # not heard yet: a DMU with holes would mislead the features
            for name, value in extra.items():
                values[DMU_COMPONENTS.index(name)] = value
        msg.values = values
        return msg

    def _continuous_odom(self, msg: Message) -> Message:
        assert isinstance(msg, Odometry)
        if self._odom_yaw is not None:
            msg.theta = unwrap_next(self._odom_yaw, msg.theta)
        self._odom_yaw = msg.theta
        return msg

    def _odom_pose(self, odom: Odometry) -> Pose2D:
        start = self.params.start or (0.0, 0.0, 0.0)
        x, y, theta = compose(start, (odom.x, odom.y, odom.theta))
        pose = Pose2D(x=x, y=y, theta=theta)
        pose.header.frame_id = "world" if self.params.start is not None else "odom"
        return pose

    def _warn(self, stream: str, text: str) -> None:
        now = time.monotonic()
        if now - self._last_warning.get(stream, -math.inf) >= LOG_INTERVAL:
            self._last_warning[stream] = now
            self.log.warning(
                "%s (%d dropped on this stream so far)", text, self.counts.dropped[stream]
            )

    # --- the graph's side ------------------------------------------------------------------------
    def stale(self, now: float | None = None) -> bool:
        """True while a range sensor has been silent for ``stale_after`` seconds (or never
        spoke since the link came up that long ago)."""
        now = time.monotonic() if now is None else now
        limit = self.params.stale_after
        return any(now - self._heard.get(s, self._started) > limit for s in self._range)

    def on_cmd(self, msg: Twist) -> None:
        out = msg
        if not (math.isfinite(msg.v) and math.isfinite(msg.omega)):
            self.counts.commands_refused += 1
            self._warn("cmd", f"refused a non-finite command from {msg.header.source}")
            out = Twist()
        elif self.stale() and (msg.v != 0.0 or msg.omega != 0.0):
            self.counts.commands_stopped += 1
            if not self._stale:
                self.log.warning(
                    "range sensors silent for %.2f s: sending stops", self.params.stale_after
                )
            self._stale = True
            out = Twist()
        elif self._stale:
            self.log.info("range sensors back: commands pass again")
            self._stale = False
        self._cmd_pub.put(self.codecs["cmd"].encode(out, time.time()))
        self.counts.commands_sent += 1

    def tick(self) -> None:
        if not self._live:
            with self._lock:
                self._live = True
                self._started = time.monotonic()
        now = time.monotonic()
        if now - self._status_at >= self.params.status_period:
            self._status_at = now
            c = self.counts
            data: dict[str, Any] = {
                "received": dict(c.received),
                "published": dict(c.published),
                "dropped": dict(c.dropped),
                "early": dict(c.early),
                "commands_sent": c.commands_sent,
                "commands_stopped": c.commands_stopped,
                "commands_refused": c.commands_refused,
                "stale": self.stale(now),
            }
            level = "warn" if data["stale"] or c.dropped else "info"
            text = "range sensors stale" if data["stale"] else "link up"
            with self._lock:
                self.publish("status", Status(level=level, text=text, data=data))
