"""CURVE on real process graphs: forged publishers and eavesdroppers get nothing; one graph
across two launchers (two hosts on loopback) links them, and a third with the wrong keys
hears nothing."""

from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import pytest
import zmq

from ima.graph import Graph
from ima.launcher import Launcher, LaunchResult
from ima.security import make_keys
from ima.transport import free_ports

pytestmark = pytest.mark.e2e

FORGER = r"""
import json, sys, time
import zmq, zmq.auth
from ima.messages import Header, Twist, pack
from ima.transport import HEAD, topic_prefix

endpoint, go, report, stranger = sys.argv[1:5]
while not __import__("os").path.exists(go):
    time.sleep(0.002)
ctx = zmq.Context()
sent, bound = 0, []
for curve in (False, True):
    pub = ctx.socket(zmq.XPUB)
    if curve:  # a CURVE server, but with a key pair of its own
        pub.curve_publickey, pub.curve_secretkey = zmq.auth.load_certificate(stranger)
        pub.curve_server = True
    deadline = time.monotonic() + 5
    while True:
        try:
            pub.bind(endpoint)
            break
        except zmq.ZMQError:
            if time.monotonic() > deadline:
                raise
            time.sleep(0.002)
    bound.append(curve)
    until = time.monotonic() + 0.6
    while time.monotonic() < until:
        msg = Twist(v=666.0)
        msg.header = Header(time.time(), 10_000 + sent, "seq", "")
        parts = [topic_prefix("cmd")]
        pack(msg, parts, 65536)
        parts.append(HEAD.pack(0, 10_000 + sent, 0))
        pub.send(b"".join(parts))
        sent += 1
        time.sleep(0.002)
    pub.close(linger=0)
open(report, "w").write(json.dumps({"sent": sent, "bound": bound}))
"""


def start(launcher: Launcher, timeout: float) -> tuple[threading.Thread, list[LaunchResult]]:
    results: list[LaunchResult] = []
    thread = threading.Thread(target=lambda: results.append(launcher.run(timeout=timeout)))
    thread.start()
    return thread, results


def tally(path: Path) -> dict[str, Any]:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return {"heard": 0, "forged": 0, "sources": []}


def wait_for(what: Any, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if what():
            return True
        time.sleep(0.02)
    return False


def eavesdrop(endpoint: str, keys: tuple[bytes, bytes] | None, server: bytes | None) -> int:
    """Messages a foreign SUB reads from ``endpoint`` in 0.8 s."""
    ctx = zmq.Context()
    sub = ctx.socket(zmq.SUB)
    if keys is not None:
        sub.curve_publickey, sub.curve_secretkey = keys
        sub.curve_serverkey = server
    sub.setsockopt(zmq.SUBSCRIBE, b"")
    sub.connect(endpoint)
    got = 0
    deadline = time.monotonic() + 0.8
    while time.monotonic() < deadline:
        if sub.poll(50):
            sub.recv_multipart()
            got += 1
    ctx.destroy(linger=0)
    return got


@pytest.mark.slow
def test_a_forged_publisher_on_a_dead_agents_port_injects_nothing(tmp_path: Path) -> None:
    keys, stranger = tmp_path / "keys", tmp_path / "stranger"
    make_keys(keys, "ima")
    _, stranger_secret = make_keys(stranger, "mallory")
    out = tmp_path / "tally.json"
    graph = Graph.from_dict(
        {
            "graph": "curve-attack",
            "transport": "tcp",
            "security": {"keys": str(keys)},
            "agents": {
                "seq": {
                    "kind": "runtime_agents:Beacon",
                    "params": {"rate": 100},
                    "restart": {"policy": "on-failure", "max_restarts": 2, "backoff": 0.3},
                },
                "tally": {
                    "kind": "runtime_agents:Tally",
                    "params": {"out": str(out), "every": 5},
                    "inputs": {"cmd": "seq/cmd"},
                },
            },
        }
    )
    log = io.StringIO()
    launcher = Launcher(graph, log)
    endpoint = launcher.ends["seq/cmd"]
    go, report = tmp_path / "go", tmp_path / "forger.json"
    forger = subprocess.Popen(
        [sys.executable, "-c", FORGER, endpoint, str(go), str(report), str(stranger_secret)]
    )
    thread, results = start(launcher, timeout=12.0)
    try:
        assert wait_for(lambda: tally(out)["heard"] >= 20, 15), tally(out)
        # eavesdroppers: no keys at all, or a key pair the graph does not allow
        public = zmq.auth.load_certificate(str(keys / "ima.key"))[0]
        assert eavesdrop(endpoint, None, None) == 0
        assert eavesdrop(endpoint, zmq.auth.load_certificate(str(stranger_secret)), public) == 0
        seq = launcher.workers["seq"].proc
        assert seq is not None
        os.kill(seq.pid, signal.SIGKILL)
        go.write_text("go")
        assert forger.wait(15) == 0
        forged = json.loads(report.read_text())
        assert forged["bound"] == [False, True] and forged["sent"] > 100, forged
        before = tally(out)["heard"]
        # the restarted agent gets its port back once the forger lets go, and is heard again
        assert wait_for(lambda: tally(out)["heard"] >= before + 50, 10), log.getvalue()
    finally:
        launcher.signalled = "SIGTERM"
        thread.join(15)
        if forger.poll() is None:
            forger.kill()
    assert results and results[0].exit_code == 0, results[0].reason if results else "none"
    final = tally(out)
    assert final["forged"] == 0, final
    assert final["sources"] == ["seq"]
    assert results[0].agents["seq"].restarts == 1


def two_host_graph(ports: list[int], out: Path) -> Graph:
    return Graph.from_dict(
        {
            "graph": "two-hosts",
            "security": {"keys": "unused-see---keys"},
            "hosts": {
                "robot": {"address": "127.0.0.1", "port": ports[0]},
                "workstation": {"address": "127.0.0.1", "port": ports[1]},
            },
            "agents": {
                "talker": {"kind": "runtime_agents:Beacon", "host": "robot", "rate": 50},
                "listener": {
                    "kind": "runtime_agents:Tally",
                    "host": "workstation",
                    "params": {"out": str(out), "every": 5},
                    "inputs": {"cmd": "talker/cmd"},
                },
            },
        }
    )


@pytest.mark.slow
def test_one_graph_on_two_hosts_links_them_and_wrong_keys_hear_nothing(tmp_path: Path) -> None:
    robot, workstation, impostor = tmp_path / "robot", tmp_path / "ws", tmp_path / "impostor"
    make_keys(robot, "robot")
    make_keys(workstation, "workstation")
    make_keys(impostor, "workstation")  # the right name, not the key the robot knows
    for mine, theirs in ((robot, workstation), (workstation, robot), (impostor, robot)):
        for src in theirs.glob("*.key"):
            if src.stem != mine.name and not (mine / src.name).exists():
                (mine / src.name).write_bytes(src.read_bytes())
    (impostor / "robot.key").write_bytes((robot / "robot.key").read_bytes())
    ports = free_ports("127.0.0.1", 2)
    heard, overheard = tmp_path / "heard.json", tmp_path / "overheard.json"
    sides = [
        Launcher(two_host_graph(ports, heard), io.StringIO(), "robot", str(robot)),
        Launcher(two_host_graph(ports, heard), io.StringIO(), "workstation", str(workstation)),
        Launcher(two_host_graph(ports, overheard), io.StringIO(), "workstation", str(impostor)),
    ]
    assert list(sides[0].workers) == ["talker"] and list(sides[1].workers) == ["listener"]
    assert sides[0].ends["talker/cmd"] == f"tcp://127.0.0.1:{ports[0]}"
    runs = [start(side, timeout) for side, timeout in zip(sides, (8.0, 5.0, 5.0), strict=True)]
    for thread, _ in runs:
        thread.join(20)
    for _, results in runs:
        assert results and results[0].exit_code == 0, results[0].reason if results else "none"
    good, bad = tally(heard), tally(overheard)
    assert good["heard"] >= 50 and good["sources"] == ["talker"], good  # ~3 s at 50 Hz
    assert bad["heard"] == 0, bad
