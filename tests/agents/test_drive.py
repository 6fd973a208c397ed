"""The drive base in closed loop with the simulator: subsumption, deadman, refusals, e-stop."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from agents.resource.drive import DriveAgent
from agents.resource.simulator import laser_scan, sonar_ring
from behaviors.sonar_filter import SonarDebounce
from ima.config import validate as build_params
from ima.errors import ImaError
from ima.graph import Graph, load_graph
from ima.inline import InlineRunner
from ima.messages import Header, Status, Twist
from ima.robot import load_robot
from ima.testing import TestPort

CRUISE = "agents.behavior.cruise:CruiseAgent"
SCOOTER = load_robot("scooter")
WALL_X = 41.2  # the east end of fgh3's south corridor


def sim_graph(
    sources: dict[str, dict[str, Any]],
    drive: dict[str, Any] | None = None,
    start: tuple[float, float, float] = (3.0, 0.0, 0.0),
) -> Graph:
    """Simulator + drive; each source a cruise agent feeding the drive layer it is named for."""
    agents: dict[str, Any] = {
        "sim": {
            "kind": "simulator",
            "rate": 30,
            "params": {"world": "fgh3", "start": list(start), "people": False, "camera": False,
                       "rates": {"laser": 10, "sonar": 10, "odom": 10, "pose": 30}},
            "inputs": {"cmd": "drive/cmd"},
        },
        "drive": {
            "kind": "drive",
            "rate": 20,
            "params": {"layers": ["teleop", "auto"], **(drive or {})},
            "inputs": {"laser": "sim/laser", "sonar": "sim/sonar",
                       **{layer: f"{layer}/cmd" for layer in sources}},
        },
    }  # fmt: skip
    for layer, params in sources.items():
        agents[layer] = {"kind": CRUISE, "params": params}
    return Graph.from_dict({"clock": "sim", "clock_owner": "sim", "agents": agents})


class Run:
    """An inline run with the drive's commands and statuses and the true pose at every step."""

    def __init__(self, g: Graph, seconds: float) -> None:
        self.cmds: list[Twist] = []
        self.statuses: list[Status] = []
        self.poses: list[tuple[float, float, float, float]] = []
        with InlineRunner(g) as runner:
            runner.subscribe("drive/cmd", self.cmds.append)  # type: ignore[arg-type]
            runner.subscribe("drive/status", self.statuses.append)  # type: ignore[arg-type]
            sim = runner.agents["sim"].sim  # type: ignore[attr-defined]
            runner.subscribe(
                "sim/pose", lambda m: self.poses.append((m.header.stamp, m.x, m.y, sim.twist[0]))
            )  # type: ignore[attr-defined]
            runner.run(max_time=seconds)
            self.collisions = list(sim.collisions)
            self.final = sim.pose

    def cmd_at(self, t: float) -> Twist:
        return [c for c in self.cmds if c.header.stamp <= t + 1e-9][-1]

    def speed_after(self, t: float) -> float:
        return max(abs(v) for s, _, _, v in self.poses if s > t)


def test_teleop_suppresses_auto_and_auto_resumes_when_teleop_goes_quiet() -> None:
    run = Run(
        sim_graph({
            "teleop": {"v": 0.0, "omega": 0.5, "start": 2.0, "stop": 4.0},
            "auto": {"v": 0.3, "omega": 0.0},
        }),
        6.0,
    )  # fmt: skip
    assert (run.cmd_at(1.5).v, run.cmd_at(1.5).omega) == (0.3, 0.0)
    for t in (2.2, 3.0, 3.9):
        assert (run.cmd_at(t).v, run.cmd_at(t).omega) == (0.0, 0.5)
    # teleop's last word at 3.9 s stays fresh for 0.5 s; then the base stops, and auto takes
    # over again only once the person's hold (1.5 s from the last word) has passed
    assert run.cmd_at(4.35).omega == 0.5
    assert (run.cmd_at(4.5).v, run.cmd_at(4.5).omega) == (0.0, 0.0)
    assert {s.data["halt"] for s in run.statuses if 4.45 < s.header.stamp < 5.35} == {"hold"}
    assert (run.cmd_at(5.6).v, run.cmd_at(5.6).omega) == (0.3, 0.0)
    winners = {s.data["winner"] for s in run.statuses if 2.2 < s.header.stamp < 4.0}
    assert winners == {"teleop"}


def test_the_deadman_stops_the_base_when_the_source_falls_silent() -> None:
    run = Run(sim_graph({"auto": {"v": 0.4, "stop": 3.0}}), 5.0)
    assert run.cmd_at(2.9).v == 0.4
    last = max(c.header.stamp for c in run.cmds if c.v != 0.0)
    assert 3.3 < last <= 3.0 + 0.5  # the last command held for the timeout, no longer
    assert run.speed_after(2.9 + 0.5 + 0.1) < 1e-3  # the base itself stands still
    assert run.statuses[-1].data["winner"] is None


def test_the_emergency_stop_overrides_a_full_speed_command_at_a_wall() -> None:
    run = Run(sim_graph({"auto": {"v": 0.5}}, start=(WALL_X - 6.0, 0.0, 0.0)), 16.0)
    assert run.collisions == []
    gap = WALL_X - (run.final[0] + 0.5)
    # at the stop distance (within the laser's 1 cm resolution), less at most a scan of travel
    assert 0.5 - 0.05 - 0.01 < gap < 0.5 + 0.01
    assert run.cmds[-1].v == 0.0 and run.statuses[-1].data["estop"] is True
    assert run.speed_after(15.0) < 1e-3


def test_without_the_emergency_stop_the_same_drive_hits_the_wall() -> None:
    g = sim_graph({"auto": {"v": 0.5}}, {"estop": False}, start=(WALL_X - 6.0, 0.0, 0.0))
    assert [c.other for c in Run(g, 16.0).collisions][:1] == ["east wall, rooms 343-349"]


def test_under_the_emergency_stop_the_robot_can_still_turn_and_back_away() -> None:
    g = sim_graph(
        {"teleop": {"v": -0.2, "omega": 0.3, "start": 13.0}, "auto": {"v": 0.5}},
        start=(WALL_X - 6.0, 0.0, 0.0),
    )
    run = Run(g, 15.0)
    assert run.cmd_at(14.0).v == pytest.approx(-0.2) and run.cmd_at(14.0).omega == 0.3
    assert WALL_X - (run.final[0] + 0.5) > 0.6  # backed away from the wall


def test_a_nan_command_is_refused_named_by_its_source_and_the_base_stops() -> None:
    with pytest.raises(ImaError, match="must be a finite number, got nan"):
        sim_graph({"teleop": {"v": math.nan}})  # a NaN written in a graph is refused at load
    g = sim_graph({"teleop": {"v": 0.0}, "auto": {"v": 0.4}})
    g.agents["teleop"].params.v = math.nan  # a source gone wrong at run time
    run = Run(g, 3.0)
    assert all(c.v == 0.0 and c.omega == 0.0 for c in run.cmds)  # auto does not take over
    assert run.speed_after(0.0) < 1e-3
    status = run.statuses[-1].data
    assert status["rejections"] > 0 and status["poisoned"] == ["teleop"]
    assert status["last_rejection"]["source"] == "teleop"
    assert "not a finite number" in status["last_rejection"]["reason"]


def drive_alone(**params: Any) -> tuple[DriveAgent, TestPort]:
    port = TestPort()
    values = dict(params)
    agent = DriveAgent("drive", build_params(DriveAgent.Params, values), port)
    agent.setup()
    return agent, port


def offer(port: TestPort, layer: str, v: float, omega: float, t: float) -> None:
    port.deliver(layer, Twist(Header(t, 0, "src"), v, omega))


finite = st.floats(-5, 5, allow_nan=False)
anything = st.one_of(finite, st.just(math.nan), st.just(math.inf), st.just(-math.inf))


@settings(max_examples=200, deadline=None)
@given(v=anything, omega=anything)
def test_any_offer_gives_a_finite_command_within_the_limits(v: float, omega: float) -> None:
    agent, port = drive_alone(layers=["auto"], estop=False)
    offer(port, "auto", v, omega, 0.0)
    agent.tick()
    cmd = port.sent[0][1]
    assert isinstance(cmd, Twist)
    assert -0.3 <= cmd.v <= 0.5 and -1.0 <= cmd.omega <= 1.0
    if not (math.isfinite(v) and math.isfinite(omega)):
        assert (cmd.v, cmd.omega) == (0.0, 0.0)
    elif abs(v) <= 0.3 and abs(omega) <= 1.0:
        assert (cmd.v, cmd.omega) == (v, omega)


def clear_scan() -> np.ndarray:
    """Walls far off, just inside the laser's range (at its range_max it would see nothing)."""
    return np.full(181, 7.9, dtype=np.float32)


def test_a_lone_short_sonar_echo_does_not_stop_the_base_but_a_repeated_one_does() -> None:
    agent, port = drive_alone(layers=["auto"])
    port.deliver("laser", laser_scan(SCOOTER.sensors.laser, clear_scan()))
    ring = np.full(17, 10.0, dtype=np.float32)
    short = ring.copy()
    short[6] = 0.5  # straight ahead at the sonar's shortest range: 0.48 m from the bumper
    port.deliver("sonar", sonar_ring(SCOOTER.sensors.sonar, ring))
    port.deliver("sonar", sonar_ring(SCOOTER.sensors.sonar, short))  # cross-talk: one sweep
    offer(port, "auto", 0.4, 0.0, 0.0)
    assert agent.decide(0.0).command.v == 0.4
    port.deliver(
        "sonar", sonar_ring(SCOOTER.sensors.sonar, short)
    )  # the echo repeats: a real obstacle
    state = agent.decide(0.0)
    assert state.command.v == 0.0 and state.estop


def test_the_laser_stops_the_base_at_once_without_waiting_for_a_second_scan() -> None:
    agent, port = drive_alone(layers=["auto"])
    port.deliver("sonar", sonar_ring(SCOOTER.sensors.sonar, np.full(17, 10.0, np.float32)))
    scan = clear_scan()
    scan[85:96] = 0.2 + 0.45  # 0.45 m in front of the bumper (laser 0.3 m ahead of 0.5)
    port.deliver("laser", laser_scan(SCOOTER.sensors.laser, scan))
    offer(port, "auto", 0.5, 0.2, 0.0)
    state = agent.decide(0.1)
    assert (state.command.v, state.command.omega, state.estop) == (0.0, 0.2, True)
    scan[85:96] = 0.2 + 0.6
    port.deliver("laser", laser_scan(SCOOTER.sensors.laser, scan))
    assert agent.decide(0.1).command.v == 0.5


def test_sonar_debounce_keeps_the_longer_of_the_last_two_sweeps() -> None:
    d = SonarDebounce(2)
    assert d(np.array([1.0, 2.0])) == pytest.approx([1.0, 2.0])  # no history: as read
    assert d(np.array([0.5, 3.0])) == pytest.approx([1.0, 3.0])
    assert d(np.array([0.6, 0.5])) == pytest.approx([0.6, 3.0])


@pytest.mark.parametrize(
    ("params", "key", "text"),
    [
        ("layers: [teleop, joystick]", "agents.drive.params.layers[1]", "unknown layer"),
        ("layers: [auto, auto]", "agents.drive.params.layers", "repeat"),
        ("layers: []", "agents.drive.params.layers", "at least one layer"),
        ("timeout: 0", "agents.drive.params.timeout", "greater than 0"),
        ("stop_distance: -0.1", "agents.drive.params.stop_distance", "greater than or equal to 0"),
    ],
)
def test_bad_drive_parameters_name_the_line_and_key(params: str, key: str, text: str) -> None:
    with pytest.raises(ImaError) as err:
        load_graph(f"agents:\n  drive:\n    kind: drive\n    params:\n      {params}\n")
    assert err.value.key == key and err.value.line in (4, 5)  # the params or the key
    assert text in err.value.what


def test_turning_on_the_spot_beside_a_box_is_refused_but_turning_away_is_not() -> None:
    from behaviors.turn_guard import turn_blocked

    corner_reach = math.hypot(0.5, 0.35)
    beside = np.array([[0.45, 0.40]])  # just off the front-left corner, 5 cm from the side
    # turning left swings the front-left corner out into it; turning right takes it away
    assert turn_blocked(beside, +1.0, 0.5, 0.35) is True
    assert turn_blocked(beside, -1.0, 0.5, 0.35) is False
    behind = np.array([[-0.45, 0.40]])  # off the rear-left corner: the other way round
    assert turn_blocked(behind, -1.0, 0.5, 0.35) is True
    assert turn_blocked(behind, +1.0, 0.5, 0.35) is False
    far = np.array([[0.0, corner_reach + 0.4]])
    assert not turn_blocked(far, -1.0, 0.5, 0.35) and not turn_blocked(far, 1.0, 0.5, 0.35)


@pytest.mark.parametrize("wired", [True, False])
def test_a_box_drawn_level_with_the_rear_still_blocks_the_corner_swing_with_odometry(
    wired: bool,
) -> None:
    """The box, seen ahead right by the laser, is beside the rear corner 1.4 m later, where
    the laser no longer looks: with odometry the remembered echo refuses the left turn that
    swings the rear right corner onto it, and lets the right turn pass."""
    from ima.messages import Odometry

    agent, port = drive_alone(layers=["auto"], estop=True)
    sonar = sonar_ring(SCOOTER.sensors.sonar, np.full(17, 10.0, dtype=np.float32))
    sonar.header.stamp = 2.8  # the sonar heard when the turn is decided
    scan = clear_scan()
    scan[55] = 0.87  # 35 degrees right of the laser: the box at (1.01, -0.50) from the centre
    if wired:
        port.deliver("odom", Odometry(Header(0.0, 0, "sim"), 0.0, 0.0, 0.0))
    first = laser_scan(SCOOTER.sensors.laser, scan)
    first.header.stamp = 0.0
    port.deliver("laser", first)
    port.deliver("sonar", sonar, t=2.8)
    port.deliver("sonar", sonar)
    if wired:
        port.deliver("odom", Odometry(Header(2.8, 0, "sim"), 1.4, 0.0, 0.0))
    later = laser_scan(SCOOTER.sensors.laser, clear_scan())
    later.header.stamp = 2.8
    port.deliver("laser", later)
    offer(port, "auto", 0.0, 1.0, 2.8)
    left = agent.decide(2.8)
    assert left.turn_blocked == wired
    assert left.command.omega == (0.0 if wired else 1.0)
    offer(port, "auto", 0.0, -1.0, 2.8)
    right = agent.decide(2.8)
    assert not right.turn_blocked and right.command.omega == -1.0


@pytest.mark.parametrize("still_there", [True, False])
def test_a_remembered_echo_the_laser_sees_again_is_taken_from_the_new_scan(
    still_there: bool,
) -> None:
    """Something ahead right of the front corner (a person) blocks the right turn while the
    laser sees it; once a new scan sees through where it stood, its remembered echo no longer
    does: in front of the laser, memory never overrides a fresh measurement."""
    from ima.messages import Odometry

    agent, port = drive_alone(layers=["auto"], estop=True)
    sonar = sonar_ring(SCOOTER.sensors.sonar, np.full(17, 10.0, dtype=np.float32))
    port.deliver("sonar", sonar)
    port.deliver("sonar", sonar)
    near = clear_scan()
    near[26] = 0.47  # 64 degrees right of the laser: (0.51, -0.42) from the centre
    for t in (0.0, 0.1):
        port.deliver("odom", Odometry(Header(t, 0, "sim"), 0.0, 0.0, 0.0), t=t)
        scan = laser_scan(SCOOTER.sensors.laser, near if t == 0.0 or still_there else clear_scan())
        scan.header.stamp = t
        port.deliver("laser", scan)
    offer(port, "auto", 0.0, -1.0, 0.1)
    right = agent.decide(0.1)
    assert right.turn_blocked == still_there
    assert right.command.omega == (0.0 if still_there else -1.0)
