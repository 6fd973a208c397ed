"""The Foxglove server agent, spoken to with a plain WebSocket client over the Foxglove WebSocket
protocol: scans and frames come out, a teleop Twist moves the simulated robot through the drive,
and a client publishing elsewhere or sending garbage is refused."""

from __future__ import annotations

import asyncio
import json
import socket
import struct
import threading
import time
from typing import Any

import pytest
import websockets

from agents.environment.foxglove import attach_foxglove, parse_twist
from ima.builder import GraphBuilder
from ima.errors import ImaError
from ima.graph import Graph
from ima.inline import InlineRunner
from ima.messages import Message, Pose2D

SUBPROTOCOLS = ["foxglove.websocket.v1", "foxglove.sdk.v1"]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def sim_graph(port: int) -> Graph:
    data: dict[str, Any] = {
        "graph": "foxglove-test",
        "clock": "sim",
        "clock_owner": "simulator",
        "agents": {
            "simulator": {
                "kind": "simulator",
                "rate": 30,
                "params": {
                    "world": "fgh3",
                    "start": [3.0, 0.0, 0.0],
                    "people": False,
                    "rates": {"laser": 10, "camera": 3, "pose": 10, "odom": 10, "sonar": 10},
                },
                "inputs": {"cmd": "drive/cmd"},
            },
            "drive": {
                "kind": "drive",
                "rate": 20,
                "params": {"layers": ["teleop"]},
                "inputs": {"laser": "simulator/laser", "sonar": "simulator/sonar"},
            },
        },
    }
    return attach_foxglove(GraphBuilder.from_dict(data), port, teleop=True).build()


class Client:
    """A Foxglove WebSocket client: subscribe by topic, advertise and publish."""

    def __init__(self, port: int, poses: list[Pose2D]) -> None:
        self.port = port
        self.poses = poses
        self.received: dict[str, list[Any]] = {}
        self.x_before_teleop = self.x_after_teleop = float("nan")
        self.error: BaseException | None = None

    def run(self) -> None:
        try:
            asyncio.run(self._main())
        except BaseException as exc:  # reported by the test
            self.error = exc

    async def _main(self) -> None:
        url = f"ws://127.0.0.1:{self.port}"
        async with websockets.connect(url, subprotocols=SUBPROTOCOLS) as ws:
            channels: dict[str, dict[str, Any]] = {}
            while not {"/laser", "/camera"} <= set(channels):
                msg = await ws.recv()
                if isinstance(msg, str):
                    obj = json.loads(msg)
                    if obj.get("op") == "advertise":
                        channels.update({c["topic"]: c for c in obj["channels"]})
            assert channels["/laser"]["schemaName"] == "foxglove.LaserScan"
            subs = {1: "/laser", 2: "/camera"}
            await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                {"id": i, "channelId": channels[t]["id"]} for i, t in subs.items()]}))  # fmt: skip
            await ws.send(json.dumps({"op": "advertise", "channels": [
                {"id": 10, "topic": "/teleop", "encoding": "json",
                 "schemaName": "geometry_msgs/msg/Twist"},
                {"id": 11, "topic": "/cmd", "encoding": "json",
                 "schemaName": "geometry_msgs/msg/Twist"},
            ]}))  # fmt: skip
            forward = json.dumps({"linear": {"x": 0.4, "y": 0, "z": 0},
                                  "angular": {"x": 0, "y": 0, "z": 0}}).encode()  # fmt: skip
            reader = asyncio.create_task(self._read(ws, subs))
            for _ in range(10):  # not the teleop topic, then garbage on it: neither moves it
                await ws.send(b"\x01" + struct.pack("<I", 11) + forward)
                await ws.send(b"\x01" + struct.pack("<I", 10) + b"{not json")
                await asyncio.sleep(0.1)
            self.x_before_teleop = self.poses[-1].x
            for _ in range(20):
                await ws.send(b"\x01" + struct.pack("<I", 10) + forward)
                await asyncio.sleep(0.1)
            self.x_after_teleop = self.poses[-1].x
            reader.cancel()

    async def _read(self, ws: Any, subs: dict[int, str]) -> None:
        while True:
            msg = await ws.recv()
            if isinstance(msg, bytes) and msg[0] == 0x01:
                sub, _ = struct.unpack_from("<IQ", msg, 1)
                self.received.setdefault(subs[sub], []).append(json.loads(msg[13:]))


def test_a_websocket_client_watches_and_drives_through_the_teleop_layer():
    port = free_port()
    graph = sim_graph(port)
    poses: list[Pose2D] = []
    client = Client(port, poses)
    thread = threading.Thread(target=client.run, daemon=True)
    with InlineRunner(graph) as runner:

        def on_pose(msg: Message) -> None:
            assert isinstance(msg, Pose2D)
            poses.append(msg)

        runner.subscribe("simulator/pose", on_pose)
        wall0 = time.monotonic()

        def paced() -> bool:  # the simulated clock at the wall's pace, as a person watches
            delay = wall0 + runner.time - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            if not thread.is_alive() and poses:
                if thread.ident is None:
                    thread.start()
                else:
                    return True
            return False

        runner.run(until=paced, max_time=20.0)
        fox = runner.agents["foxglove"]
    thread.join(2.0)
    assert client.error is None, repr(client.error)
    scans = client.received["/laser"]
    assert len(scans) >= 10 and all(len(s["ranges"]) == 181 for s in scans)
    assert client.received["/camera"][0]["format"] == "jpeg"
    assert abs(client.x_before_teleop - 3.0) < 0.02  # /cmd and garbage moved nothing
    assert client.x_after_teleop - client.x_before_teleop > 0.4  # 2 s at up to 0.4 m/s
    assert fox.counts.teleop >= 15
    assert fox.counts.refused["topic"] >= 10 and fox.counts.refused["payload"] >= 10


def test_the_server_binds_to_loopback_and_wires_the_teleop_layer():
    graph = sim_graph(0)
    assert graph.agents["foxglove"].params.host == "127.0.0.1"
    assert graph.agents["drive"].inputs["teleop"].address == "foxglove/teleop"
    assert {c.address for c in graph.agents["foxglove"].inputs.values()} >= {
        "simulator/laser", "simulator/camera", "simulator/pose", "drive/cmd"}  # fmt: skip


@pytest.mark.parametrize(
    "data, encoding",
    [
        (b'{"linear": {"x": "fast"}, "angular": {"z": 0}}', "json"),
        (b'{"linear": {"x": NaN}, "angular": {"z": 0}}', "json"),
        (b'{"angular": {"z": 1}}', "json"),
        (b"\xff\xfe", "json"),
        (b"\x00\x01\x00\x00\x01", "cdr"),
        (b'{"linear": {"x": 1}, "angular": {"z": 0}}', "protobuf"),
    ],
)
def test_garbage_twists_are_refused(data, encoding):
    with pytest.raises(ImaError):
        parse_twist(data, encoding)


def test_a_cdr_twist_is_read():
    from ima.messages import Twist
    from ima.recording.ros2_codec import codec
    from ima.robot import load_robot

    payload = codec(load_robot("scooter"), "cmd").encode(Twist(v=0.3, omega=-0.2))
    twist = parse_twist(payload, "cdr")
    assert (twist.v, twist.omega) == (0.3, -0.2)


def test_run_teach_and_launch_attach_the_server():
    from ima.cli import _with_foxglove
    from ima.graph import load_graph

    watched = _with_foxglove(load_graph("sim-repeat"), 0, teleop=False)
    assert watched.agents["foxglove"].inputs["state"].address == "sequencer/state"
    assert "teleop" not in watched.agents["drive"].inputs  # nobody drives unless asked
    assert watched.agents["foxglove"].params.teleop is False
    launched = _with_foxglove(load_graph("sim-repeat"), 0, teleop=True)
    assert launched.agents["drive"].inputs["teleop"].address == "foxglove/teleop"
    graph = load_graph("zenoh-repeat")
    wired = attach_foxglove(GraphBuilder.from_graph(graph), 0, teleop=True).build()
    assert wired.agents["foxglove"].inputs["laser"].address == "link/laser"
    assert wired.agents["drive"].inputs["teleop"].address == "foxglove/teleop"


def test_launch_with_foxglove_paces_the_simulator_to_the_wall_clock():
    from ima.cli import _paced
    from ima.graph import load_graph

    paced = _paced(load_graph("sim-repeat"))
    assert paced.agents["simulator"].params.realtime is True
    assert load_graph("sim-repeat").agents["simulator"].params.realtime is False


def test_a_paced_simulator_waits_for_the_wall_clock_and_never_sprints(monkeypatch):
    import agents.resource.simulator as simulator

    wall = [100.0]
    slept: list[float] = []
    monkeypatch.setattr(simulator.time, "monotonic", lambda: wall[0])
    monkeypatch.setattr(
        simulator.time, "sleep", lambda s: (slept.append(s), wall.__setitem__(0, wall[0] + s))
    )
    agent = object.__new__(simulator.SimulatorAgent)
    agent._wall_start = None
    agent._pace(1 / 30)  # the first step sets the start: no wait
    wall[0] += 0.001  # the step took 1 ms of a 33 ms step
    agent._pace(2 / 30)
    assert slept == [pytest.approx(1 / 30 - 0.001)]
    wall[0] += 5.0  # a stall: 5 s behind
    agent._pace(3 / 30)
    agent._pace(4 / 30)
    assert slept[1:] == [pytest.approx(1 / 30)]  # restarted from the stall, no catching up


def test_the_tree_goes_out_in_the_recordings_one_schema():
    from agents.environment import foxglove
    from ima.recording.schemas import FrameTransforms, codec_for

    assert not hasattr(foxglove, "FRAME_TRANSFORMS_SCHEMA")  # no second copy of the schema
    codec = codec_for(FrameTransforms)
    sent = foxglove.transforms_payload(
        1.5e9 + 0.5, [{"parent": "odom", "child": "base_link", "x": 1.0, "y": -2.0, "yaw": 3.0}]
    )
    assert sent["transforms"][0]["timestamp"] == {"sec": 1_500_000_000, "nsec": 500_000_000}
    back = codec.decode(json.loads(json.dumps(sent)), 0.0)
    assert isinstance(back, FrameTransforms)
    (tf,) = back.transforms
    assert (tf["parent"], tf["child"]) == ("odom", "base_link")
    assert (tf["x"], tf["y"], tf["z"]) == (1.0, -2.0, 0.0)
    assert tf["yaw"] == pytest.approx(3.0, abs=1e-12)
