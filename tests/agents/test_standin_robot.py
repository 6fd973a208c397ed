"""The stand-in robot: the simulator behind the bridge's convention, with a base controller's
own deadman and no trust in what arrives on the command topic."""

from __future__ import annotations

import time

import pytest
from zenoh_endpoints import free_endpoint

from agents.resource.standin_robot import StandinRobot
from agents.resource.zenoh_session import open_session
from ima.messages import Twist
from ima.recording.ros2_codec import codec
from ima.robot import load_robot

ROBOT = load_robot("scooter")


@pytest.fixture
def robot_and_operator():
    endpoint = free_endpoint()
    robot_side = open_session(listen=[endpoint])
    operator = open_session(connect=[endpoint])
    robot = StandinRobot(robot_side, world="fgh3", route="route1", people=False)
    yield robot, operator
    robot.close()
    operator.close()
    robot_side.close()


def send_until_heard(robot: StandinRobot, operator, payload: bytes) -> None:
    before = robot.counts.commands + robot.counts.bad_commands
    deadline = time.monotonic() + 30.0
    while robot.counts.commands + robot.counts.bad_commands == before:
        assert time.monotonic() < deadline, "the stand-in never heard the command"
        operator.put("cmd", payload)
        time.sleep(0.02)


def test_the_base_drives_on_twists_and_stops_when_they_stop(robot_and_operator):
    robot, operator = robot_and_operator
    twist = codec(ROBOT, "cmd").encode(Twist(v=0.4, omega=0.0))
    send_until_heard(robot, operator, twist)
    x0 = robot.sim.pose[0]
    for _ in range(15):  # 0.5 s of simulated driving, commands fresh (well inside 0.5 s wall)
        robot.step()
    assert robot.command() == (0.4, 0.0)
    moved = abs(robot.sim.pose[0] - x0)
    assert moved > 0.1
    time.sleep(ROBOT.base.cmd_timeout + 0.1)  # nothing more arrives
    assert robot.command() == (0.0, 0.0)
    assert robot.counts.timeouts == 1
    for _ in range(30):
        robot.step()
    assert robot.sim.twist[0] == pytest.approx(0.0, abs=1e-3)


def test_a_malformed_command_is_dropped_and_the_last_good_one_kept(robot_and_operator):
    robot, operator = robot_and_operator
    c = codec(ROBOT, "cmd")
    send_until_heard(robot, operator, c.encode(Twist(v=0.2, omega=0.1)))
    send_until_heard(robot, operator, b"\x00\x01\x00\x00\xff")
    nan = bytearray(c.encode(Twist(v=0.3)))
    nan[4:12] = b"\x00\x00\x00\x00\x00\x00\xf8\x7f"  # linear.x = NaN
    send_until_heard(robot, operator, bytes(nan))
    assert robot.counts.bad_commands >= 2
    assert robot.command() == (0.2, 0.1)
