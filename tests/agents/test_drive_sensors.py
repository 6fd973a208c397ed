"""The drive's deadman on its range sensors: a silent or invalid laser (or sonar) stops the base
within 0.5 s of graph time, the status says which and why, and a good scan lets it drive on."""

from __future__ import annotations

import itertools
import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_drive import Run, drive_alone, sim_graph

from agents.resource.drive import Blind, DriveAgent, Halt, has_valid_reading
from agents.resource.fault import insert_fault
from agents.resource.simulator import laser_scan, sonar_ring
from ima.errors import ImaError
from ima.graph import Graph, builtin_graphs, load_graph
from ima.messages import Header, LaserScan, RangeArray, Status, Twist
from ima.robot import load_robot
from ima.testing import TestPort

SCOOTER = load_robot("scooter")
LASER, SONAR = SCOOTER.sensors.laser, SCOOTER.sensors.sonar
assert LASER is not None and SONAR is not None


def scan(t: float, ranges: Any = 7.5, range_min: float | None = None) -> LaserScan:
    msg = laser_scan(LASER, np.broadcast_to(np.asarray(ranges, np.float32), (181,)).copy())
    msg.header = Header(t, 0, "sim", "laser")
    if range_min is not None:
        msg.range_min = range_min
    return msg


def sweep(t: float, ranges: Any = 9.5) -> RangeArray:
    msg = sonar_ring(SONAR, np.broadcast_to(np.asarray(ranges, np.float32), (17,)).copy())
    msg.header = Header(t, 0, "sim", "sonar")
    return msg


def drive_at(agent: DriveAgent, port: TestPort, t: float) -> tuple[Twist, Status]:
    """Offer a fresh 0.4 m/s on ``auto`` and tick the drive at ``t``."""
    port.t = t
    port.deliver("auto", Twist(Header(t, 0, "seq"), 0.4, 0.0))
    agent.tick()
    return port.on("cmd")[-1], port.on("status")[-1]


def test_a_laser_silent_past_the_timeout_stops_the_base_and_a_new_scan_frees_it() -> None:
    agent, port = drive_alone(layers=["auto"])
    assert agent.watched == ("laser", "sonar")
    port.deliver("laser", scan(0.0))
    for t in (0.0, 0.1, 0.2, 0.29, 0.31, 0.4, 0.5):
        port.deliver("sonar", sweep(t))  # the sonar is fine throughout
        cmd, status = drive_at(agent, port, t)
        if t < 0.3:
            assert cmd.v == 0.4 and status.data["halt"] is None and status.data["blind"] == {}
        else:
            assert (cmd.v, cmd.omega) == (0.0, 0.0)
            assert status.data["blind"] == {"laser": Blind.SILENT.value}
            assert status.data["halt"] == Halt.BLIND.value and status.level == "warn"
    port.deliver("laser", scan(0.6))
    assert drive_at(agent, port, 0.6)[0].v == 0.4


def test_a_drive_that_never_heard_its_sensors_does_not_move() -> None:
    agent, port = drive_alone(layers=["auto"])
    cmd, status = drive_at(agent, port, 0.0)
    assert cmd.v == 0.0
    assert status.data["blind"] == {"laser": "silent", "sonar": "silent"}


@pytest.mark.parametrize(
    ("ranges", "range_min"),
    [(math.nan, None), (-1.0, None), (0.05, 0.1), (-math.inf, None)],
    ids=["nan", "negative", "below-minimum", "minus-infinity"],
)
def test_a_scan_with_no_valid_reading_stops_the_base_at_once(ranges: float, range_min: Any) -> None:
    agent, port = drive_alone(layers=["auto"])
    port.deliver("sonar", sweep(0.0))
    port.deliver("laser", scan(0.0))
    assert drive_at(agent, port, 0.0)[0].v == 0.4
    port.deliver("laser", scan(0.05, ranges, range_min))
    cmd, status = drive_at(agent, port, 0.05)
    assert (cmd.v, cmd.omega) == (0.0, 0.0)
    assert status.data["blind"] == {"laser": Blind.INVALID.value}


def test_an_open_scan_of_infinities_and_a_scan_with_one_good_beam_are_valid() -> None:
    assert has_valid_reading(np.full(181, np.inf), 0.0)  # REP 117: nothing in range
    one = np.full(181, np.nan)
    one[90] = 3.0
    assert has_valid_reading(one, 0.0)
    assert not has_valid_reading(np.zeros(0), 0.0)


def test_an_invalid_sonar_sweep_stops_the_base_too() -> None:
    agent, port = drive_alone(layers=["auto"])
    port.deliver("laser", scan(0.0))
    port.deliver("sonar", sweep(0.0, math.nan))
    cmd, status = drive_at(agent, port, 0.0)
    assert cmd.v == 0.0 and status.data["blind"] == {"sonar": "invalid"}


def test_watching_only_the_laser_or_nothing() -> None:
    agent, port = drive_alone(layers=["auto"], sensors=["laser"])
    port.deliver("laser", scan(0.0))
    assert drive_at(agent, port, 0.0)[0].v == 0.4  # no sonar, and none watched
    off, off_port = drive_alone(layers=["auto"], sensor_timeout=0.0)
    off_port.deliver("laser", scan(0.0))
    off_port.deliver("sonar", sweep(0.0))
    assert off.watched == () and drive_at(off, off_port, 5.0)[0].v == 0.4  # stale, unwatched


@pytest.mark.parametrize(
    ("params", "key", "text"),
    [
        ("sensors: [camera]", "agents.drive.params.sensors[0]", "not a range sensor"),
        ("sensor_timeout: 0.05", "agents.drive.params.sensor_timeout", "period"),
    ],
)
def test_bad_sensor_parameters_name_the_key(params: str, key: str, text: str) -> None:
    with pytest.raises(ImaError) as err:
        load_graph(f"agents:\n  drive:\n    kind: drive\n    params:\n      {params}\n")
    assert err.value.key == key and text in err.value.what


reading = st.one_of(
    st.floats(-20, 20, allow_nan=False, width=32),
    st.sampled_from([math.nan, math.inf, -math.inf]),
)


@settings(max_examples=150, deadline=None)
@given(ranges=st.lists(reading, min_size=181, max_size=181))
def test_any_scan_either_lets_the_command_through_the_estop_or_stops(ranges: list[float]) -> None:
    agent, port = drive_alone(layers=["auto"])
    port.deliver("sonar", sweep(0.0))
    port.deliver("laser", scan(0.0, ranges))
    cmd, status = drive_at(agent, port, 0.0)
    assert math.isfinite(cmd.v) and math.isfinite(cmd.omega)
    if not has_valid_reading(np.asarray(ranges), 0.0):
        assert (cmd.v, cmd.omega) == (0.0, 0.0) and status.data["blind"] == {"laser": "invalid"}
    else:
        assert cmd.v in (0.0, 0.4) and status.data["blind"] == {}


# --- closed loop: the simulator, a fault on one stream, the drive --------------------------------

FAULT_START, FAULT_END = 2.0, 4.0


def faulty(address: str, mode: str) -> Graph:
    g = sim_graph({"auto": {"v": 0.4}}).to_dict()
    insert_fault(g["agents"], address, mode, FAULT_START, FAULT_END)  # type: ignore[arg-type]
    return Graph.from_dict(g)


def still_from(run: Run, after: float, until: float) -> float:
    """The first pose time after ``after`` from which the true base stood still to ``until``."""
    rows = [(t, x, y) for t, x, y, _ in run.poses]
    moving = [
        t0
        for (t0, x0, y0), (_, x1, y1) in itertools.pairwise(rows)
        if t0 <= until and math.hypot(x1 - x0, y1 - y0) > 1e-9
    ]
    return max(after, max(moving, default=after))


@pytest.mark.parametrize(
    ("address", "mode", "blind"),
    [
        ("sim/laser", "silent", {"laser": "silent"}),
        ("sim/laser", "nan", {"laser": "invalid"}),
        ("sim/sonar", "silent", {"sonar": "silent"}),
        ("sim/sonar", "nan", {"sonar": "invalid"}),
    ],
)
def test_a_blind_sensor_stops_the_simulated_base_within_half_a_second(
    address: str, mode: str, blind: dict[str, str]
) -> None:
    run = Run(faulty(address, mode), 6.0)
    stopped = still_from(run, FAULT_START, FAULT_END - 0.1)
    assert stopped - FAULT_START <= 0.5, stopped  # the true base, on simulated time
    first_stop = min(c.header.stamp for c in run.cmds if c.header.stamp > 1.0 and c.v == 0.0)
    assert first_stop - FAULT_START <= 0.5  # and the drive's own output before it
    assert run.cmd_at(1.9).v == 0.4 and run.speed_after(1.0) > 0.35  # driving before the fault
    during = [s for s in run.statuses if FAULT_START + 0.5 < s.header.stamp < FAULT_END]
    assert during and all(s.data["blind"] == blind for s in during)
    assert run.cmd_at(FAULT_END + 0.3).v == 0.4  # the sensor is back: it drives on
    assert run.speed_after(FAULT_END + 0.3) > 0.35


def test_a_slow_lidar_gets_two_periods_and_a_robot_without_sonar_watches_its_laser() -> None:
    agent, _ = drive_alone(robot="turtlebot3", layers=["auto"])
    assert agent.watched == ("laser",)
    assert agent.sensor_timeout == pytest.approx(0.4)  # LDS-01 at 5 Hz
    scooter, _ = drive_alone(layers=["auto"])
    assert scooter.sensor_timeout == pytest.approx(0.3)


@pytest.mark.parametrize("name", sorted(builtin_graphs()))
def test_every_built_in_drive_waits_longer_than_its_sensors_period(name: str) -> None:
    """A sensor published slower than the drive's timeout would stop the base between every
    two scans (the teach graph records at 3 Hz): each built-in graph's drive allows at least
    1.5 periods of the rate its simulator publishes each watched sensor at."""
    graph = load_graph(name)
    for spec in graph.agents.values():
        if spec.cls is not DriveAgent:
            continue
        drive = DriveAgent("drive", spec.params, TestPort())
        drive.setup()
        sims = [s for s in graph.agents.values() if s.kind == "simulator"]
        for sensor in drive.watched:
            described = getattr(drive.robot.sensors, sensor).rate
            rate = sims[0].params.rates.get(sensor, described) if sims else described
            assert drive.sensor_timeout >= 1.5 / rate, (name, sensor, rate)
