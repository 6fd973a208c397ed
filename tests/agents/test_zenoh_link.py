"""The Zenoh link against a bare Zenoh peer playing the robot's bridge, on loopback."""

from __future__ import annotations

import math
import threading
import time

import numpy as np
import pytest
from zenoh_endpoints import free_endpoint

from agents.resource.simulator import laser_scan
from agents.resource.zenoh_link import ZenohLinkAgent
from agents.resource.zenoh_session import Auth, open_session, session_config, unauthenticated
from ima.errors import ImaError
from ima.graph import Graph
from ima.inline import InlineRunner
from ima.messages import LaserScan, Message, Pose2D, Twist
from ima.recording.ros2_codec import codec
from ima.robot import load_robot

ROBOT = load_robot("scooter")
WARM = 7.75  # the warm-up scans' range: told apart from a test's own


class Bridge:
    """What zenoh-bridge-ros2dds shows of a robot: CDR on the topics' keys."""

    def __init__(self) -> None:
        self.endpoint = free_endpoint()
        self.session = open_session(listen=[self.endpoint])
        self.commands: list[Twist] = []
        self._cmd = codec(ROBOT, "cmd")
        self._sub = self.session.declare_subscriber("cmd", self._on_cmd)
        self.scan = codec(ROBOT, "laser")

    def _on_cmd(self, sample) -> None:
        msg = self._cmd.decode(sample.payload.to_bytes())
        assert isinstance(msg, Twist)
        self.commands.append(msg)

    def put(self, key: str, payload: bytes) -> None:
        self.session.put(key, payload)

    def good_scan(self, value: float = 2.0) -> bytes:
        return self.scan.encode(laser_scan(ROBOT.sensors.laser, np.full(181, value)))

    def close(self) -> None:
        self._sub.undeclare()
        self.session.close()


@pytest.fixture
def bridge():
    b = Bridge()
    yield b
    b.close()


def link_graph(endpoint: str, **params) -> Graph:
    return Graph.from_dict(
        {
            "graph": "link-test",
            "agents": {
                "link": {
                    "kind": "zenoh-link",
                    "rate": 20,
                    "params": {"connect": [endpoint], "streams": ["laser"], **params},
                }
            },
        }
    )


def run_while(runner: InlineRunner, seconds: float, action) -> None:
    """Run the graph for ``seconds`` while ``action()`` runs in a thread (the robot's side)."""
    thread = threading.Thread(target=action, daemon=True)
    started = [False]

    def until() -> bool:
        if not started[0]:
            started[0] = True
            thread.start()
        return False

    runner.run(until=until, max_time=seconds)
    thread.join(5.0)


def wait_connected(bridge: Bridge, runner: InlineRunner) -> None:
    """Until the link's subscriber is matched (Zenoh needs a moment after connecting)."""
    link = runner.agents["link"]
    deadline = time.monotonic() + 30.0
    while link.counts.received["laser"] == 0 and time.monotonic() < deadline:
        bridge.put("laser", bridge.good_scan(WARM))
        time.sleep(0.05)
    time.sleep(0.1)  # the warm-up scans still on their way arrive before the test's own


def test_endpoints_default_to_loopback_and_scouting_is_off():
    conf = session_config(["tcp/127.0.0.1:7447"])
    assert '"enabled":false' in conf.get_json("scouting/multicast").replace(" ", "")
    assert ZenohLinkAgent.Params().connect == ["tcp/127.0.0.1:7447"]
    with pytest.raises(ImaError, match="not a Zenoh endpoint"):
        session_config(["localhost"])


def test_scans_from_the_bridge_reach_the_graph(bridge):
    got: list[Message] = []
    with InlineRunner(link_graph(bridge.endpoint)) as runner:
        runner.subscribe("link/laser", got.append)
        wait_connected(bridge, runner)

        def robot() -> None:
            for i in range(10):
                bridge.put("laser", bridge.good_scan(1.0 + i * 0.5))
                time.sleep(0.03)

        run_while(runner, 2.0, robot)
        counts = runner.agents["link"].counts
    got = [m for m in got if isinstance(m, LaserScan) and float(m.ranges[0]) != WARM]
    assert len(got) == 10 and counts.dropped["laser"] == 0
    assert [float(m.ranges[0]) for m in got] == [1.0 + i * 0.5 for i in range(10)]
    assert got[0].header.source == "link" and got[0].header.frame_id == "laser"


def test_malformed_and_mistyped_payloads_are_dropped_and_counted(bridge, caplog):
    got: list[Message] = []
    with InlineRunner(link_graph(bridge.endpoint)) as runner:
        runner.subscribe("link/laser", got.append)
        wait_connected(bridge, runner)
        twist = codec(ROBOT, "cmd").encode(Twist(v=0.3))

        def robot() -> None:
            bridge.put("laser", b"\x00\x01\x00\x00garbage")
            bridge.put("laser", twist)  # the wrong type on the topic
            bridge.put("laser", bridge.good_scan()[:100])  # cut short
            bridge.put("laser", bridge.good_scan(3.0))
            time.sleep(0.3)

        run_while(runner, 1.5, robot)
        counts = runner.agents["link"].counts
    assert counts.dropped["laser"] == 3
    assert [float(m.ranges[0]) for m in got if float(m.ranges[0]) != WARM] == [3.0]
    assert any("dropped a message on 'laser'" in r.getMessage() for r in caplog.records)


def test_commands_go_out_as_twists_and_stop_when_the_scans_stop(bridge):
    with InlineRunner(link_graph(bridge.endpoint, stale_after=0.3)) as runner:
        link = runner.agents["link"]
        wait_connected(bridge, runner)
        runner.run(max_time=0.1)  # live

        def robot() -> None:
            for _ in range(4):
                bridge.put("laser", bridge.good_scan())
                link.on_cmd(Twist(v=0.2, omega=0.1))
                time.sleep(0.05)
            time.sleep(0.5)  # the scans stop: the link no longer trusts what the drive sees
            link.on_cmd(Twist(v=0.2, omega=0.1))
            link.on_cmd(Twist(v=math.nan, omega=0.0))
            time.sleep(0.3)

        run_while(runner, 1.5, robot)
        counts = link.counts
    time.sleep(0.2)
    sent = [(c.v, c.omega) for c in bridge.commands]
    assert sent[:4] == [(0.2, 0.1)] * 4
    assert sent[4:6] == [(0.0, 0.0), (0.0, 0.0)]  # stale, then non-finite: stops
    assert sent[-1] == (0.0, 0.0)  # the link's teardown stops the base
    assert counts.commands_stopped == 1 and counts.commands_refused == 1


def test_the_pose_is_odometry_placed_at_the_start_without_truth(bridge):
    graph = Graph.from_dict(
        {
            "agents": {
                "link": {
                    "kind": "zenoh-link",
                    "rate": 20,
                    "params": {"connect": [bridge.endpoint], "streams": ["odom"],
                               "start": [10.0, 5.0, math.pi / 2]},
                }
            }
        }
    )  # fmt: skip
    from ima.messages import Odometry

    odom = codec(ROBOT, "odom")
    got: list[Message] = []
    with InlineRunner(graph) as runner:
        runner.subscribe("link/pose", got.append)
        runner.run(max_time=0.1)
        deadline = time.monotonic() + 30.0
        while not got and time.monotonic() < deadline:
            bridge.put("odom", odom.encode(Odometry(x=1.0, y=0.0, theta=0.0)))
            runner.run(max_time=0.1)
    pose = got[-1]
    assert isinstance(pose, Pose2D) and pose.header.frame_id == "world"
    assert (pose.x, pose.y) == pytest.approx((10.0, 6.0))
    assert pose.theta == pytest.approx(math.pi / 2)


def test_a_link_that_drops_stops_the_commands_and_crashes_nothing():
    bridge = Bridge()
    statuses: list[Message] = []
    with InlineRunner(link_graph(bridge.endpoint, stale_after=0.3, status_period=0.2)) as runner:
        runner.subscribe("link/status", statuses.append)
        link = runner.agents["link"]
        wait_connected(bridge, runner)
        runner.run(max_time=0.2)
        bridge.close()  # the robot's bridge goes away mid-run
        runner.run(max_time=0.8)
        link.on_cmd(Twist(v=0.3, omega=0.0))  # the drive still asks: the link sends a stop
    assert link.counts.commands_stopped == 1
    assert statuses[-1].data["stale"] is True and statuses[-1].level == "warn"


def test_a_bad_endpoint_in_the_graph_names_its_key():
    with pytest.raises(ImaError, match=r"connect\[0\]"):
        link_graph("localhost:7447")


@pytest.mark.parametrize("end", ["tcp/0.0.0.0:7447", "tcp/192.0.2.7:7447", "udp/[fe80::1]:7447"])
def test_a_listen_beyond_loopback_without_authentication_is_refused_with_its_key(
    end: str,
) -> None:
    with pytest.raises(ImaError) as err:
        Graph.from_dict({"agents": {"link": {"kind": "zenoh-link", "params": {"listen": [end]}}}})
    assert err.value.key == "agents.link.params.listen[0]"
    assert "without authentication" in err.value.what
    with pytest.raises(ImaError, match="without authentication"):
        session_config(listen=[end])


def test_a_listen_beyond_loopback_with_user_and_password_or_tls_is_accepted() -> None:
    usrpwd = Auth(user="robot", password="s3cret")
    assert unauthenticated(["tcp/0.0.0.0:7447"], usrpwd) == []
    tls = Auth(root_ca_certificate="ca.pem", certificate="me.pem", private_key="me.key")
    assert unauthenticated(["tls/0.0.0.0:7447"], tls) == []
    assert unauthenticated(["tcp/0.0.0.0:7447"], tls) == ["tcp/0.0.0.0:7447"]  # not tls
    assert unauthenticated(["tcp/127.0.0.1:7447", "tcp/[::1]:7447"], None) == []
    Graph.from_dict(
        {"agents": {"link": {"kind": "zenoh-link", "params": {
            "listen": ["tcp/0.0.0.0:7447"], "auth": {"user": "robot", "password": "s3cret"}}}}}
    )  # fmt: skip


def test_an_imu_attitude_marked_unknown_is_nan_and_the_yaw_stays_continuous(bridge):
    from ima.messages import DMU_COMPONENTS, Dmu
    from ima.recording.ros2_codec import encode_dmu_odometry

    imu = codec(ROBOT, "dmu")
    yaw = DMU_COMPONENTS.index("yaw")

    def reading(y: float) -> bytes:
        values = np.zeros(len(DMU_COMPONENTS))
        values[yaw] = y  # NaN: the attitude unknown (REP 145's covariance -1 on the wire)
        return imu.encode(Dmu(values=values))

    got: list[Message] = []
    with InlineRunner(link_graph(bridge.endpoint, streams=["laser", "dmu"])) as runner:
        runner.subscribe("link/dmu", got.append)
        wait_connected(bridge, runner)

        def robot() -> None:
            bridge.put("dmu/odometry", encode_dmu_odometry(imu, Dmu(values=np.zeros(15)), 0.0))
            time.sleep(0.2)
            for y in (3.0, math.nan, -3.0):  # -3.0 is 3.28 turned on, past +pi
                bridge.put("dmu", reading(y))
                time.sleep(0.1)

        run_while(runner, 2.0, robot)
    yaws = [float(m.values[yaw]) for m in got if isinstance(m, Dmu)]
    assert len(yaws) == 3 and yaws[0] == pytest.approx(3.0) and math.isnan(yaws[1])
    assert yaws[2] == pytest.approx(2 * math.pi - 3.0)
