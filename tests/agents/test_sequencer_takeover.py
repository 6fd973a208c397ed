"""The sequencer agent with the world around it: a person taking the base, a restarted features
agent, a turn the drive refuses, and the filter sequencer's belief in the heartbeat."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from agents.sequence.fsm_agent import FRESH_AFTER_RESTART, SequencerAgent
from ima.messages import Features, Header, Odometry, StateEvent, Status, Twist
from ima.testing import TestPort
from sequencer.fsm.events import Trigger, state_change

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
  duration: {mean: 8.0, max: 10.0}
  distance: {mean: 2.0, max: 2.5, std: 0.1}
  signature: {laser.front: 7.0}
  profile:
    at: [0.0, 0.5, 1.0]
    features: {laser.front: [8.0, 6.0, 4.0]}
- name: e2
  behavior: {name: turn, params: {v: 0.0, omega: 0.4}}
  duration: {mean: 4.0, max: 5.0}
  distance: {mean: 0.05, max: 0.1}
  signature: {laser.front: 3.0}
  rotation: {mean: 1.5, std: 0.05}
  profile:
    at: [0.0, 0.5, 1.0]
    features: {laser.front: [4.0, 3.0, 2.0]}
transitions:
- {source: e1, dest: e2, boundary: 1, vote: 0.5, guards: []}
end: {state: e2, guards: [], distance: {mean: 0.05, tolerance: 0.1}}
"""


class Run:
    """The agent on a test port, fed a features sample (with odometry) per tau."""

    def __init__(self, tmp_path: Path, **params: Any) -> None:
        path = tmp_path / "fsm.yaml"
        path.write_text(FSM)
        self.port = TestPort()
        self.agent = SequencerAgent(
            "sequencer", SequencerAgent.Params(fsm=str(path), **params), self.port
        )
        self.agent.setup()
        self.seq = 0
        self.features_seq = 0
        self.t = 0.0

    def sample(self, front: float, x: float, yaw: float = 0.0, ticks: int = 3) -> None:
        self.t += 1 / 3
        self.seq += 1
        self.features_seq += 1
        self.port.deliver("odom", Odometry(Header(self.t, self.seq, "sim"), x, 0.0, yaw), t=self.t)
        names = ["laser.front"]
        head = Header(self.t, self.features_seq, "features")
        self.port.deliver("features", Features(head, names, np.array([front])))
        for _ in range(ticks):
            self.agent.tick()

    def drive_status(self, **data: Any) -> None:
        self.seq += 1
        self.port.deliver("drive", Status(Header(self.t, self.seq, "drive"), "info", "", data))

    def changes(self) -> list[Any]:
        out = []
        for name, msg in self.port.sent:
            if name == "state" and isinstance(msg, StateEvent):
                c = state_change(msg)
                if c is not None and c.trigger is not Trigger.HEARTBEAT:
                    out.append(c)
        return out

    def heartbeats(self) -> list[dict[str, Any]]:
        return [
            dict(m.evidence)
            for n, m in self.port.sent
            if n == "state" and isinstance(m, StateEvent) and not m.trigger
        ]

    def commands(self) -> list[Twist]:
        return [m for n, m in self.port.sent if n == "cmd" and isinstance(m, Twist)]


def test_the_filter_sequencer_publishes_its_belief_in_every_heartbeat(tmp_path: Path) -> None:
    run = Run(tmp_path, sequencer="filter")
    run.sample(8.0, 0.0)
    run.sample(7.9, 0.05)
    beat = run.heartbeats()[-1]
    assert set(beat["belief"]["p"]) == {"e1", "e2", "done"}
    assert abs(sum(beat["belief"]["p"].values()) - 1.0) < 1e-3
    assert beat["belief"]["unit"] == "m"


def test_while_a_person_holds_the_base_nothing_is_decided_and_then_the_robot_is_found_again(
    tmp_path: Path,
) -> None:
    run = Run(tmp_path, sequencer="filter")
    run.sample(8.0, 0.0)
    assert [c.trigger for c in run.changes()] == [Trigger.START]
    run.drive_status(winner="teleop")
    for k in range(12):  # driven by hand 2.4 m, past where e1 would have ended
        run.sample(8.0 - 0.3 * k, 0.2 * (k + 1))
    assert [c.trigger for c in run.changes()] == [Trigger.START]  # no decision meanwhile
    sent = len(run.commands())
    run.drive_status(winner="auto")
    run.sample(3.9, 2.45)  # given back where the wall ahead says: the end of e1
    starts = [c for c in run.changes() if c.trigger is Trigger.START]
    assert len(starts) == 2 and starts[-1].evidence["start"] == "auto"
    assert len(run.commands()) > sent


def test_after_the_features_agent_restarts_its_first_samples_are_passed_over(
    tmp_path: Path,
) -> None:
    run = Run(tmp_path, sequencer="filter")
    for k in range(4):
        run.sample(8.0 - 0.1 * k, 0.08 * k)
    before = run.agent.runtime.time
    run.features_seq = 0  # the features agent came back: its numbers start again
    for _ in range(FRESH_AFTER_RESTART):
        run.sample(0.5, 0.4)  # what a half-filled window says: nonsense
        assert run.agent.runtime.time == before  # not fed
    run.sample(7.5, 0.45)
    assert run.agent.runtime.time > before


def test_a_turn_the_drive_refuses_is_backed_off_from_and_counted(tmp_path: Path) -> None:
    run = Run(tmp_path, start="e2")
    run.sample(4.0, 0.0)
    assert run.agent.runtime.state == "e2"
    run.drive_status(winner="auto", turn_blocked=True)
    for _ in range(5):  # 1.7 s of refusal, the clock moving with the samples
        run.sample(4.0, 0.0)
    back = [c for c in run.commands() if c.v < 0]
    assert back and all(c.omega == 0.0 for c in back)
    assert run.heartbeats()[-1]["vetoes"] == 1
