"""The graph live in the Foxglove app: a Foxglove WebSocket server as an agent of the graph.

People watch a run as it happens: the agent serves the laser, the camera, the true or estimated
pose, the transforms (``world`` -> ``base_link`` from the pose, ``base_link`` -> each sensor
from its mount), odometry, the drive's command and the sequencer's state with the guards'
evidence, each on a channel with the schema a recording of it carries (:mod:`ima.recording.
schemas`: Foxglove's own LaserScan, CompressedImage and PoseInFrame where they exist), JSON
encoded. Messages are stamped and logged on the wall-clock epoch, as recordings are (the
wall-clock time at graph time 0 plus the stamp), and each keeps the graph's own stamp, simulated
seconds in a simulation, beside it under ``ima.stamp``.

Who connects is decided at the server's front door (:mod:`agents.environment.foxglove_door`):
either name of the protocol (``foxglove.sdk.v1``, ``foxglove.websocket.v1``), and only from the
Foxglove app, pages of this machine and the origins the graph lists (``origins``). The server
binds loopback; another address is refused unless the graph says ``remote: true``, and then it
is said loudly at start.

Teleop is off unless asked for (``teleop: true``: ``--foxglove-teleop``, or ``ima teach --link
zenoh --foxglove``, where the person drives from the app). Then clients may publish on one
topic only, the robot's teleop topic (``/teleop``): what the app's Teleop panel sends there (a
``geometry_msgs/Twist``, as JSON or CDR) comes out on ``teleop``, which :func:`attach_foxglove`
wires to the drive's teleop layer, so a person drives through the arbiter, its deadman and the
emergency stop, and nothing else. A client channel on another topic, a payload that is not a
finite Twist, an encoding we do not read, or any publishing with teleop off, is counted, logged
and dropped. Client messages come in on the server's thread; they are published at the next
tick, so the graph's own thread (and a lockstep run's step protocol) is the only one sending.
"""

from __future__ import annotations

import json
import math
import threading
import time
from collections import Counter, deque
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from agents.environment.foxglove_door import DEFAULT_PORT
from ima.agent import Agent, AgentKind, Input
from ima.builder import GraphBuilder
from ima.config.types import Hz
from ima.errors import ImaError
from ima.messages import (
    CompressedImage,
    Features,
    Header,
    Image,
    LaserScan,
    Message,
    Odometry,
    Pose2D,
    StateEvent,
    Twist,
)
from ima.recording.images import encode_jpeg
from ima.recording.schemas import FrameTransforms, codec_for
from ima.robot import Robot, load_robot
from sequencer.fsm.events import state_change

MAX_PENDING = 64  # client twists kept between two ticks (the newest win)
LOG_INTERVAL = 5.0

NETWORK_SCHEMA = {
    "title": "ima.NetworkView",
    "description": "a network run as the sequencer sees it: the goal, the plan's legs and how "
    "each went, where the robot is believed to be, the replans",
    "type": "object",
    "properties": {
        "time": {"type": "number"},
        "state": {"type": "string"},
        "goal": {"type": ["string", "null"]},
        "leg": {"type": ["string", "null"]},
        "legs": {"type": "array", "items": {"type": "object"}},
        "located": {"type": ["object", "null"]},
        "replans": {"type": "integer"},
        "handovers": {"type": "integer"},
        "laps": {"type": "integer"},
    },
}
STATE_SCHEMA = {
    "title": "ima.StateChange",
    "type": "object",
    "properties": {
        "time": {"type": "number"},
        "state": {"type": "string"},
        "previous": {"type": "string"},
        "trigger": {"type": "string"},
        "boundary": {"type": ["integer", "null"]},
        "fired": {"type": "array", "items": {"type": "string"}},
        "evidence": {"type": "object"},
    },
}


@dataclass
class ServerCounts:
    """What the server has sent and refused, for the tests and the benchmark."""

    logged: Counter[str] = field(default_factory=Counter)
    teleop: int = 0
    refused: Counter[str] = field(default_factory=Counter)  # why, e.g. "topic", "payload"


class FoxgloveAgent(Agent):
    """The graph's topics on a Foxglove WebSocket server; a client's teleop twist out."""

    kind = AgentKind.ENVIRONMENT
    inputs: ClassVar[dict[str, Input]] = {
        "laser": Input(LaserScan),
        "camera": Input(Message),  # Image (sent as JPEG) or CompressedImage
        "pose": Input(Pose2D),
        "odom": Input(Odometry),
        "cmd": Input(Twist),
        "features": Input(Features),
        "state": Input(StateEvent, policy="queue", depth=64),
    }
    outputs: ClassVar[dict[str, type[Message]]] = {"teleop": Twist}

    @dataclass
    class Params:
        """``port`` 0 takes a free one; ``host`` loopback unless the robot's network should see
        it; ``rate`` how often client twists are published (and the mounts' transforms sent)."""

        robot: str = "scooter"
        port: int = DEFAULT_PORT
        host: str = "127.0.0.1"
        rate: Hz = 20.0
        jpeg_quality: int = 80
        name: str = "ima"
        teleop: bool = False  # clients may drive (the Teleop panel), through the drive's arbiter
        origins: list[str] = field(default_factory=list)  # browser origins allowed besides ours
        remote: bool = False  # serve on a host that is not loopback (said loudly at start)

    @classmethod
    def attach(cls, graph: GraphBuilder, /, **options: Any) -> GraphBuilder:
        """:func:`attach_foxglove`, for callers that know the agent only by its kind
        (:meth:`ima.builder.GraphBuilder.attach`)."""
        return attach_foxglove(graph, **options)

    def setup(self) -> None:
        try:
            import foxglove
            from foxglove.websocket import Capability
        except ImportError:
            raise ImaError(
                "--foxglove needs the foxglove-sdk package", hint='pip install "ima-scooter[live]"'
            ) from None

        from agents.environment.foxglove_door import FrontDoor, hidden_loopback, loopback_only

        p = self.params
        if not loopback_only(p.host):
            if not p.remote:
                raise ImaError(
                    f"the Foxglove server would listen on {p.host}, beyond this machine",
                    key=f"{self.name}.host",
                    hint="serve on 127.0.0.1 (and reach it over ssh -L), or set remote: true",
                )
            self.log.warning(
                "Foxglove: serving on %s: every host that reaches it may watch%s",
                p.host,
                " and DRIVE the robot" if p.teleop else "",
            )
        self.robot: Robot = load_robot(p.robot)
        self.teleop_topic = self.robot.teleop_topic
        self.counts = ServerCounts()
        self._pending: deque[Twist] = deque(maxlen=MAX_PENDING)
        self._client_channels: dict[tuple[int, int], tuple[str, str]] = {}
        self._lock = threading.Lock()
        self._last_warning: dict[str, float] = {}
        self.context = foxglove.Context()
        topics = self.robot.topics
        self.channels: dict[str, Any] = {}
        for name, cls, topic in (
            ("laser", LaserScan, topics.get("laser", "/laser")),
            ("camera", CompressedImage, topics.get("camera", "/camera")),
            ("pose", Pose2D, "/pose"),
            ("odom", Odometry, topics.get("odom", "/odom")),
            ("cmd", Twist, topics["cmd"]),
            ("features", Features, "/ima/features"),
        ):
            c = codec_for(cls)
            schema = foxglove.Schema(name=c.schema_name, encoding="jsonschema", data=c.schema_bytes)
            self.channels[name] = foxglove.Channel(
                topic, schema=schema, message_encoding="json", context=self.context
            )
        tf = codec_for(FrameTransforms)  # the recording's schema: one for the tree, everywhere
        self.channels["tf"] = foxglove.Channel(
            "/tf",
            schema=foxglove.Schema(
                name=tf.schema_name, encoding="jsonschema", data=tf.schema_bytes
            ),
            message_encoding="json",
            context=self.context,
        )
        self.channels["state"] = foxglove.Channel(
            "/ima/state",
            schema=_schema(foxglove, STATE_SCHEMA),
            message_encoding="json",
            context=self.context,
        )
        self.channels["network"] = foxglove.Channel(
            "/ima/network",
            schema=_schema(foxglove, NETWORK_SCHEMA),
            message_encoding="json",
            context=self.context,
        )
        self._network_seen: str | None = None
        for inner in (hidden_loopback(), "127.0.0.1"):  # where 127/8 is not all loopback
            try:
                self.server = foxglove.start_server(
                    name=p.name,
                    host=inner,
                    port=0,
                    capabilities=[Capability.ClientPublish] if p.teleop else [],
                    supported_encodings=["json", "cdr"],
                    # the callbacks of the capabilities advertised; the protocol lists them all
                    server_listener=_Listener(self),  # type: ignore[arg-type]
                    context=self.context,
                )
                break
            except Exception as exc:  # the SDK raises its own error types
                error = exc
        else:
            raise ImaError(f"cannot start the Foxglove server: {error}", key="--foxglove")
        self.door = FrontDoor(
            p.host,
            p.port,
            (inner, int(self.server.port)),
            origins=p.origins,
            on_refuse=self._refuse,
        )
        try:
            self.port = self.door.start()
        except ImaError:
            self.server.stop()
            raise
        self.epoch = self._wall_epoch()
        self.log.info(
            "Foxglove: open ws://%s:%d in the app (teleop %s)",
            p.host,
            self.port,
            f"on {self.teleop_topic}" if p.teleop else "off",
        )
        self._mounts_at = -math.inf

    def _wall_epoch(self) -> float:
        """Wall-clock time at graph time 0 (as the recorder's): a simulated clock's offset, 0
        for a graph on the wall clock already."""
        offset = time.time() - self.now()
        return offset if offset > 1.0 else 0.0

    def teardown(self) -> None:
        self.door.stop()
        self.server.stop()

    # --- the graph's topics out ------------------------------------------------------------------
    def _log(self, name: str, obj: Any, stamp: float | None = None) -> None:
        """Log ``obj`` at ``stamp`` (graph s) on the wall-clock epoch; now without one."""
        wall = time.time() if stamp is None or not math.isfinite(stamp) else self.epoch + stamp
        self.channels[name].log(obj, log_time=max(0, int(wall * 1e9)))
        self.counts.logged[name] += 1

    def _encode(self, cls: type[Message], msg: Message) -> Any:
        return codec_for(cls).encode(msg, self.epoch)

    def on_laser(self, msg: LaserScan) -> None:
        self._log("laser", self._encode(LaserScan, msg), msg.header.stamp)

    def on_camera(self, msg: Message) -> None:
        if isinstance(msg, Image):
            if msg.data.ndim != 3 or not msg.data.size:
                return
            msg = encode_jpeg(msg.data, msg.header, self.params.jpeg_quality)
        if isinstance(msg, CompressedImage):
            self._log("camera", self._encode(CompressedImage, msg), msg.header.stamp)

    def on_pose(self, msg: Pose2D) -> None:
        stamp = msg.header.stamp
        self._log("pose", self._encode(Pose2D, msg), stamp)
        parent = msg.header.frame_id or "world"
        base = self.robot.base.frame_id
        tf = {"parent": parent, "child": base, "x": msg.x, "y": msg.y, "yaw": msg.theta}
        self._log("tf", transforms_payload(self.epoch + stamp, [tf]), stamp)

    def on_odom(self, msg: Odometry) -> None:
        self._log("odom", self._encode(Odometry, msg), msg.header.stamp)

    def on_cmd(self, msg: Twist) -> None:
        self._log("cmd", self._encode(Twist, msg), msg.header.stamp)

    def on_features(self, msg: Features) -> None:
        self._log("features", self._encode(Features, msg), msg.header.stamp)

    def on_state(self, msg: StateEvent) -> None:
        change = state_change(msg)
        if change is None:
            self._network(msg)
            return
        self._log(
            "state",
            {
                "time": change.time,
                "state": change.state,
                "previous": change.previous,
                "trigger": str(change.trigger),
                "boundary": change.boundary,
                "fired": list(change.fired),
                "evidence": json.loads(json.dumps(change.evidence, default=_plain)),
            },
            change.time,
        )

    def _network(self, msg: StateEvent) -> None:
        """A network run's view (from the sequencer's heartbeat), sent when it changes."""
        belief = msg.evidence.get("belief")
        view = belief.get("network") if isinstance(belief, dict) else None
        if not isinstance(view, dict):
            return
        text = json.dumps(view, sort_keys=True, default=_plain)
        if text == self._network_seen:
            return
        self._network_seen = text
        out = {"time": msg.header.stamp, "state": msg.state, **json.loads(text)}
        self._log("network", out, msg.header.stamp)

    def _mounts(self) -> None:
        """``base_link`` -> each sensor's frame, from the description (static, sent each s)."""
        base = self.robot.base.frame_id
        now = time.time()
        tfs = [
            {"parent": base, "child": s.frame_id, "x": s.mount.x, "y": s.mount.y,
             "z": s.mount.z, "yaw": s.mount.yaw}
            for s in self.robot.present.values()
        ]  # fmt: skip
        self._log("tf", transforms_payload(now, tfs))

    # --- clients' teleop in ----------------------------------------------------------------------
    def client_advertised(self, client: int, channel: Any) -> None:
        with self._lock:
            self._client_channels[(client, channel.id)] = (channel.topic, channel.encoding)
        if not self.params.teleop:
            self._refuse("teleop", f"client {client} advertised '{channel.topic}': teleop is off")
        elif channel.topic != self.teleop_topic:
            self._refuse(
                "topic",
                f"client {client} advertised '{channel.topic}': only {self.teleop_topic} is taken",
            )

    def client_unadvertised(self, client: int, channel_id: int) -> None:
        with self._lock:
            self._client_channels.pop((client, channel_id), None)

    def client_message(self, client: int, channel_id: int, data: bytes) -> None:
        with self._lock:
            topic, encoding = self._client_channels.get((client, channel_id), ("", ""))
        if not self.params.teleop:
            self._refuse("teleop", f"client {client}: teleop is off (--foxglove-teleop)")
            return
        if topic != self.teleop_topic:
            self._refuse("topic", f"client {client} published on '{topic or channel_id}': dropped")
            return
        try:
            twist = parse_twist(data, encoding)
        except ImaError as exc:
            self._refuse("payload", f"client {client}: {exc}")
            return
        with self._lock:
            self._pending.append(twist)

    def _refuse(self, why: str, text: str) -> None:
        self.counts.refused[why] += 1
        now = time.monotonic()
        if now - self._last_warning.get(why, -math.inf) >= LOG_INTERVAL:
            self._last_warning[why] = now
            self.log.warning("%s (%d refused so far)", text, self.counts.refused[why])

    def tick(self) -> None:
        with self._lock:
            pending = list(self._pending)
            self._pending.clear()
        for twist in pending:
            self.publish("teleop", twist)
            self.counts.teleop += 1
        now = time.monotonic()
        if now - self._mounts_at >= 1.0:
            self._mounts_at = now
            self._mounts()


def parse_twist(data: bytes, encoding: str) -> Twist:
    """A finite ``geometry_msgs/Twist`` from a client, JSON or CDR; ImaError otherwise."""
    if encoding == "json":
        try:
            obj = json.loads(bytes(data))
            v = float(obj["linear"]["x"])
            omega = float(obj["angular"]["z"])
        except (ValueError, TypeError, KeyError, UnicodeDecodeError) as exc:
            raise ImaError(f"not a geometry_msgs/Twist in JSON ({exc!r})") from None
    elif encoding == "cdr":
        from ima.recording.ros2_codec import BadPayload, typestore
        from ima.recording.ros_messages import reader_for

        try:
            ros = typestore().deserialize_cdr(bytes(data), "geometry_msgs/msg/Twist")
        except Exception as exc:
            raise BadPayload(f"not a geometry_msgs/Twist in CDR ({exc})") from None
        read = reader_for("teleop", "geometry_msgs/msg/Twist")(ros, 0.0)  # the one mapping's
        v, omega = read.v, read.omega
    else:
        raise ImaError(f"encoding '{encoding}' is not read (json or cdr)")
    if not (math.isfinite(v) and math.isfinite(omega)):
        raise ImaError("a non-finite twist")
    return Twist(v=v, omega=omega)


class _Listener:
    """The SDK's server callbacks, handed to the agent (those it has no use for do nothing)."""

    def __init__(self, agent: FoxgloveAgent) -> None:
        self.agent = agent

    def on_subscribe(self, client: Any, channel: Any) -> None:
        self.agent.log.debug("client %s subscribed to %s", client.id, channel.topic)

    def on_unsubscribe(self, client: Any, channel: Any) -> None:
        self.agent.log.debug("client %s unsubscribed from %s", client.id, channel.topic)

    def on_client_advertise(self, client: Any, channel: Any) -> None:
        self.agent.client_advertised(client.id, channel)

    def on_client_unadvertise(self, client: Any, client_channel_id: int) -> None:
        self.agent.client_unadvertised(client.id, client_channel_id)

    def on_message_data(self, client: Any, client_channel_id: int, data: bytes) -> None:
        self.agent.client_message(client.id, client_channel_id, data)


def _schema(foxglove: Any, schema: dict[str, Any]) -> Any:
    return foxglove.Schema(
        name=schema["title"], encoding="jsonschema", data=json.dumps(schema).encode()
    )


def transforms_payload(stamp: float, transforms: list[dict[str, Any]]) -> Any:
    """The ``/tf`` message of transforms at ``stamp`` (s since the Unix epoch), each
    ``{parent, child, x, y, z, yaw}``: encoded by the recording's ``foxglove.FrameTransforms``
    codec, so the server and the MCAP files carry one schema."""
    msg = FrameTransforms(header=Header(stamp=stamp), transforms=transforms)
    return codec_for(FrameTransforms).encode(msg, 0.0)


def _plain(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    return str(obj)


# --- putting the server in a graph --------------------------------------------------------------

_SENSORS = ("laser", "camera", "pose", "odom")


def attach_foxglove(
    graph: GraphBuilder,
    port: int = DEFAULT_PORT,
    host: str = "127.0.0.1",
    name: str = "foxglove",
    *,
    teleop: bool = False,
    origins: list[str] | None = None,
) -> GraphBuilder:
    """Add the server to a graph being built: each of its inputs fed by the first agent with an
    output of that name and type (the robot's own agents first, the drive's ``cmd``, the
    sequencer's ``state``, the features).

    Args:
        graph: the graph to add to (changed in place).
        port: the port people connect to.
        host: where the server listens (loopback; another address needs ``remote: true``).
        name: the agent's name.
        teleop: clients may drive: the server's ``teleop`` is wired to the drive's teleop layer
            (when that layer is free), one more input to its arbiter, under its deadman.
        origins: browser origins allowed besides the Foxglove app's and this machine's pages.

    Returns:
        ``graph``.

    Raises:
        ImaError: if the graph already has an agent called ``name``.
    """
    if name in graph.agents:
        raise ImaError(f"the graph already has an agent '{name}'", key="--foxglove")
    classes = {n: graph.class_of(n) for n in graph.agents}
    params: dict[str, Any] = {
        "port": int(port),
        "host": host,
        "teleop": bool(teleop),
        "origins": list(origins or []),
    }
    if graph.robot is None:  # the robot the graph's agents name, where it has no graph robot
        named = [graph.params_of(n).get("robot") for n in classes]
        robot = next((r for r in named if r is not None), None)
        if robot is not None:
            params["robot"] = robot
    ordered = sorted(classes, key=lambda n: classes[n].kind is not AgentKind.RESOURCE)
    inputs: dict[str, str] = {}
    for input_name, declared in FoxgloveAgent.inputs.items():
        for agent in ordered:
            out = classes[agent].outputs.get(input_name)
            if out is None:
                continue
            if declared.type is Message or out is declared.type:
                inputs[input_name] = f"{agent}/{input_name}"
                break
    graph.add(name, "foxglove", rate=20.0, params=params, inputs=inputs)
    if not teleop:
        return graph
    for agent in classes:
        if graph.kind_of(agent) != "drive":
            continue
        layers = graph.params_of(agent).get("layers", ["teleop", "auto", "wander"])
        if "teleop" in layers and "teleop" not in graph.inputs_of(agent):
            graph.connect(agent, "teleop", f"{name}/teleop")
    return graph
