"""The features and sequencer agents with plain calls (a hand-written FSM), and inline in fgh3."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from agents.environment.features import FeaturesAgent
from agents.sequence.fsm_agent import SequencerAgent
from commands.harness.trial import Ending, TrialSpec, run_trial, trial_graph
from ima.errors import ImaError
from ima.messages import (
    Compass,
    Dmu,
    Features,
    Header,
    Image,
    LaserScan,
    Message,
    Odometry,
    RangeArray,
    StateEvent,
    Status,
    Twist,
    decode,
    encode,
)
from ima.testing import TestPort
from sequencer.features.candidates import compute_features
from sequencer.fsm.events import (
    StateChange,
    StopCode,
    Trigger,
    describe,
    state_change,
    state_event,
)

FSM = """\
ima_fsm: 1
world: fgh3
route: route1
tau: 0.333333
initial: e1
accepting: [e2]
states:
- name: e1
  behavior: {name: move_forward, params: {v: 0.25}}
  duration: {mean: 9.0, max: 10.0}
  distance: {mean: 2.0, max: 2.5}
  signature: {laser.front: 7.9, compass: 90.0}
- name: e2
  behavior: {name: turn, params: {v: 0.1, omega: 0.4}}
  duration: {mean: 3.0, max: 4.0}
  distance: {mean: 0.5, max: 0.6}
  signature: {laser.front: 2.0, compass: 0.0}
transitions:
- source: e1
  dest: e2
  boundary: 1
  vote: 0.5
  guards:
  - {feature: laser.front, form: level, level: 4.0, direction: falling, before: 8.0, after: 2.0,
     tolerance: 0.2, smoothing: 3, confirm: 2, weight: 1.0}
end: {state: e2, guards: [], distance: {mean: 0.5, tolerance: 0.1}}
"""


def _fsm(tmp_path: Path, text: str = FSM, name: str = "fsm.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def _sequencer(path: Path, **params: Any) -> tuple[SequencerAgent, TestPort]:
    port = TestPort()
    params.setdefault("sequencer", "fsm")  # these drive the guards' votes by known samples
    agent = SequencerAgent("sequencer", SequencerAgent.Params(fsm=str(path), **params), port)
    agent.setup()
    return agent, port


def _scan(front: float) -> LaserScan:
    ranges = np.full(181, 1.0)  # a 2 m wide corridor
    ranges[80:101] = front
    return LaserScan(
        angle_min=-math.pi / 2, angle_increment=math.pi / 180, range_max=8.0, ranges=ranges
    )


_seq = 0


def _feed(port: TestPort, name: str, msg: Message, t: float) -> None:
    global _seq
    _seq += 1
    msg.header = Header(t, _seq, "test")
    port.deliver(name, msg)


def _drive(
    agent: SequencerAgent, port: TestPort, fronts: list[float], speed: float = 0.25, compass=90.0
) -> None:
    """One features sample (and odometry, laser) per tau, three ticks per sample."""
    for k, front in enumerate(fronts):
        t = k / 3
        port.t = t
        _feed(port, "odom", Odometry(x=speed * t), t)
        _feed(port, "laser", _scan(front), t)
        names = ["laser.front", "compass"]
        _feed(port, "features", Features(names=names, values=np.array([front, compass])), t)
        for _ in range(3):
            agent.tick()


def test_the_sequencer_drives_each_state_behaviour_and_stops_at_the_end(tmp_path: Path):
    agent, port = _sequencer(_fsm(tmp_path))
    _drive(agent, port, [8.0] * 5 + [2.0] * 40)
    cmds = port.on("cmd")
    # move_forward at 0.25 m/s, centred in the corridor: no turn asked
    assert cmds[0].v == pytest.approx(0.25) and cmds[0].omega == pytest.approx(0.0, abs=1e-6)
    assert any(c.v == pytest.approx(0.1) and c.omega == pytest.approx(0.4) for c in cmds)
    assert (cmds[-1].v, cmds[-1].omega) == (0.0, 0.0)  # one stop at the end
    changes = [c for e in port.on("state") if (c := state_change(e)) is not None]
    assert [(c.previous, c.state, c.trigger, c.boundary) for c in changes] == [
        ("", "e1", Trigger.START, None),
        ("e1", "e2", Trigger.GUARDS, 1),
        ("e2", "e2", Trigger.END_DISTANCE, None),
    ]
    assert changes[1].fired == ("laser.front",)
    assert len(port.on("state")) > 40  # a heartbeat every tick
    assert port.stop_codes == [StopCode.ROUTE_DONE] and "route done" in port.stopped[0]
    assert agent.done is not None and agent.failure is None
    assert [t.dest for t in agent.transitions] == ["e2", "e2"]
    n = len(port.sent)
    agent.tick()
    assert len(port.sent) == n  # nothing more after the end


def test_a_watchdog_failure_is_reported_and_the_robot_stopped(tmp_path: Path):
    agent, port = _sequencer(_fsm(tmp_path))
    _drive(agent, port, [7.0] * 90, speed=0.0)  # 30 s and the corridor's end never comes
    status = port.on("status")
    assert len(status) == 1 and status[0].level == "error"
    assert status[0].data["state"] == "e1"
    assert status[0].data["guards"]["laser.front"]["value"] == pytest.approx(7.0)
    assert (port.on("cmd")[-1].v, port.on("cmd")[-1].omega) == (0.0, 0.0)
    assert port.stopped and port.stopped[0].startswith("watchdog")
    assert agent.failure is not None and agent.done is None


def test_no_command_before_the_first_features(tmp_path: Path):
    agent, port = _sequencer(_fsm(tmp_path))
    for _ in range(10):
        agent.tick()
    assert port.on("cmd") == []  # the deadman holds the base


@pytest.mark.parametrize(("start", "first"), [("auto", "e2"), ("e2", "e2"), ("initial", "e1")])
def test_the_start_state(tmp_path: Path, start: str, first: str):
    agent, port = _sequencer(_fsm(tmp_path), start=start)
    _drive(agent, port, [2.2], compass=3.0)  # a short corridor ahead, heading north
    assert port.on("state")[0].state == first
    if start == "auto":
        assert port.on("state")[0].evidence["match_distance"]["e2"] < 0.1


def test_a_bad_start_or_file_is_an_error_at_setup(tmp_path: Path):
    with pytest.raises(ImaError, match="start state 'e7'"):
        _sequencer(_fsm(tmp_path), start="e7")
    with pytest.raises(ImaError, match="unknown behaviour"):
        _sequencer(_fsm(tmp_path, FSM.replace("name: turn", "name: os.system")))


def test_load_fsm_swaps_the_file_in_the_running_agent(tmp_path: Path):
    agent, port = _sequencer(_fsm(tmp_path))
    other = _fsm(tmp_path, FSM.replace("omega: 0.4", "omega: -0.4"), "other.yaml")
    _drive(agent, port, [8.0] * 3)
    reply = agent.load_fsm(Status(data={"path": str(other), "start": "e2"}))
    assert reply.level == "info" and agent.fsm_path == str(other)
    port.sent.clear()
    _drive(agent, port, [2.0])
    assert port.on("state")[0].state == "e2"
    assert port.on("cmd")[0].omega == pytest.approx(-0.4)
    bad = agent.load_fsm(Status(data={"path": str(tmp_path / "missing.yaml")}))
    assert bad.level == "error" and "cannot read" in bad.text


def test_the_features_agent_computes_what_the_learner_computes():
    port = TestPort()
    agent = FeaturesAgent("features", FeaturesAgent.Params(jpeg_quality=0), port)
    agent.setup()
    rng = np.random.default_rng(3)
    scan = _scan(5.0)
    sonar = RangeArray(range_max=10.0, ranges=rng.uniform(0.5, 9, 17), angles=np.zeros(17))
    dmu = Dmu(values=rng.normal(size=15))
    frame = rng.integers(0, 256, (24, 32, 3), dtype=np.uint8)
    msgs = {
        "laser": scan,
        "sonar": sonar,
        "dmu": dmu,
        "compass": Compass(heading_deg=-30.0),
        "camera": Image(data=frame),
    }
    for name, msg in msgs.items():
        _feed(port, name, msg, 0.0)
    for theta in (3.0, -3.0):  # the odometry yaw crosses pi: unwrapped, as the dataset does
        _feed(port, "odom", Odometry(x=1.0, y=2.0, theta=theta), 0.0)
    agent.tick()
    (out,) = port.on("features")
    live = dict(zip(out.names, out.values, strict=True))
    signals = {
        "laser": scan.ranges[None, :],
        "sonar": sonar.ranges[None, :],
        "odom": np.array([[1.0, 2.0, 2 * math.pi - 3.0]]),
        "dmu": dmu.values[None, :],
        "compass": np.array([330.0]),
    }
    offline = compute_features(signals, frame[None, ...])
    assert set(live) == set(offline.names)
    for n in offline.names:
        assert live[n] == pytest.approx(offline[n][0], rel=1e-12, abs=1e-12), n
    assert live["laser.front"] == pytest.approx(5.0)


def test_the_features_agent_waits_for_a_first_reading():
    port = TestPort()
    agent = FeaturesAgent("features", FeaturesAgent.Params(), port)
    agent.setup()
    agent.tick()
    assert port.sent == []


@pytest.mark.slow
def test_the_learned_route1_fsm_drives_inline_to_the_target(route_models):
    fsm = route_models.fsm("route1")
    res = run_trial(TrialSpec(fsm, "fgh3", "route1", seed=7))
    assert res.ending is Ending.ROUTE_DONE, res.report
    assert res.success and res.final_error < 1.0, (res.final_error, res.changes)
    crossings = [(c.boundary, c.previous, c.state) for c in res.changes if c.boundary]
    assert crossings == [(1, "e1", "e2"), (2, "e2", "e3")]


@pytest.mark.slow
@pytest.mark.parametrize(
    ("start", "state", "along"),
    [
        ((5.5, 25.1, math.pi + 0.1), "e1", (0, 75)),  # 2.5 m along the first corridor, askew
        ((0.0, 24.0, -math.pi / 2), "e3", (0, 20)),  # round the corner, facing the elevators
        ((0.0, 21.0, -math.pi / 2), "e3", (30, 70)),  # half way there: it drives the rest
    ],
)
def test_put_down_on_the_route_it_starts_in_the_matching_state_and_reaches_the_target(
    route_models, start: tuple[float, float, float], state: str, along: tuple[int, int]
):
    fsm = route_models.fsm("route1")
    res = run_trial(TrialSpec(fsm, "fgh3", "route1", seed=2, start=start, start_state="auto"))
    first = res.changes[0]
    assert first.trigger is Trigger.START and first.state == state, res.changes
    assert along[0] <= 100 * first.evidence["progress"] <= along[1], first
    assert res.ending is Ending.ROUTE_DONE and res.success, (res.final_error, res.changes)


def test_state_changes_cross_the_wire_typed():
    """A change published as a StateEvent reads back as the same typed change; a heartbeat
    reads back as none."""
    change = StateChange(
        12.5, "e2", "e1", Trigger.GUARDS, boundary=1, fired=("laser.front",),
        evidence={"guards": {"laser.front": {"fired": True}, "compass": {"fired": False}}},
    )  # fmt: skip
    msg = decode(encode(state_event(change)))
    msg.header.stamp = 12.5
    back = state_change(msg)
    assert back == change and back.fired == ("laser.front",)
    assert "e1 -> e2  (boundary 1: laser.front" in describe(back)
    assert state_change(StateEvent(state="e2", evidence={"elapsed": 1.0})) is None


def test_load_fsm_through_the_running_inline_graph(tmp_path: Path):
    from ima.inline import InlineRunner

    first = _fsm(tmp_path)
    other = _fsm(tmp_path, FSM.replace("v: 0.25", "v: 0.15"), "other.yaml")
    graph = trial_graph(TrialSpec(first, "fgh3", "route1", time_limit=30.0))
    with InlineRunner(graph) as runner:
        cmds: list[Twist] = []
        runner.subscribe("sequencer/cmd", lambda m: cmds.append(m))  # type: ignore[arg-type,return-value]
        runner.run(max_time=3.0)
        assert cmds[-1].v == pytest.approx(0.25)
        reply = runner.request("sequencer/load_fsm", Status(data={"path": str(other)}))
        assert reply.level == "info"
        runner.run(max_time=6.0)
    assert cmds[-1].v == pytest.approx(0.15)
    assert runner.agents["sequencer"].fsm_path == str(other)


def test_a_straight_with_a_learned_heading_steers_to_it_in_the_open(tmp_path: Path):
    """No walls (a lawn): the robot 10 degrees clockwise of the learned compass heading turns
    left at k_heading * 10 degrees; without the learned heading it holds its entry heading."""
    held = FSM.replace(
        "  signature: {laser.front: 7.9, compass: 90.0}\n",
        "  signature: {laser.front: 7.9, compass: 90.0}\n  heading: {compass: 90.0, spread: 1.0}\n",
    )
    omegas = {}
    for name, text in (("held", held), ("plain", FSM)):
        agent, port = _sequencer(_fsm(tmp_path, text, f"{name}.yaml"))
        _feed(port, "dmu", Dmu(values=np.zeros(15)), 0.0)
        _feed(port, "compass", Compass(heading_deg=100.0), 0.0)
        scan = LaserScan(
            angle_min=-math.pi / 2,
            angle_increment=math.pi / 180,
            range_max=8.0,
            ranges=np.full(181, 8.0),
        )
        _feed(port, "laser", scan, 0.0)
        _feed(port, "odom", Odometry(), 0.0)
        values = np.array([8.0, 100.0])
        _feed(port, "features", Features(names=["laser.front", "compass"], values=values), 0)
        agent.tick()
        omegas[name] = port.on("cmd")[-1].omega
    assert omegas["held"] == pytest.approx(1.5 * math.radians(10.0))
    assert omegas["plain"] == pytest.approx(0.0, abs=1e-9)
