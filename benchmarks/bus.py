"""The message bus, measured against bare pyzmq on the same machine and transport.

    python benchmarks/bus.py [--round-trips 2000] [--stream 100000] [--peers]

Round trip: a message goes from one agent process to another and back (two framework agents),
versus the same bytes through two bare PUB/SUB pairs between two plain processes. Cases: a small
message (a Twist, ~60 bytes on the wire, against 64 bare bytes), a laser scan (181 float32) and a
camera frame (160x120x3 bytes), over ipc:// and tcp://127.0.0.1. Stream: how many laser scans per
second one agent delivers to another (``queue`` input, nothing dropped unnoticed). The last line
is one JSON object; every figure is a median.

With ``--peers`` the 64 B and camera-frame cases also go through dora-rs 1.1 (two Python nodes
under ``dora run``, pyarrow uint8 arrays), interleaved with the others in the same run; when
dora-rs is not installed or does not run, the benchmark says so and leaves it out.

Over tcp the 64 B and frame cases are also run with CURVE on every link (keys made for the run)
and reported as a ratio to the same case without it, beside the same ratio for bare pyzmq (what
libzmq's encryption itself costs).

Besides the latency, each case reports the CPU time (user + system, every thread of both
processes) spent per round trip. The latency of a round trip on a virtual machine is dominated by
where the scheduler wakes each thread; the CPU time is what the framework itself adds.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np
import zmq
import zmq.auth

from ima.agent import Agent, Input
from ima.graph import Graph
from ima.launcher import run_graph
from ima.messages import Image, LaserScan, Message, Twist
from ima.security import make_keys
from ima.transport import ZERO_COPY, free_ports

WARMUP = 50
CASES = {"64B": Twist, "scan": LaserScan, "frame": Image}
BARE_BYTES = {"64B": 64, "scan": 181 * 4, "frame": 160 * 120 * 3}


def cpu_seconds() -> float:
    """User plus system time of this process so far, every thread included (ZeroMQ's too)."""
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def make(case: str) -> Message:
    if case == "scan":
        return LaserScan(ranges=np.linspace(0.5, 8.0, 181, dtype=np.float32), range_max=8.0)
    if case == "frame":
        return Image(data=np.full((120, 160, 3), 7, np.uint8))
    return Twist(v=0.5, omega=0.1)


class Pinger(Agent):
    """Sends a message, waits for it to come back, ``n`` times; writes the round trips (s) and
    the CPU seconds it spent after the first ``warmup`` of them."""

    inputs: ClassVar[dict[str, Input]] = {c: Input(t, policy="queue") for c, t in CASES.items()}
    outputs: ClassVar[dict[str, type[Message]]] = dict(CASES)

    @dataclass
    class Params:
        case: str = "64B"
        n: int = 1000
        warmup: int = WARMUP
        out: str = ""
        rate: float = 0.2

    def setup(self) -> None:
        self.msg = make(self.params.case)
        self.times: list[float] = []
        self.sent = 0.0
        self.cpu = 0.0

    def tick(self) -> None:
        if not self.sent:
            self._ping()

    def _ping(self) -> None:
        self.sent = time.perf_counter()
        self.publish(self.params.case, self.msg)

    def on_input(self, name: str, msg: Message) -> None:
        self.times.append(time.perf_counter() - self.sent)
        if len(self.times) == self.params.warmup:
            self.cpu = cpu_seconds()
        if len(self.times) < self.params.n:
            self._ping()
        else:
            report = {"times": self.times, "cpu": cpu_seconds() - self.cpu}
            Path(self.params.out).write_text(json.dumps(report))
            self.stop_graph("done")


class Echo(Agent):
    """Sends every message straight back; writes the CPU seconds it spent from its ``warmup``-th
    message to its teardown (the idle wait for the stop after the last message costs a few
    wake-ups, nothing measurable against hundreds of round trips)."""

    inputs: ClassVar[dict[str, Input]] = {c: Input(t, policy="queue") for c, t in CASES.items()}
    outputs: ClassVar[dict[str, type[Message]]] = dict(CASES)

    @dataclass
    class Params:
        warmup: int = WARMUP
        out: str = ""

    def setup(self) -> None:
        self.count = 0
        self.cpu = 0.0

    def on_input(self, name: str, msg: Message) -> None:
        self.publish(name, msg)
        self.count += 1
        if self.count == self.params.warmup:
            self.cpu = cpu_seconds()

    def teardown(self) -> None:
        if self.params.out:
            Path(self.params.out).write_text(json.dumps({"cpu": cpu_seconds() - self.cpu}))


class Streamer(Agent):
    """Publishes ``n`` laser scans in bursts as fast as the loop goes, then ends the graph."""

    outputs: ClassVar[dict[str, type[Message]]] = {"scan": LaserScan}

    @dataclass
    class Params:
        n: int = 100000
        burst: int = 100
        rate: float = 1000.0

    def setup(self) -> None:
        self.sent = 0
        self.done_at = 0.0
        self.ranges = np.linspace(0.5, 8.0, 181, dtype=np.float32)

    def tick(self) -> None:
        for _ in range(min(self.params.burst, self.params.n - self.sent)):
            self.publish("scan", LaserScan(ranges=self.ranges, range_max=8.0))
            self.sent += 1
        if self.sent >= self.params.n:
            self.done_at = self.done_at or time.perf_counter()
            if time.perf_counter() - self.done_at > 0.5:
                self.stop_graph("streamed")


class Counter(Agent):
    """Counts scans; reports the rate between the first and the last and what went missing."""

    inputs: ClassVar[dict[str, Input]] = {"scan": Input(LaserScan, policy="queue", depth=10000)}

    @dataclass
    class Params:
        out: str = ""

    def setup(self) -> None:
        self.count = 0
        self.first = self.last = 0.0

    def on_scan(self, msg: LaserScan) -> None:
        self.last = time.perf_counter()
        if self.count == 0:
            self.first = self.last
        self.count += 1

    def teardown(self) -> None:
        report = {
            "received": self.count,
            "missed": self.gaps["scan"],
            "seconds": self.last - self.first,
        }
        Path(self.params.out).write_text(json.dumps(report))


def framework_round_trip(
    case: str, transport: str, n: int, work: Path, curve: bool = False
) -> tuple[list[float], float]:
    """Round-trip times (s) through two agent processes, and both processes' CPU seconds over
    the round trips after the first :data:`WARMUP`; with ``curve``, every link authenticated
    and encrypted (CURVE, keys in ``work/keys``)."""
    out = work / f"rt-{case}-{transport}.json"
    echo_out = work / f"echo-{case}-{transport}.json"
    security = {}
    if curve:
        keys = work / "keys"
        if not (keys / "ima.key_secret").exists():
            make_keys(keys, "ima")
        security = {"security": {"keys": str(keys)}}
    graph = Graph.from_dict(
        {
            "graph": "bus-round-trip",
            "transport": transport,
            "insecure": transport == "tcp" and not security,  # the cost of CURVE is measured
            **security,
            "agents": {
                "pinger": {
                    "kind": "bus:Pinger",
                    "params": {"case": case, "n": n, "out": str(out)},
                    "inputs": {case: f"echo/{case}"},
                },
                "echo": {
                    "kind": "bus:Echo",
                    "params": {"out": str(echo_out)},
                    "inputs": {case: f"pinger/{case}"},
                },
            },
        }
    )
    result = run_graph(graph, timeout=120, output=io.StringIO())
    if result.exit_code != 0 or not out.exists() or not echo_out.exists():
        raise SystemExit(f"round trip {case}/{transport} failed: {result.reason}")
    report = json.loads(out.read_text())
    return report["times"], report["cpu"] + json.loads(echo_out.read_text())["cpu"]


def bare_endpoints(transport: str, work: Path) -> tuple[str, str]:
    if transport == "tcp":
        a, b = free_ports("127.0.0.1", 2)
        return f"tcp://127.0.0.1:{a}", f"tcp://127.0.0.1:{b}"
    return f"ipc://{work}/bare-a", f"ipc://{work}/bare-b"


def curve_keys(sock: zmq.Socket, secret_file: str, server: bool) -> None:
    """Bare CURVE on one socket with the key pair in ``secret_file`` (as server or client)."""
    public, secret = zmq.auth.load_certificate(secret_file)
    sock.curve_publickey, sock.curve_secretkey = public, secret
    if server:
        sock.curve_server = True
    else:
        sock.curve_serverkey = public


def bare_echo(ping: str, pong: str, size: int, out: str, keys: str = "") -> None:
    """The other end of the bare round trip: SUB on ``ping``, PUB on ``pong``, a blocking loop.
    Frames are copied below the bus's zero-copy size and kept in place above it, as the bus does.
    Writes the CPU seconds spent from the :data:`WARMUP`-th message of ``size`` bytes to STOP.
    With ``keys`` (a secret key file) both sockets use CURVE."""
    copy = size < ZERO_COPY
    count, cpu = 0, 0.0
    ctx = zmq.Context()
    sub = ctx.socket(zmq.SUB)
    sub.setsockopt(zmq.SUBSCRIBE, b"")
    pub = ctx.socket(zmq.PUB)
    if keys:
        curve_keys(sub, keys, server=False)
        curve_keys(pub, keys, server=True)
    sub.connect(ping)
    pub.bind(pong)
    while True:
        frame = sub.recv(copy=copy)
        if len(frame) == 4 and bytes(frame) == b"STOP":
            break
        pub.send(frame, copy=copy)
        if len(frame) == size:
            count += 1
            if count == WARMUP:
                cpu = cpu_seconds()
    Path(out).write_text(json.dumps({"cpu": cpu_seconds() - cpu}))
    ctx.destroy(linger=0)


def bare_round_trip(
    case: str, transport: str, n: int, work: Path, curve: bool = False
) -> tuple[list[float], float]:
    """As :func:`framework_round_trip`, through bare pyzmq sockets (with ``curve``, CURVE on
    all four)."""
    ping, pong = bare_endpoints(transport, work)
    echo_out = work / f"bare-echo-{case}-{transport}.json"
    keys = str(work / "keys" / "ima.key_secret") if curve else ""
    if curve and not Path(keys).exists():
        make_keys(work / "keys", "ima")
    ctx = zmq.Context()
    pub = ctx.socket(zmq.PUB)
    sub = ctx.socket(zmq.SUB)
    if curve:
        curve_keys(pub, keys, server=True)
        curve_keys(sub, keys, server=False)
    pub.bind(ping)
    size = BARE_BYTES[case]
    echo = subprocess.Popen(
        [sys.executable, __file__, "--bare-echo", ping, pong, str(size), str(echo_out), keys]
    )
    sub.setsockopt(zmq.SUBSCRIBE, b"")
    sub.connect(pong)
    payload = bytes(size)
    copy = size < ZERO_COPY
    while not sub.poll(50):  # until both directions are subscribed
        pub.send(b"SYNC")
    while sub.poll(200):
        sub.recv()
    times = []
    cpu = 0.0
    for i in range(n):
        if i == WARMUP:
            cpu = cpu_seconds()
        t0 = time.perf_counter()
        pub.send(payload, copy=copy)
        sub.recv(copy=copy)
        times.append(time.perf_counter() - t0)
    cpu = cpu_seconds() - cpu
    pub.send(b"STOP")
    echo.wait(10)
    ctx.destroy(linger=0)
    return times, cpu + json.loads(echo_out.read_text())["cpu"]


DORA_CASES = ("64B", "frame")
CURVE_CASES = ("64B", "frame")


def dora_missing() -> str | None:
    """Why dora-rs cannot be measured here, or None when its CLI and Python node API are there."""
    import shutil

    try:
        import dora  # noqa: F401
        import pyarrow  # noqa: F401
    except ImportError as exc:
        return f"dora-rs is not installed ({exc}; pip install -e '.[bench]')"
    if shutil.which("dora") is None:
        return "the dora CLI is not on PATH (pip install -e '.[bench]')"
    return None


def _proc_cpu(pid: int) -> float:
    """CPU seconds (user + system, every thread) of another process, from /proc."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def dora_ping(n: int, size: int, out: str) -> None:
    """The pinger node of the dora round trip: ``n`` messages of ``size`` bytes (a pyarrow
    uint8 array) out and back; writes the round trips and the CPU seconds of this node and of
    the dora daemon that routes them (this node's parent) after :data:`WARMUP`."""
    import pyarrow as pa
    from dora import Node

    node = Node()
    payload = pa.array(np.zeros(size, np.uint8))
    daemon = os.getppid()
    times: list[float] = []
    cpu = daemon_cpu = 0.0
    t0 = time.perf_counter()
    node.send_output("ping", payload)
    for event in node:
        if event["type"] == "STOP":
            break
        if event["type"] != "INPUT":
            continue
        times.append(time.perf_counter() - t0)
        if len(times) == WARMUP:
            cpu, daemon_cpu = cpu_seconds(), _proc_cpu(daemon)
        if len(times) >= n:
            break
        t0 = time.perf_counter()
        node.send_output("ping", payload)
    report = {
        "times": times,
        "cpu": cpu_seconds() - cpu,
        "daemon_cpu": _proc_cpu(daemon) - daemon_cpu,
    }
    Path(out).write_text(json.dumps(report))


def dora_echo(out: str) -> None:
    """The echo node: sends every input straight back (the same arrow array, no copy)."""
    from dora import Node

    node = Node()
    count, cpu = 0, 0.0
    for event in node:
        if event["type"] == "STOP":
            break
        if event["type"] == "INPUT":
            node.send_output("pong", event["value"])
            count += 1
            if count == WARMUP:
                cpu = cpu_seconds()
    Path(out).write_text(json.dumps({"cpu": cpu_seconds() - cpu}))


def dora_round_trip(case: str, n: int, work: Path) -> tuple[list[float], float]:
    """As :func:`framework_round_trip`, through two dora-rs Python nodes run by ``dora run``
    (its shared-memory and daemon transport); the CPU time counts both nodes and the daemon."""
    out, echo_out = work / f"dora-{case}.json", work / f"dora-echo-{case}.json"
    here = Path(__file__).resolve()
    size = BARE_BYTES[case]
    dataflow = work / f"dora-{case}.yml"
    dataflow.write_text(
        json.dumps(
            {
                "nodes": [
                    {
                        "id": "pinger",
                        "path": str(here),
                        "args": f"--dora-ping {n} {size} {out}",
                        "inputs": {"pong": "echo/pong"},
                        "outputs": ["ping"],
                    },
                    {
                        "id": "echo",
                        "path": str(here),
                        "args": f"--dora-echo {echo_out}",
                        "inputs": {"ping": "pinger/ping"},
                        "outputs": ["pong"],
                    },
                ]
            }
        )
    )
    done = subprocess.run(
        ["dora", "run", str(dataflow), "--stop-after", "120s"],
        capture_output=True,
        text=True,
        cwd=work,
        timeout=180,
    )
    if not out.exists() or not echo_out.exists():
        tail = (done.stdout + done.stderr)[-2000:]
        raise RuntimeError(f"dora round trip {case} failed (exit {done.returncode}): {tail}")
    report = json.loads(out.read_text())
    cpu = report["cpu"] + report["daemon_cpu"] + json.loads(echo_out.read_text())["cpu"]
    return report["times"], cpu


def stream(n: int, work: Path) -> dict[str, float]:
    out = work / "stream.json"
    graph = Graph.from_dict(
        {
            "graph": "bus-stream",
            "agents": {
                "streamer": {"kind": "bus:Streamer", "params": {"n": n}},
                "counter": {
                    "kind": "bus:Counter",
                    "params": {"out": str(out)},
                    "inputs": {"scan": "streamer/scan"},
                },
            },
        }
    )
    result = run_graph(graph, timeout=120, output=io.StringIO())
    if not out.exists():
        raise SystemExit(f"stream failed: {result.reason}")
    report = json.loads(out.read_text())
    report["per_second"] = report["received"] / report["seconds"]
    return report


def print_table(results: dict[str, dict[str, float]]) -> None:
    """The round trips side by side: medians in microseconds, ratios to bare pyzmq (dora-rs)
    and to the same case without CURVE (the framework's, then bare pyzmq's)."""

    def cell(r: dict[str, float], key: str, width: int, digits: int) -> str:
        return f"{r[key]:{width}.{digits}f}" if key in r else f"{'-':>{width}s}"

    print(f"\n{'case':10s} {'framework':>9s} {'bare':>7s} {'ratio':>5s} {'dora-rs':>8s} "
          f"{'ratio':>5s} {'CURVE':>7s} {'ratio':>5s} {'bare':>5s} {'CPU fw':>7s} {'CPU bare':>8s} "
          f"{'CPU dora':>8s}")  # fmt: skip
    for key, r in results.items():
        print(f"{key:10s} {r['framework_us']:9.1f} {r['bare_us']:7.1f} {r['ratio']:5.2f} "
              f"{cell(r, 'dora_us', 8, 1)} {cell(r, 'dora_ratio', 5, 2)} "
              f"{cell(r, 'curve_us', 7, 1)} {cell(r, 'curve_ratio', 5, 2)} "
              f"{cell(r, 'bare_curve_ratio', 5, 2)} "
              f"{r['framework_cpu_us']:7.1f} {r['bare_cpu_us']:8.1f} "
              f"{cell(r, 'dora_cpu_us', 8, 1)}")  # fmt: skip
    print(flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--round-trips", type=int, default=2000)
    parser.add_argument("--rounds", type=int, default=4)
    parser.add_argument("--stream", type=int, default=100000)
    parser.add_argument("--cases", default=",".join(CASES), help="comma-separated cases")
    parser.add_argument("--transports", default="ipc,tcp", help="comma-separated transports")
    parser.add_argument(
        "--peers", action="store_true", help="also measure dora-rs 1.1 on the same cases"
    )
    parser.add_argument("--bare-echo", nargs=5, help=argparse.SUPPRESS)
    parser.add_argument("--dora-ping", nargs=3, help=argparse.SUPPRESS)
    parser.add_argument("--dora-echo", nargs=1, help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.bare_echo:
        ping, pong, size, out, keys = args.bare_echo
        bare_echo(ping, pong, int(size), out, keys)
        return
    if args.dora_ping:
        n, size, out = args.dora_ping
        dora_ping(int(n), int(size), out)
        return
    if args.dora_echo:
        dora_echo(args.dora_echo[0])
        return
    peer_missing = dora_missing() if args.peers else "not asked for (--peers)"
    if args.peers and peer_missing:
        print(f"dora-rs skipped: {peer_missing}", flush=True)
    results: dict[str, dict[str, float]] = {}
    with tempfile.TemporaryDirectory(prefix="ima-bus-") as tmp:
        work = Path(tmp)
        for transport in args.transports.split(","):
            for case in args.cases.split(","):
                fw: list[float] = []
                bare: list[float] = []
                fw_cpu: list[float] = []  # CPU seconds per round trip, one figure per round
                bare_cpu: list[float] = []
                dora: list[float] = []
                dora_cpu: list[float] = []
                curve: list[float] = []
                curve_cpu: list[float] = []
                bare_curve: list[float] = []
                with_curve = transport == "tcp" and case in CURVE_CASES
                with_dora = not peer_missing and transport == "ipc" and case in DORA_CASES
                per_round = max(args.round_trips // args.rounds, 200)
                for _ in range(args.rounds):  # interleaved, so that drifts of the machine cancel
                    if with_dora:
                        try:
                            times, cpu = dora_round_trip(case, per_round + WARMUP, work)
                        except (RuntimeError, subprocess.TimeoutExpired) as exc:
                            peer_missing = f"dora-rs failed to run: {exc}"
                            print(f"dora-rs skipped: {peer_missing}", flush=True)
                            with_dora = False
                        else:
                            dora += times[WARMUP:]
                            dora_cpu.append(cpu / per_round)
                    times, cpu = framework_round_trip(case, transport, per_round + WARMUP, work)
                    fw += times[WARMUP:]
                    fw_cpu.append(cpu / per_round)
                    if with_curve:
                        times, cpu = framework_round_trip(
                            case, transport, per_round + WARMUP, work, curve=True
                        )
                        curve += times[WARMUP:]
                        curve_cpu.append(cpu / per_round)
                        times, _ = bare_round_trip(
                            case, transport, per_round + WARMUP, work, curve=True
                        )
                        bare_curve += times[WARMUP:]
                    times, cpu = bare_round_trip(case, transport, per_round + WARMUP, work)
                    bare += times[WARMUP:]
                    bare_cpu.append(cpu / per_round)
                fw_us = statistics.median(fw) * 1e6
                bare_us = statistics.median(bare) * 1e6
                fw_cpu_us = statistics.median(fw_cpu) * 1e6
                bare_cpu_us = statistics.median(bare_cpu) * 1e6
                key = f"{case}_{transport}"
                results[key] = {
                    "framework_us": round(fw_us, 1),
                    "bare_us": round(bare_us, 1),
                    "ratio": round(fw_us / bare_us, 3),
                    "framework_cpu_us": round(fw_cpu_us, 1),
                    "bare_cpu_us": round(bare_cpu_us, 1),
                    "cpu_ratio": round(fw_cpu_us / bare_cpu_us, 3),
                }
                line = (f"round trip {key:10s} framework {fw_us:8.1f} us   bare pyzmq "
                        f"{bare_us:8.1f} us   ratio {fw_us / bare_us:5.2f}   CPU per round trip "
                        f"{fw_cpu_us:6.1f} against {bare_cpu_us:6.1f} us")  # fmt: skip
                if curve:
                    curve_us = statistics.median(curve) * 1e6
                    curve_cpu_us = statistics.median(curve_cpu) * 1e6
                    bare_curve_us = statistics.median(bare_curve) * 1e6
                    results[key] |= {
                        "curve_us": round(curve_us, 1),
                        "curve_ratio": round(curve_us / fw_us, 3),
                        "curve_cpu_us": round(curve_cpu_us, 1),
                        "curve_cpu_ratio": round(curve_cpu_us / fw_cpu_us, 3),
                        "bare_curve_us": round(bare_curve_us, 1),
                        "bare_curve_ratio": round(bare_curve_us / bare_us, 3),
                    }
                    line += (f"   with CURVE {curve_us:8.1f} us ({curve_us / fw_us:4.2f}x, "
                             f"CPU {curve_cpu_us / fw_cpu_us:4.2f}x; bare pyzmq with CURVE "
                             f"{bare_curve_us / bare_us:4.2f}x)")  # fmt: skip
                if dora:
                    dora_us = statistics.median(dora) * 1e6
                    dora_cpu_us = statistics.median(dora_cpu) * 1e6
                    results[key] |= {
                        "dora_us": round(dora_us, 1),
                        "dora_ratio": round(dora_us / bare_us, 3),
                        "framework_to_dora": round(fw_us / dora_us, 3),
                        "dora_cpu_us": round(dora_cpu_us, 1),
                    }
                    line += f"   dora-rs {dora_us:8.1f} us (CPU {dora_cpu_us:6.1f} us)"
                print(line, flush=True)
        s = stream(args.stream, work)
        print(f"laser-scan stream: {s['per_second']:,.0f} scans/s received, "
              f"{s['missed']} missed of {args.stream}", flush=True)  # fmt: skip
    print_table(results)
    results["scan_stream"] = {
        "per_second": round(s["per_second"]),
        "received": s["received"],
        "missed": s["missed"],
    }
    print(json.dumps(results))


if __name__ == "__main__":
    main()
