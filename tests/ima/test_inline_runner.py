"""The inline runner: step order, known-answer closed loop, conflation, taps, services, stops."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import pytest

from ima.agent import Agent, Input
from ima.clock import TickSchedule
from ima.errors import ImaError
from ima.graph import Graph
from ima.inline import InlineRunner
from ima.messages import Clock, Message, Pose2D, Twist
from ima.stop import StopKind


class Burst(Agent):
    """Owns the clock; publishes three numbered poses per step."""

    outputs: ClassVar[dict[str, type[Message]]] = {"clock": Clock, "pose": Pose2D}

    @dataclass
    class Params:
        rate: float = 10.0

    def setup(self) -> None:
        self.k = 0

    def tick(self) -> None:
        self.k += 1
        self.publish("clock", Clock(time=self.k / self.params.rate))
        for i in range(3):
            self.publish("pose", Pose2D(x=10 * self.k + i))


class Sink(Agent):
    inputs: ClassVar[dict[str, Input]] = {
        "newest": Input(Pose2D),
        "every": Input(Pose2D, policy="queue"),
    }

    def setup(self) -> None:
        self.newest: list[float] = []
        self.every: list[float] = []

    def on_newest(self, msg: Pose2D) -> None:
        self.newest.append(msg.x)

    def on_every(self, msg: Pose2D) -> None:
        self.every.append(msg.x)


def walker_graph(seed: int = 0, noise: float = 0.0, steps: int = 6) -> Graph:
    return Graph.from_dict(
        {
            "clock": "sim",
            "clock_owner": "walker",
            "lockstep": True,
            "agents": {
                "follower": {
                    "kind": "agents.examples:Follower",
                    "params": {"target": 1.0, "gain": 2.0, "rate": 10},
                    "inputs": {"pose": "walker/pose"},
                },
                "walker": {
                    "kind": "agents.examples:Walker",
                    "rate": 20,
                    "params": {"seed": seed, "noise": noise, "steps": steps},
                    "inputs": {"cmd": "follower/cmd"},
                },
                "tape": {
                    "kind": "agents.examples:Tape",
                    "inputs": {"in0": "walker/pose", "in1": "follower/cmd"},
                },
            },
        }
    )


def test_the_closed_loop_follows_the_step_semantics_exactly() -> None:
    with InlineRunner(walker_graph()) as r:
        assert r.graph.order == ["walker", "follower", "tape"]
        poses: list[tuple[float, float]] = []
        r.subscribe("walker/pose", lambda m: poses.append((m.header.stamp, m.x)))
        stop = r.run()
        assert stop.kind is StopKind.REQUESTED and stop.agent == "walker"
        assert str(stop) == "walked 6 steps"
    # dt = 0.05; the follower ticks at 0.05, 0.15, 0.25 and the walker uses each command one
    # step later: v = 0, 2, 2, 1.6, 1.6, 1.28 (v_k = 2 (1 - x) at the last follower tick)
    xs = [0.0, 0.1, 0.2, 0.28, 0.36, 0.424]
    assert [s for s, _ in poses] == pytest.approx([0.05, 0.1, 0.15, 0.2, 0.25, 0.3])
    assert [x for _, x in poses] == pytest.approx(xs)
    tape = r.agents["tape"].records  # type: ignore[attr-defined]
    cmds = [t for t in tape if t["input"] == "in1"]
    assert [c["stamp"] for c in cmds] == pytest.approx([0.05, 0.15, 0.25])
    # the follower's command reaches the tape within the step it was published in
    assert [t["input"] for t in tape[:3]] == ["in0", "in1", "in0"]


def test_a_seeded_run_repeats_and_another_seed_does_not() -> None:
    def tape(seed: int) -> list[dict[str, object]]:
        with InlineRunner(walker_graph(seed=seed, noise=0.1, steps=40)) as r:
            r.run()
            return r.agents["tape"].records  # type: ignore[attr-defined]

    assert tape(1) == tape(1)
    assert tape(1) != tape(2)


def test_latest_gets_the_newest_of_each_step_and_counts_the_rest_queue_gets_all() -> None:
    g = Graph.from_dict(
        {
            "clock": "sim",
            "clock_owner": "burst",
            "agents": {
                "burst": {"kind": "test_inline_runner:Burst"},
                "sink": {
                    "kind": "test_inline_runner:Sink",
                    "inputs": {"newest": "burst/pose", "every": "burst/pose"},
                },
            },
        }
    )
    with InlineRunner(g) as r:
        assert r.run(max_time=0.3).kind is StopKind.TIMEOUT
        sink = r.agents["sink"]
    assert sink.newest == [12, 22, 32]  # type: ignore[attr-defined]
    assert sink.every == [10, 11, 12, 20, 21, 22, 30, 31, 32]  # type: ignore[attr-defined]
    assert sink.gaps == {"newest": 4, "every": 0}


def test_wall_clock_delivers_first_in_first_out() -> None:
    g = Graph.from_dict(
        {
            "agents": {
                "talker": {"kind": "agents.examples:Talker", "rate": 200, "params": {"count": 4}},
                "listener": {
                    "kind": "agents.examples:Listener",
                    "params": {"quiet": True},
                    "inputs": {"words": "talker/words"},
                },
            }
        }
    )
    with InlineRunner(g) as r:
        stop = r.run(max_time=5.0)
        assert (stop.kind, stop.agent, str(stop)) == (StopKind.REQUESTED, "talker", "said 4 times")
        assert r.agents["listener"].heard == [f"hello {i}" for i in range(1, 5)]  # type: ignore[attr-defined]


def test_services_taps_and_until() -> None:
    with InlineRunner(walker_graph(steps=0)) as r:
        r.run(until=lambda: r.agents["walker"].step >= 3)  # type: ignore[attr-defined]
        answer = r.agents["follower"].request("walker/where", Pose2D())
        assert isinstance(answer, Pose2D) and answer.x == pytest.approx(0.2)
        with pytest.raises(ImaError, match="no service"):
            r.request("walker/nothing", Pose2D())
        with pytest.raises(ImaError, match="no output"):
            r.subscribe("walker/speed", print)


def test_publish_refuses_undeclared_outputs_and_wrong_types() -> None:
    with InlineRunner(walker_graph()) as r:
        walker = r.agents["walker"]
        with pytest.raises(ImaError, match="undeclared output 'speed'"):
            walker.publish("speed", Twist())
        with pytest.raises(ImaError, match="publishes Twist on 'pose'"):
            walker.publish("pose", Twist())


def test_a_republished_message_is_copied_not_rewritten() -> None:
    with InlineRunner(walker_graph()) as r:
        seen: list[Message] = []
        r.subscribe("walker/pose", seen.append)
        msg = Pose2D(x=1.0)
        r.agents["walker"].publish("pose", msg)
        r.agents["walker"].publish("pose", msg)
        assert [m.header.seq for m in seen] == [0, 1]
        assert seen[0] is msg and seen[1] is not msg


def test_tick_schedule_skips_missed_ticks_instead_of_bunching() -> None:
    s = TickSchedule(10.0)
    assert [s.due(t) for t in (0.0, 0.05, 0.1, 0.35, 0.36, 0.4)] == [
        True, False, True, True, False, True,
    ]  # fmt: skip
