"""Figures of the live side: the Zenoh link's round trip and throughput, and Foxglove's fan-out.

In one run, on loopback:

* **round trip**: a Twist out, the odometry it causes back. A responder process plays the
  robot's base (each ``geometry_msgs/Twist`` on ``cmd`` answered at once by a ``nav_msgs/Odometry``
  carrying its speed on ``odom``, CDR both ways). Bare eclipse-zenoh: this process puts the Twist
  and waits for the odometry. Through the link: a probe agent in a process graph publishes the
  Twist to the link agent's ``cmd`` (the drive's place) and times the odometry that comes back on
  the link's ``odom``. Interleaved rounds of both; medians.
* **scan throughput**: a robot process publishes ``count`` LaserScans (Scooter's 181 beams) as
  fast as Zenoh takes them (congestion control: block, so none is dropped at the sender); a
  counting agent behind the link takes every one (a queue input). Scans/s from the first to the
  last arrival; what the counter did not get and the link did not report is ``dropped
  unreported``.
* **Foxglove fan-out**: a source agent publishes scans and camera frames at several times
  Scooter's rates (laser 10 Hz, camera 3 Hz) into the Foxglove server agent, with 1 and then 4
  WebSocket clients (another process) subscribed to both; messages/s delivered to all clients,
  each client's rate against the robot's, and what was logged but never delivered.

    python benchmarks/live.py [--pings 300] [--rounds 5] [--scans 3000] [--seconds 5]

The last line is one JSON object: ``zenoh_link_rtt_us``, ``bare_zenoh_rtt_us``,
``zenoh_scans_per_s``, ``foxglove_4_clients_msgs_per_s``, ``dropped_unreported`` and the rest.
"""

from __future__ import annotations

import argparse
import asyncio
import io
import json
import math
import multiprocessing as mp
import socket
import statistics
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from agents.resource.simulator import laser_scan
from agents.resource.zenoh_session import open_session
from ima.agent import Agent, AgentKind, Input
from ima.builder import GraphBuilder
from ima.graph import Graph
from ima.inline import InlineRunner
from ima.launcher import Launcher
from ima.messages import Image, LaserScan, Message, Odometry, Status, Twist
from ima.recording.ros2_codec import codec
from ima.robot import load_robot
from ima.tap import Tap

ROBOT = load_robot("scooter")
HERE = Path(__file__).resolve().parent


def free_endpoint() -> str:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{s.getsockname()[1]}"


# --- the robot's side ------------------------------------------------------------------------


def responder(endpoint: str, ready: Any, stop: Any) -> None:
    """The base: every Twist on ``cmd`` answered at once with Odometry (v = the Twist's v)."""
    import zenoh

    session = open_session(listen=[endpoint])
    twist, odom = codec(ROBOT, "cmd"), codec(ROBOT, "odom")
    pub = session.declare_publisher("odom", congestion_control=zenoh.CongestionControl.BLOCK)

    def on_cmd(sample: Any) -> None:
        t = twist.decode(sample.payload.to_bytes())
        assert isinstance(t, Twist)
        pub.put(odom.encode(Odometry(v=t.v, omega=t.omega)))

    sub = session.declare_subscriber("cmd", on_cmd)
    ready.set()
    stop.wait()
    sub.undeclare()
    session.close()


def scan_robot(endpoint: str, count: int, ready: Any, go: Any, done: Any) -> None:
    """Publish ``count`` scans as fast as Zenoh takes them, once told to."""
    import zenoh

    session = open_session(listen=[endpoint])
    scan = codec(ROBOT, "laser")
    payloads = [
        scan.encode(laser_scan(ROBOT.sensors.laser, np.full(181, 1.0 + (i % 50) * 0.1)))
        for i in range(50)
    ]
    pub = session.declare_publisher("laser", congestion_control=zenoh.CongestionControl.BLOCK)
    ready.set()
    go.wait()
    for i in range(count):
        pub.put(payloads[i % 50])
    done.set()
    time.sleep(2.0)  # the last scans on their way
    session.close()


# --- agents of the measured graphs ---------------------------------------------------------------


class RttProbe(Agent):
    """Sends a Twist whose ``v`` numbers it and times the Odometry with that ``v`` coming back;
    writes the round trips (s) to ``out`` at teardown."""

    kind = AgentKind.SEQUENCE
    inputs: ClassVar[dict[str, Input]] = {"odom": Input(Odometry, policy="queue", depth=100)}
    outputs: ClassVar[dict[str, type[Message]]] = {"cmd": Twist}

    @dataclass
    class Params:
        out: str = ""
        pings: int = 400
        rate: float = 100.0

    def setup(self) -> None:
        self.rtts: list[float] = []
        self.sent_at: dict[int, float] = {}
        self.n = 0
        self.warm = 20

    def tick(self) -> None:
        if self.sent_at or self.n >= self.params.pings + self.warm:
            if self.sent_at and time.perf_counter() - min(self.sent_at.values()) > 1.0:
                self.sent_at.clear()  # lost (counted below as not returned)
            return
        self.n += 1
        self.sent_at[self.n] = time.perf_counter()
        self.publish("cmd", Twist(v=float(self.n), omega=0.0))

    def on_odom(self, msg: Odometry) -> None:
        t0 = self.sent_at.pop(round(msg.v), None)
        if t0 is not None and round(msg.v) > self.warm:
            self.rtts.append(time.perf_counter() - t0)
        if self.n >= self.params.pings + self.warm and not self.sent_at:
            self.stop_graph("pings done")

    def teardown(self) -> None:
        Path(self.params.out).write_text(json.dumps({"rtts": self.rtts, "sent": self.n}))


class ScanCounter(Agent):
    """Takes every scan (a queue input) and writes the count and the arrival span at teardown."""

    kind = AgentKind.SEQUENCE
    inputs: ClassVar[dict[str, Input]] = {"laser": Input(LaserScan, policy="queue", depth=100000)}
    outputs: ClassVar[dict[str, type[Message]]] = {}

    @dataclass
    class Params:
        out: str = ""

    def setup(self) -> None:
        self.count = 0
        self.first = self.last = 0.0

    def on_laser(self, msg: LaserScan) -> None:
        now = time.perf_counter()
        if not self.count:
            self.first = now
        self.count += 1
        self.last = now

    def teardown(self) -> None:
        Path(self.params.out).write_text(
            json.dumps({"count": self.count, "span": self.last - self.first})
        )


class SensorSource(Agent):
    """Scans and raw camera frames at ``laser_hz`` and ``camera_hz``, for the Foxglove server."""

    kind = AgentKind.RESOURCE
    inputs: ClassVar[dict[str, Input]] = {}
    outputs: ClassVar[dict[str, type[Message]]] = {"laser": LaserScan, "camera": Image}

    @dataclass
    class Params:
        laser_hz: float = 100.0
        camera_hz: float = 30.0
        rate: float = 200.0

    def setup(self) -> None:
        rng = np.random.default_rng(0)
        self.frame = rng.integers(0, 255, (120, 160, 3), dtype=np.uint8)
        self.frame[::8] = 0  # some structure for the JPEG encoder
        self.t0: float | None = None
        self.sent = {"laser": 0, "camera": 0}

    def tick(self) -> None:
        now = time.perf_counter()
        if self.t0 is None:
            self.t0 = now
        t = now - self.t0
        p = self.params
        while self.sent["laser"] < t * p.laser_hz:
            self.sent["laser"] += 1
            self.publish("laser", laser_scan(ROBOT.sensors.laser, np.full(181, 2.0)))
        while self.sent["camera"] < t * p.camera_hz:
            self.sent["camera"] += 1
            self.publish("camera", Image(data=self.frame))


# --- the figures -------------------------------------------------------------------------------


def bare_rtts(endpoint: str, pings: int) -> list[float]:
    """Twist out, Odometry back, on a bare Zenoh session of this process."""
    session = open_session(connect=[endpoint])
    twist, odom = codec(ROBOT, "cmd"), codec(ROBOT, "odom")
    got = threading.Event()
    seen: list[float] = []

    def on_odom(sample: Any) -> None:
        msg = odom.decode(sample.payload.to_bytes())
        assert isinstance(msg, Odometry)
        seen.append(msg.v)
        got.set()

    sub = session.declare_subscriber("odom", on_odom)
    pub = session.declare_publisher("cmd")
    time.sleep(0.5)
    out = []
    for i in range(pings + 20):
        got.clear()
        t0 = time.perf_counter()
        pub.put(twist.encode(Twist(v=float(i), omega=0.0)))
        if got.wait(1.0) and i >= 20:
            out.append(time.perf_counter() - t0)
        time.sleep(0.005)
    sub.undeclare()
    session.close()
    return out


def link_rtts(endpoint: str, pings: int) -> tuple[list[float], int]:
    out = Path(tempfile.mkdtemp(prefix="ima-live-")) / "rtt.json"
    graph = Graph.from_dict(
        {
            "graph": "bench-link-rtt",
            "unsafe_wiring": True,  # the probe measures the link itself, no robot moves
            "agents": {
                "link": {
                    "kind": "zenoh-link",
                    "rate": 10,
                    "params": {"connect": [endpoint], "streams": ["odom"], "stale_after": 60.0},
                    "inputs": {"cmd": "probe/cmd"},
                },
                "probe": {
                    "kind": "live:RttProbe",
                    "rate": 200,
                    "params": {"out": str(out), "pings": pings},
                    "inputs": {"odom": "link/odom"},
                },
            },
        }
    )
    result = Launcher(graph, io.StringIO()).run(timeout=120)
    data = json.loads(out.read_text())
    if result.exit_code:
        print(result.reason, file=sys.stderr)
    return data["rtts"], data["sent"]


def scan_throughput(count: int) -> dict[str, Any]:
    endpoint = free_endpoint()
    ctx = mp.get_context("spawn")
    ready, go, done = ctx.Event(), ctx.Event(), ctx.Event()
    robot = ctx.Process(target=scan_robot, args=(endpoint, count, ready, go, done))
    robot.start()
    ready.wait(30)
    out = Path(tempfile.mkdtemp(prefix="ima-live-")) / "scans.json"
    graph = Graph.from_dict(
        {
            "graph": "bench-link-scans",
            "agents": {
                "link": {
                    "kind": "zenoh-link",
                    "rate": 10,
                    "params": {"connect": [endpoint], "streams": ["laser"], "stale_after": 60.0},
                },
                "counter": {
                    "kind": "live:ScanCounter",
                    "params": {"out": str(out)},
                    "inputs": {"laser": "link/laser"},
                },
            },
        }
    )
    launcher = Launcher(graph, io.StringIO())
    statuses: list[Status] = []
    tap = Tap(launcher.ends)
    tap.subscribe("link/status", lambda m: statuses.append(m) if isinstance(m, Status) else None)
    holder: dict[str, Any] = {}

    def launch() -> None:
        holder["result"] = launcher.run(timeout=120)

    with tap:
        thread = threading.Thread(target=launch)
        thread.start()
        deadline = time.monotonic() + 60
        while not statuses and time.monotonic() < deadline:  # the link is up and live
            time.sleep(0.1)
        time.sleep(1.0)
        go.set()
        done.wait(120)
        time.sleep(3.0)  # the link's last status, every scan delivered
        launcher.signalled = "the benchmark"
        thread.join(30)
    robot.join(10)
    data = json.loads(out.read_text())
    link = statuses[-1].data if statuses else {}
    reported = sum(link.get("dropped", {}).values()) + sum(link.get("early", {}).values())
    return {
        "sent": count,
        "received": data["count"],
        "link_received": link.get("received", {}).get("laser", 0),
        "reported_dropped": reported,
        "scans_per_s": data["count"] / data["span"] if data["span"] > 0 else 0.0,
        "dropped_unreported": max(0, count - data["count"] - reported),
    }


def foxglove_clients(port: int, clients: int, seconds: float, queue: Any) -> None:
    """``clients`` WebSocket clients subscribed to the laser and the camera: counts per client."""
    import websockets

    async def one(i: int) -> dict[str, int]:
        counts = {"/laser": 0, "/camera": 0}
        async with websockets.connect(
            f"ws://127.0.0.1:{port}",
            subprotocols=["foxglove.websocket.v1", "foxglove.sdk.v1"],
            max_size=None,
        ) as ws:
            channels: dict[str, int] = {}
            while not {"/laser", "/camera"} <= set(channels):
                msg = await ws.recv()
                if isinstance(msg, str):
                    obj = json.loads(msg)
                    if obj.get("op") == "advertise":
                        channels.update({c["topic"]: c["id"] for c in obj["channels"]})
            subs = {1: "/laser", 2: "/camera"}
            await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                {"id": k, "channelId": channels[t]} for k, t in subs.items()]}))  # fmt: skip
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                try:
                    msg = await asyncio.wait_for(ws.recv(), end - time.monotonic())
                except TimeoutError:
                    break
                if isinstance(msg, bytes) and msg[0] == 0x01:
                    counts[subs[int.from_bytes(msg[1:5], "little")]] += 1
        return counts

    async def main() -> list[dict[str, int]]:
        return list(await asyncio.gather(*(one(i) for i in range(clients))))

    queue.put(asyncio.run(main()))


def done(proc: Any, wall0: float) -> bool:
    return not proc.is_alive() and time.monotonic() - wall0 > 3.0


def fan_out(clients: int, seconds: float, laser_hz: float, camera_hz: float) -> dict[str, Any]:
    from agents.environment.foxglove import attach_foxglove

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = int(s.getsockname()[1])
    data: dict[str, Any] = {
        "graph": "bench-foxglove",
        "agents": {
            "source": {
                "kind": "live:SensorSource",
                "rate": 400,
                "params": {"laser_hz": laser_hz, "camera_hz": camera_hz},
            }
        },
    }
    graph = attach_foxglove(GraphBuilder.from_dict(data), port).build()
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    proc = ctx.Process(target=foxglove_clients, args=(port, clients, seconds, queue))
    with InlineRunner(graph) as runner:
        proc.start()
        wall0 = time.monotonic()
        runner.run(max_time=seconds + 30.0, until=lambda: done(proc, wall0))
        counts = queue.get(timeout=30)
        fox = runner.agents["foxglove"]
        logged = dict(fox.counts.logged)  # type: ignore[attr-defined]
    proc.join(10)
    total = sum(sum(c.values()) for c in counts)
    per_client = [{t: n / seconds for t, n in c.items()} for c in counts]
    return {
        "clients": clients,
        "msgs_per_s": total / seconds,
        "per_client_hz": per_client,
        "offered_hz": {"/laser": laser_hz, "/camera": camera_hz},
        "logged": logged,
    }


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--pings", type=int, default=300, help="per round")
    p.add_argument("--rounds", type=int, default=5)
    p.add_argument("--scans", type=int, default=3000)
    p.add_argument("--seconds", type=float, default=5.0)
    p.add_argument("--laser-hz", type=float, default=100.0, help="offered to Foxglove")
    p.add_argument("--camera-hz", type=float, default=30.0, help="offered to Foxglove")
    args = p.parse_args()
    sys.path.insert(0, str(HERE))  # the workers import this file as module 'live'

    ctx = mp.get_context("spawn")
    endpoint = free_endpoint()
    ready, stop = ctx.Event(), ctx.Event()
    base = ctx.Process(target=responder, args=(endpoint, ready, stop))
    base.start()
    ready.wait(30)
    bare: list[float] = []
    link: list[float] = []
    lost_pings = 0
    ratios: list[float] = []
    for _ in range(args.rounds):  # interleaved: the machine's load falls on both alike
        b = bare_rtts(endpoint, args.pings)
        rtts, sent = link_rtts(endpoint, args.pings)
        bare += b
        link += rtts
        lost_pings += (sent - 20) - len(rtts)
        ratios.append(statistics.median(rtts) / statistics.median(b))
    stop.set()
    base.join(10)
    bare_us = statistics.median(bare) * 1e6
    link_us = statistics.median(link) * 1e6
    print(f"round trip, Twist out and Odometry back (median of {len(bare)} and {len(link)}):")
    print(f"  bare eclipse-zenoh   {bare_us:8.0f} us")
    print(f"  through the link     {link_us:8.0f} us   ({link_us / bare_us:.2f}x bare; goal 1.5x)")
    print(f"  per round: {', '.join(f'{r:.2f}x' for r in ratios)}")

    scans = scan_throughput(args.scans)
    print(f"scans through the link: {scans['received']}/{scans['sent']} at "
          f"{scans['scans_per_s']:.0f} scans/s ({scans['reported_dropped']} dropped and "
          f"reported, {scans['dropped_unreported']} unreported)")  # fmt: skip

    fans = [fan_out(n, args.seconds, args.laser_hz, args.camera_hz) for n in (1, 4)]
    robot_hz = {"/laser": ROBOT.sensors.laser.rate, "/camera": ROBOT.sensors.camera.rate}
    for f in fans:
        slowest = {t: min(c[t] for c in f["per_client_hz"]) for t in robot_hz}
        f["slowest_client_hz"] = slowest
        print(f"Foxglove, {f['clients']} client(s): {f['msgs_per_s']:.0f} msgs/s delivered in "
              f"all; slowest client laser {slowest['/laser']:.1f} Hz, camera "
              f"{slowest['/camera']:.1f} Hz (offered {args.laser_hz:g} and {args.camera_hz:g}; "
              f"Scooter's {robot_hz['/laser']:g} and {robot_hz['/camera']:g})")  # fmt: skip
    four = fans[1]
    sustains = all(four["slowest_client_hz"][t] >= robot_hz[t] for t in robot_hz)
    undelivered = 0
    for f in fans:  # logged to the server but not at a client (beyond the settle second)
        for t in robot_hz:
            offered = f["offered_hz"][t] * args.seconds
            got = min(c[t] for c in f["per_client_hz"]) * args.seconds
            undelivered += max(0, math.floor(offered * 0.95 - got))
    dropped_unreported = scans["dropped_unreported"] + max(0, lost_pings) + undelivered
    figures = {
        "zenoh_link_rtt_us": round(link_us, 1),
        "bare_zenoh_rtt_us": round(bare_us, 1),
        "link_rtt_ratio": round(link_us / bare_us, 3),
        "link_rtt_ratio_rounds": [round(r, 3) for r in ratios],
        "zenoh_scans_per_s": round(scans["scans_per_s"], 1),
        "foxglove_1_client_msgs_per_s": round(fans[0]["msgs_per_s"], 1),
        "foxglove_4_clients_msgs_per_s": round(four["msgs_per_s"], 1),
        "foxglove_4_clients_sustain_robot_rates": sustains,
        "dropped_unreported": int(dropped_unreported),
        "lost_pings": int(max(0, lost_pings)),
    }
    print(json.dumps(figures))
    return 0


if __name__ == "__main__":
    sys.exit(main())
