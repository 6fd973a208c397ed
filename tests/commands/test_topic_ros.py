"""``ima topic`` as a ROS user uses it, on a simulated robot running as processes with the
Foxglove server and its teleop on: the robot's ROS names and types listed beside the framework's,
a topic named by its ROS name, and ``ima topic pub`` driving the base through the drive."""

from __future__ import annotations

import io
import json
import os
import socket
import threading
import time

import pytest

from agents.environment.foxglove import attach_foxglove
from ima.builder import GraphBuilder
from ima.cli import main
from ima.launcher import Launcher, LaunchResult

pytestmark = pytest.mark.slow
NAME = f"topic-ros-{os.getpid()}"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@pytest.fixture
def robot():
    built = GraphBuilder.load("sim-drive").rename(NAME)
    assert built.pace()  # as `--foxglove` paces it
    port = free_port()
    graph = attach_foxglove(built, port, teleop=True).build()
    launcher = Launcher(graph, io.StringIO())
    result: list[LaunchResult] = []
    thread = threading.Thread(target=lambda: result.append(launcher.run(timeout=90.0)))
    thread.start()
    deadline = time.monotonic() + 60.0
    while not launcher.started and time.monotonic() < deadline:
        time.sleep(0.1)
    time.sleep(2.0)  # the server listening
    yield port
    launcher.signalled = "the test"
    thread.join(20.0)


def test_ros_names_and_a_published_twist_drives(robot, capsys) -> None:
    assert main(["topic", "list", "--run", NAME, "--json"]) == 0
    listed = {t["address"]: t for t in json.loads(capsys.readouterr().out)["topics"]}
    assert listed["sim/laser"]["ros"] == "/laser"
    assert listed["sim/laser"]["ros_type"] == "sensor_msgs/msg/LaserScan"
    assert listed["drive/cmd"]["ros"] == "/cmd"
    assert listed["drive/cmd"]["ros_type"] == "geometry_msgs/msg/Twist"
    assert listed["sim/odom"]["type_name"] == "ima/Odometry"

    pub = threading.Thread(
        target=main,
        args=(
            [
                "topic",
                "pub",
                "geometry_msgs/msg/Twist",
                "{linear: {x: 0.25}}",
                "--run",
                NAME,
                "--times",
                "40",
                "--rate",
                "10",
            ],
        ),
    )
    pub.start()
    time.sleep(1.0)
    assert main(["topic", "echo", "/cmd", "--run", NAME, "--count", "5", "--json"]) == 0
    pub.join(10.0)
    out = capsys.readouterr().out
    commands = [json.loads(line) for line in out.splitlines() if line.startswith("{")]
    assert len(commands) == 5 and all(c["v"] == pytest.approx(0.25) for c in commands)
