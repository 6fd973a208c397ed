"""The drive cannot be fooled: stamps that are NaN, future or backward are stale, freshness is by
receipt on a monotonic clock, a sensor that sees nothing, repeats itself or is malformed is
blind, and a person's slow teleop holds the route off without ever outliving the deadman."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from agents.resource.drive import Blind, DriveAgent, Halt
from agents.resource.simulator import laser_scan, sonar_ring
from ima.config import validate as build_params
from ima.freshness import Freshness, counts_from
from ima.messages import Header, LaserScan, RangeArray, Twist
from ima.robot import load_robot
from ima.testing import TestPort

SCOOTER = load_robot("scooter")
LASER, SONAR = SCOOTER.sensors.laser, SCOOTER.sensors.sonar
assert LASER is not None and SONAR is not None
RNG = np.random.default_rng(7)


class ClockPort(TestPort):
    """A test port whose graph clock (``t``) and monotonic clock (``mono``) differ: a wall
    clock that can be stepped, and the clock that cannot."""

    def __init__(self) -> None:
        super().__init__()
        self.mono = 100.0

    def monotonic(self) -> float:
        return self.mono

    def step(self, dt: float) -> None:
        self.t += dt
        self.mono += dt


def drive(port: TestPort | None = None, **params: Any) -> tuple[DriveAgent, TestPort]:
    port = port if port is not None else TestPort()
    values = {"layers": ["teleop", "auto"], **params}
    agent = DriveAgent("drive", build_params(DriveAgent.Params, values), port)
    agent.setup()
    return agent, port


def scan(t: float, ranges: Any = None) -> LaserScan:
    """A noisy scan of walls 3-5 m away (fresh noise every call), or ``ranges``."""
    r = RNG.uniform(3.0, 5.0, 181) if ranges is None else np.broadcast_to(ranges, (181,))
    msg = laser_scan(LASER, np.asarray(r, np.float32).copy())
    msg.header = Header(t, 0, "sim", "laser")
    return msg


def sweep(t: float, ranges: Any = 4.0) -> RangeArray:
    msg = sonar_ring(SONAR, np.broadcast_to(np.asarray(ranges, np.float32), (17,)).copy())
    msg.header = Header(t, 0, "sim", "sonar")
    return msg


def feed(agent: DriveAgent, port: TestPort, t: float, **over: Any) -> tuple[float, Any]:
    """Deliver the sensors (``laser=``/``sonar=`` to override) and a 0.4 m/s command at graph
    time ``t``, tick, and return the command sent and the status's data."""
    if isinstance(port, ClockPort):
        port.mono += t - port.t
    port.t = t
    port.deliver("laser", over.get("laser", scan(t)))
    port.deliver("sonar", over.get("sonar", sweep(t)))
    port.deliver("auto", over.get("auto", Twist(Header(t, 0, "seq"), 0.4, 0.0)))
    agent.tick()
    return port.on("cmd")[-1].v, port.on("status")[-1].data


# --- the stamps --------------------------------------------------------------------------------


@given(stamp=st.one_of(st.just(math.nan), st.just(math.inf), st.just(-math.inf),
                       st.floats(0.31, 1e12), st.floats(-1e12, -0.31)))  # fmt: skip
def test_a_stamp_not_finite_or_far_from_now_is_stale(stamp: float) -> None:
    assert counts_from(stamp, 0.0, 50.0, 0.3) is None
    fresh = Freshness(0.3)
    assert not fresh.heard(stamp, 0.0, 50.0) and not fresh.fresh(50.0)


@given(age=st.floats(0.0, 0.29), later=st.floats(0.0, 10.0))
def test_freshness_counts_from_receipt_less_the_age_at_receipt(age: float, later: float) -> None:
    assume(abs(age + later - 0.3) > 1e-6)
    fresh = Freshness(0.3)
    assert fresh.heard(10.0 - age, 10.0, 500.0)
    assert fresh.age(500.0 + later) == pytest.approx(age + later)
    assert fresh.fresh(500.0 + later) == (age + later < 0.3)
    assert not fresh.heard(10.0 - age - 0.01, 10.0, 500.1)  # going back: stale


def test_after_a_nan_stamped_scan_a_dead_sensor_still_stops_the_base() -> None:
    agent, port = drive()
    assert feed(agent, port, 0.0)[0] == 0.4
    v, data = feed(agent, port, 0.1, laser=scan(math.nan))
    assert v == 0.0 and data["blind"] == {"laser": Blind.STALE.value}
    assert feed(agent, port, 0.2)[0] == 0.4  # the next good scan: drives again
    # then both range sensors die: only commands come
    for t in np.arange(0.3, 3.0, 0.05):
        port.t = float(t)
        port.deliver("auto", Twist(Header(float(t), 0, "seq"), 0.4, 0.0))
        agent.tick()
        if t > 0.2 + agent.sensor_timeout + 1e-9:
            assert port.on("cmd")[-1].v == 0.0
            assert port.on("status")[-1].data["halt"] == Halt.BLIND.value


@pytest.mark.parametrize("stamp", [math.nan, math.inf, 1e9], ids=["nan", "inf", "future"])
def test_a_command_stamped_nan_inf_or_far_future_never_keeps_the_base_driving(
    stamp: float,
) -> None:
    agent, port = drive()
    feed(agent, port, 0.0)
    _, data = feed(agent, port, 0.1, auto=Twist(Header(stamp, 0, "evil"), 0.5, 0.0))
    assert data["rejections"] == 1 and data["last_rejection"]["source"] == "evil"
    # the sender then falls silent: the base stops within the deadman of the last good one
    for t in (0.2, 0.4, 0.55, 0.7):
        port.t = t
        port.deliver("laser", scan(t))
        port.deliver("sonar", sweep(t))
        agent.tick()
        # NaN or inf poisons the layer (stopped at once); a future stamp is refused, and the
        # last good command lives out its timeout, no longer
        good = math.isfinite(stamp) and t <= 0.0 + agent.params.timeout
        assert port.on("cmd")[-1].v == (0.4 if good else 0.0)


def test_a_wall_clock_stepped_back_does_not_stretch_the_deadman() -> None:
    port = ClockPort()
    agent, _ = drive(port)
    assert feed(agent, port, 10.0)[0] == 0.4
    last_mono = port.mono
    port.t -= 0.3  # the wall clock steps back 0.3 s; the monotonic clock does not
    for k in range(1, 20):
        port.mono = last_mono + 0.05 * k
        port.t += 0.05
        port.deliver("laser", scan(port.t))
        port.deliver("sonar", sweep(port.t))
        agent.tick()
        if port.mono - last_mono > agent.params.timeout + 1e-9:  # (scans going back are
            assert port.on("cmd")[-1].v == 0.0  # stale too: it stops sooner, never later)


def test_a_backward_stamp_on_a_command_is_refused_not_held() -> None:
    agent, port = drive()
    feed(agent, port, 1.0)
    port.t = 1.05
    port.deliver("auto", Twist(Header(0.9, 1, "seq"), 0.1, 0.0))
    assert agent.last_rejection is not None and "back" in agent.last_rejection["reason"]


# --- seeing -----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("laser", "sonar"),
    [(math.inf, math.inf), (1e30, 1e30), (LASER.range_max, SONAR.range_max), (math.nan, 1e30)],
    ids=["inf", "1e30", "at-range-max", "nan-and-1e30"],
)
def test_every_range_sensor_seeing_nothing_at_once_is_blind_not_clear(
    laser: float, sonar: float
) -> None:
    agent, port = drive()
    v, data = feed(agent, port, 0.0, laser=scan(0.0, laser), sonar=sweep(0.0, sonar))
    assert v == 0.0 and data["halt"] == Halt.BLIND.value
    if not math.isnan(laser):
        assert data["blind"] == {"laser": "nothing", "sonar": "nothing"}
    # one sensor seeing a wall is enough to drive
    assert feed(agent, port, 0.1, sonar=sweep(0.1, sonar))[0] == 0.4


def test_a_robot_described_for_an_open_field_may_see_nothing(tmp_path: Path) -> None:
    text = (
        Path(SCOOTER.file)
        .read_text()
        .replace("    range_max: 8.0\n", "    range_max: 8.0\n    may_see_nothing: true\n")
    )
    (tmp_path / "open.yaml").write_text(text)
    agent, port = drive(robot=str(tmp_path / "open.yaml"))
    v, data = feed(agent, port, 0.0, laser=scan(0.0, math.inf), sonar=sweep(0.0, math.inf))
    assert v == 0.4 and data["blind"] == {}


def test_a_noisy_laser_repeating_the_same_scan_while_the_base_moves_is_frozen() -> None:
    agent, port = drive()
    frozen = scan(0.0)
    states = []
    for k in range(12):
        t = 0.1 * k
        copy = scan(t, frozen.ranges)
        states.append(feed(agent, port, t, laser=copy))
    assert states[0][0] == 0.4 and states[-1][0] == 0.0
    assert states[-1][1]["blind"] == {"laser": Blind.FROZEN.value}
    assert feed(agent, port, 1.3)[0] == 0.4  # a living scan again


def test_the_same_scan_while_the_base_stands_still_is_not_frozen() -> None:
    agent, port = drive()
    still = scan(0.0)
    for k in range(12):
        t = 0.1 * k
        port.t = t
        port.deliver("laser", scan(t, still.ranges))
        port.deliver("sonar", sweep(t))
        agent.tick()  # no command: the base stands
    assert port.on("status")[-1].data["blind"] == {}


@pytest.mark.parametrize(
    ("name", "msg"),
    [
        ("laser", laser_scan(LASER, np.full(90, 4.0, np.float32))),
        ("sonar", RangeArray(Header(0.0, 0, "sim"), 0.5, 10.0, 0.4, np.full(17, 4.0),
                             np.zeros(16))),
        ("sonar", RangeArray(Header(0.0, 0, "sim"), 0.5, 10.0, 0.4, np.full(5, 4.0))),
    ],
    ids=["short-laser", "sonar-lengths-differ", "short-sonar"],
)  # fmt: skip
def test_a_malformed_range_message_is_blind_and_the_drive_lives_on(name: str, msg: Any) -> None:
    agent, port = drive()
    feed(agent, port, 0.0)
    msg.header = Header(0.1, 0, "sim", name)
    v, data = feed(agent, port, 0.1, **{name: msg})
    assert v == 0.0 and data["blind"] == {name: Blind.MALFORMED.value}
    assert feed(agent, port, 0.2)[0] == 0.4


# --- teleop hold ------------------------------------------------------------------------------


def test_one_hertz_teleop_holds_the_route_off_and_stops_between_its_messages() -> None:
    agent, port = drive()
    hold, timeout = SCOOTER.teleop_hold, agent.params.timeout
    sent: list[tuple[float, float, str | None]] = []
    for k in range(0, 120):  # 6 s at 20 Hz; the route's command every tick
        t = round(0.05 * k, 3)
        port.t = t
        port.deliver("laser", scan(t))
        port.deliver("sonar", sweep(t))
        port.deliver("auto", Twist(Header(t, 0, "seq"), 0.4, 0.0))
        if k % 20 == 0 and t <= 2.0:  # a person's Twist at 1 Hz: 0 s, 1 s, 2 s
            port.deliver("teleop", Twist(Header(t, 0, "panel"), 0.2, 0.1))
        agent.tick()
        sent.append((t, port.on("cmd")[-1].v, port.on("status")[-1].data["halt"]))
    for t, v, halt in sent:
        since = t - math.floor(t) if t <= 2.0 + timeout else t - 2.0
        if (t <= 2.0 and since <= timeout + 1e-9) or 2.0 < t <= 2.0 + timeout + 1e-9:
            assert v == 0.2, t  # the person drives
        elif t <= 2.0 + hold + 1e-9:
            assert v == 0.0 and halt == Halt.HOLD.value, t  # between messages: stopped, held
        else:
            assert v == 0.4, t  # the hold is over: the route drives again
