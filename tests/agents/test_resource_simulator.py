"""The simulator agent: Scooter's sensors published into a graph, the base driven from it."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from ima.errors import ImaError
from ima.graph import Graph, load_graph
from ima.inline import InlineRunner
from ima.messages import Clock, Contact, LaserScan, Message, Odometry, Pose2D, RangeArray

CORRIDOR = (3.0, 0.0, 0.0)  # fgh3's south corridor, 2.4 m wide, heading east


def graph(sim: dict[str, Any], cruise: dict[str, Any] | None = None) -> Graph:
    agents: dict[str, Any] = {
        "sim": {
            "kind": "simulator",
            "rate": 30,
            "params": {"world": "fgh3", "start": list(CORRIDOR), "people": False,
                       "camera": False, **sim},
        }
    }  # fmt: skip
    if cruise is not None:
        agents["cruise"] = {"kind": "agents.behavior.cruise:CruiseAgent", "params": cruise}
        agents["sim"]["inputs"] = {"cmd": "cruise/cmd"}
    # the simulated base alone, driven straight by a test source: said so, past the drive
    top = {"clock": "sim", "clock_owner": "sim", "unsafe_wiring": True}
    return Graph.from_dict({**top, "agents": agents})


def run(g: Graph, seconds: float) -> tuple[InlineRunner, dict[str, list[Message]]]:
    runner = InlineRunner(g)
    seen: dict[str, list[Message]] = {}
    for out in runner.agents["sim"].outputs:
        runner.subscribe(f"sim/{out}", seen.setdefault(out, []).append)
    runner.run(max_time=seconds)
    runner.close()
    return runner, seen


def test_every_reading_comes_at_its_rate_stamped_with_the_simulated_time() -> None:
    _, seen = run(graph({"rates": {"laser": 10, "sonar": 5, "odom": 10, "pose": 2}}), 2.0)
    clocks = [m for m in seen["clock"] if isinstance(m, Clock)]
    assert [c.time for c in clocks[:3]] == pytest.approx([1 / 30, 2 / 30, 3 / 30])
    assert len(clocks) == 60
    assert len(seen["laser"]) == 20 and len(seen["sonar"]) == 10 and len(seen["pose"]) == 4
    assert all(m.header.stamp == pytest.approx(c.time) for m, c in zip(
        seen["clock"], clocks, strict=True))  # fmt: skip
    assert [m.header.stamp for m in seen["laser"][:2]] == pytest.approx([0.1, 0.2])
    assert seen["camera"] == []  # camera off


def test_the_laser_sees_the_corridor_walls_where_they_are() -> None:
    _, seen = run(graph({"rates": {"laser": 10, "sonar": 10}}), 0.2)
    scan = seen["laser"][-1]
    assert isinstance(scan, LaserScan)
    assert scan.angle_min == pytest.approx(-math.pi / 2)
    assert scan.angle_increment == pytest.approx(math.pi / 180)
    assert scan.ranges.shape == (181,)
    # beam 0 looks right, 180 left: the walls at y = -1.2 and +1.2, 1.2 m from the laser
    assert scan.ranges[0] == pytest.approx(1.2, abs=0.03)
    assert scan.ranges[180] == pytest.approx(1.2, abs=0.03)
    sonar = seen["sonar"][-1]
    assert isinstance(sonar, RangeArray)
    assert sonar.ranges.shape == sonar.angles.shape == (17,)
    assert sonar.angles[6] == pytest.approx(0.0) and sonar.angles[13] == pytest.approx(math.pi / 2)


def test_a_commanded_twist_moves_the_base_and_odometry_follows() -> None:
    rates = {"odom": 10, "pose": 10}
    _, seen = run(graph({"rates": rates}, {"v": 0.3, "omega": 0.0, "rate": 10}), 4.0)
    pose = seen["pose"][-1]
    odom = seen["odom"][-1]
    assert isinstance(pose, Pose2D) and isinstance(odom, Odometry)
    assert pose.header.frame_id == "world" and odom.header.frame_id == "odom"
    # 0.3 m/s from the first command (at t = 0.1 s, applied from the next step) to t = 4 s
    assert pose.x - CORRIDOR[0] == pytest.approx(0.3 * (4.0 - 0.1 - 1 / 30), abs=0.03)
    assert pose.y == pytest.approx(0.0, abs=1e-6)
    assert odom.x == pytest.approx(pose.x - CORRIDOR[0], abs=0.02)
    assert odom.v == pytest.approx(0.3, abs=0.01)


def test_driving_into_a_box_publishes_the_contact() -> None:
    sim = {"boxes": [[5.0, 0.0, 0.6, 0.6]], "rates": {"pose": 10}}
    _, seen = run(graph(sim, {"v": 0.5, "rate": 10}), 6.0)
    contacts = [m for m in seen["contact"] if isinstance(m, Contact)]
    assert len(contacts) >= 1
    assert contacts[0].active and contacts[0].other == "box:0"
    assert contacts[0].x == pytest.approx(5.0 - 0.3, abs=0.05)  # the box's near face
    x_front = seen["pose"][-1].x + 0.5  # type: ignore[attr-defined]
    assert x_front == pytest.approx(4.7, abs=0.02)  # the box stopped the base


def test_a_route_gives_the_start_pose() -> None:
    runner = InlineRunner(graph({"start": None, "route": "route3", "rates": {"pose": 30}}))
    seen: list[Message] = []
    runner.subscribe("sim/pose", seen.append)
    runner.run(max_time=0.1)
    runner.close()
    start = runner.agents["sim"].sim.world.routes["route3"].start  # type: ignore[attr-defined]
    assert (seen[0].x, seen[0].y) == pytest.approx(start[:2], abs=1e-6)  # type: ignore[attr-defined]


def test_seeded_runs_repeat_to_the_bit() -> None:
    rates = {"laser": 10, "sonar": 10}
    _, a = run(graph({"seed": 4, "rates": rates}), 1.0)
    _, b = run(graph({"seed": 4, "rates": rates}), 1.0)
    _, c = run(graph({"seed": 5, "rates": rates}), 1.0)
    same = [np.array_equal(x.ranges, y.ranges) for x, y in zip(a["laser"], b["laser"], strict=True)]
    assert all(same)
    assert not all(
        np.array_equal(x.ranges, y.ranges) for x, y in zip(a["laser"], c["laser"], strict=True)
    )


@pytest.mark.parametrize(
    ("params", "key", "text"),
    [
        ("rates: {lidar: 10}", "agents.sim.params.rates.lidar", "unknown sensor 'lidar'"),
        ("rates: {laser: -1}", "agents.sim.params.rates.laser", "greater than or equal to 0"),
        ("boxes: [[1, 2, 0, 1]]", "agents.sim.params.boxes[0]", "size > 0"),
        ("physics_hz: 60", "agents.sim.params.rate", "disagree"),
    ],
)
def test_bad_parameters_name_the_line_and_key(params: str, key: str, text: str) -> None:
    yaml = f"""
clock: sim
clock_owner: sim
agents:
  sim:
    kind: simulator
    rate: 30
    params:
      {params}
"""
    with pytest.raises(ImaError) as err:
        load_graph(yaml)
    assert err.value.key == key
    assert text in err.value.what
    assert err.value.line is not None


def test_an_unknown_route_is_named_with_the_known_ones() -> None:
    with pytest.raises(ImaError, match="no route 'route9'") as err:
        InlineRunner(graph({"start": None, "route": "route9"}))
    assert "route1" in (err.value.hint or "")
