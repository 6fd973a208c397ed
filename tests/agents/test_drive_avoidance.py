"""Avoidance under the drive: the motor schema takes a box in fgh3's corridor in its stride."""

from __future__ import annotations

import math
from typing import Any

import pytest

from agents.behavior.motor_schema import MotorSchemaAgent
from agents.resource.simulator import laser_scan
from ima.config import validate as build_params
from ima.errors import ImaError
from ima.graph import Graph, load_graph
from ima.inline import InlineRunner
from ima.messages import Header, Odometry, Twist
from ima.robot import load_robot
from ima.testing import TestPort

CRUISE = "agents.behavior.cruise:CruiseAgent"


def avoid_graph(boxes: list[list[float]], cruise: dict[str, Any], seed: int = 1) -> Graph:
    return Graph.from_dict({
        "clock": "sim",
        "clock_owner": "sim",
        "agents": {
            "sim": {
                "kind": "simulator", "rate": 30,
                "params": {"world": "fgh3", "start": [3.0, 0.0, 0.0], "people": False,
                           "camera": False, "seed": seed, "boxes": boxes,
                           "rates": {"laser": 10, "sonar": 10, "odom": 10, "pose": 10}},
                "inputs": {"cmd": "drive/cmd"},
            },
            "cruise": {"kind": CRUISE, "params": cruise},
            "avoid": {
                "kind": "motor-schema", "params": {"rate": 10},
                "inputs": {"desired": "cruise/cmd", "goal": "cruise/goal", "pose": "sim/pose",
                           "odom": "sim/odom", "laser": "sim/laser", "sonar": "sim/sonar"},
            },
            "drive": {
                "kind": "drive", "rate": 20, "params": {"layers": ["auto"]},
                "inputs": {"auto": "avoid/cmd", "laser": "sim/laser", "sonar": "sim/sonar"},
            },
        },
    })  # fmt: skip


def drive_to(g: Graph, goal: tuple[float, float], seconds: float) -> tuple[float, Any, list[Any]]:
    with InlineRunner(g) as runner:
        sim = runner.agents["sim"].sim  # type: ignore[attr-defined]
        closest = [math.inf]

        def arrived() -> bool:
            return math.hypot(sim.pose[0] - goal[0], sim.pose[1] - goal[1]) < 0.35

        runner.run(until=arrived, max_time=seconds)
        return sim.time, sim.pose, list(sim.collisions) + closest[:0]


@pytest.mark.parametrize("box_y", [0.3, -0.35, 0.6])
def test_avoidance_gets_around_a_box_in_the_fgh3_corridor_to_the_goal(box_y: float) -> None:
    g = avoid_graph([[9.0, box_y, 0.5, 0.5]], {"v": 0.5, "goal": [15.0, 0.0]})
    t, pose, collisions = drive_to(g, (15.0, 0.0), 60.0)
    assert collisions == []
    assert math.hypot(pose[0] - 15.0, pose[1]) < 0.35
    assert t < 12.0 / 0.5 * 1.6  # 12 m at 0.5 m/s, with some slowing round the box


@pytest.mark.slow
def test_a_straight_desired_heading_comes_back_to_its_line_after_the_swerve() -> None:
    # no goal: the cruise only says "straight on"; the schema remembers which way that was
    g = avoid_graph([[9.0, 0.3, 0.5, 0.5]], {"v": 0.5, "stop": 40.0})
    with InlineRunner(g) as runner:
        sim = runner.agents["sim"].sim  # type: ignore[attr-defined]
        runner.run(until=lambda: sim.pose[0] > 18.0, max_time=40.0)
        assert sim.collisions == []
        assert sim.pose[0] > 18.0
        assert abs(sim.pose[2]) < math.radians(10)  # heading east again


def schema(**params: Any) -> tuple[MotorSchemaAgent, TestPort]:
    port = TestPort()
    agent = MotorSchemaAgent("avoid", build_params(MotorSchemaAgent.Params, params), port)
    agent.setup()
    return agent, port


def test_with_nothing_near_the_desired_command_passes_through() -> None:
    import numpy as np

    agent, port = schema()
    port.deliver("laser", laser_scan(load_robot("scooter").sensors.laser, np.full(181, 8.0)))
    port.deliver("odom", Odometry(x=0.0, y=0.0, theta=0.0))
    port.deliver("desired", Twist(Header(0.0, 0, "seq"), 0.4, 0.0))
    agent.tick()
    assert isinstance(port.on("cmd")[-1], Twist)
    assert (port.on("cmd")[-1].v, port.on("cmd")[-1].omega) == pytest.approx((0.4, 0.0))
    # a turn asked for now is turned at the rate asked, a little slower along the arc
    port.deliver("desired", Twist(Header(0.1, 1, "seq"), 0.4, 0.3))
    port.t = 0.1
    agent.tick()
    assert port.on("cmd")[-1].omega == pytest.approx(0.3 + 1.5 * 0.3 * 0.1, abs=1e-9)  # type: ignore[attr-defined]


def test_a_stale_desired_command_sends_one_stop_then_nothing() -> None:
    agent, port = schema(timeout=0.5)
    port.deliver("odom", Odometry())
    port.t = 0.6
    agent.tick()
    assert port.on("cmd") == []  # never driving: nothing to stop
    port.deliver("desired", Twist(Header(0.6, 0, "seq"), 0.4, 0.0))
    agent.tick()
    assert port.on("cmd")[-1].v == pytest.approx(0.4)  # type: ignore[attr-defined]
    for t in (1.2, 1.3, 1.4):  # the layer above fell silent
        port.t = t
        agent.tick()
    sent = port.on("cmd")
    assert len(sent) == 2 and (sent[-1].v, sent[-1].omega) == (0.0, 0.0)  # type: ignore[attr-defined]


def test_a_broken_odometry_steers_blind_and_the_heading_comes_back_after_it() -> None:
    import numpy as np

    agent, port = schema()
    port.deliver("laser", laser_scan(load_robot("scooter").sensors.laser, np.full(181, 8.0)))
    for i, theta in enumerate([0.0, math.nan, math.nan, 0.2]):
        port.t = 0.1 * i
        port.deliver("odom", Odometry(x=0.1 * i, y=0.0, theta=theta))
        port.deliver("desired", Twist(Header(port.t, i, "seq"), 0.4, 0.0))
        agent.tick()
    omegas = [c.omega for c in port.on("cmd")]  # type: ignore[attr-defined]
    assert len(omegas) == 4 and all(math.isfinite(w) for w in omegas)
    assert omegas[-1] == pytest.approx(0.0, abs=1e-9)  # a fresh reference where it points now


def test_backing_up_and_turning_on_the_spot_pass_through_unchanged() -> None:
    agent, port = schema()
    port.deliver("desired", Twist(Header(0.0, 0, "seq"), -0.2, 0.5))
    agent.tick()
    assert (port.on("cmd")[-1].v, port.on("cmd")[-1].omega) == (-0.2, 0.5)  # type: ignore[attr-defined]


def test_an_unknown_field_parameter_names_its_key_and_line() -> None:
    text = "agents:\n  a:\n    kind: motor-schema\n    params:\n      field: {swril: 2.0}\n"
    with pytest.raises(ImaError, match="unknown field parameter 'swril'") as err:
        load_graph(text)
    assert err.value.key == "agents.a.params.field.swril" and err.value.line in (4, 5)
