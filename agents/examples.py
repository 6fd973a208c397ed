"""Small agents that show the framework at work, with nothing robot-specific in them.

``talker``/``listener`` make the smallest wall-clock graph; ``walker`` (a point on a line that
owns a simulated clock) and ``follower`` (a proportional controller closing the loop on it) make
a seeded simulated graph; ``tape`` writes down every message it gets, for comparing runs.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np

from ima.agent import Agent, AgentKind, Input
from ima.config.types import Count, Hz, NonNegative, Seed
from ima.messages import Clock, Message, Pose2D, Status, Twist, encode


class Talker(Agent):
    """Says ``text`` at its rate; after ``count`` messages (if > 0) it ends the graph."""

    kind = AgentKind.RESOURCE
    outputs: ClassVar[dict[str, type[Message]]] = {"words": Status}

    @dataclass
    class Params:
        text: str = "hello"
        rate: Hz = 10.0
        count: Count = 0

    def setup(self) -> None:
        self.said = 0

    def tick(self) -> None:
        self.said += 1
        self.publish("words", Status(text=f"{self.params.text} {self.said}"))
        if self.params.count and self.said >= self.params.count:
            self.stop_graph(f"said {self.said} times")


class Listener(Agent):
    """Logs what it hears; the newest message is in ``self.latest``."""

    kind = AgentKind.SEQUENCE
    inputs: ClassVar[dict[str, Input]] = {"words": Input(Status, policy="queue")}

    @dataclass
    class Params:
        quiet: bool = False

    def setup(self) -> None:
        self.heard: list[str] = []

    def on_words(self, msg: Status) -> None:
        self.heard.append(msg.text)
        if not self.params.quiet:
            h = msg.header
            self.log.info("heard '%s' from %s at %.3f", msg.text, h.source, h.stamp)


class Walker(Agent):
    """A point on a line driven by ``cmd`` with seeded noise; it owns the simulated clock."""

    kind = AgentKind.ENVIRONMENT
    inputs: ClassVar[dict[str, Input]] = {"cmd": Input(Twist)}
    outputs: ClassVar[dict[str, type[Message]]] = {"clock": Clock, "pose": Pose2D}
    services: ClassVar[dict[str, str]] = {"where": "handle_where"}

    @dataclass
    class Params:
        rate: Hz = 20.0
        seed: Seed = 0
        noise: NonNegative = 0.05
        steps: Count = 0  # end the graph after this many steps (0: run on)

    def setup(self) -> None:
        self.rng = np.random.default_rng(self.params.seed)
        self.step = 0
        self.x = 0.0
        self.v = 0.0

    def on_cmd(self, msg: Twist) -> None:
        self.v = msg.v

    def tick(self) -> None:
        dt = 1.0 / self.params.rate
        self.step += 1
        self.x += self.v * dt + float(self.rng.normal(0.0, self.params.noise))
        self.publish("clock", Clock(time=self.step * dt))
        self.publish("pose", Pose2D(x=self.x, theta=self.v))
        if self.params.steps and self.step >= self.params.steps:
            self.stop_graph(f"walked {self.step} steps")

    def handle_where(self, msg: Message) -> Pose2D:
        return Pose2D(x=self.x)


class Follower(Agent):
    """Drives the walker toward ``target`` with a proportional law, at its own rate."""

    kind = AgentKind.BEHAVIOR
    inputs: ClassVar[dict[str, Input]] = {"pose": Input(Pose2D, required=True)}
    outputs: ClassVar[dict[str, type[Message]]] = {"cmd": Twist}

    @dataclass
    class Params:
        target: float = 1.0
        gain: float = 2.0
        rate: Hz = 10.0

    def tick(self) -> None:
        pose = self.last("pose", Pose2D)
        if pose is not None:
            self.publish("cmd", Twist(v=self.params.gain * (self.params.target - pose.x)))


class Tape(Agent):
    """Writes down every message it receives, in order; to ``path`` as JSON lines if given."""

    kind = AgentKind.SEQUENCE
    inputs: ClassVar[dict[str, Input]] = {
        f"in{i}": Input(Message, policy="queue") for i in range(8)
    }

    @dataclass
    class Params:
        path: str = ""

    def setup(self) -> None:
        self.records: list[dict[str, object]] = []

    def on_input(self, name: str, msg: Message) -> None:
        self.records.append(record(name, msg))

    def teardown(self) -> None:
        if self.params.path:
            lines = "".join(json.dumps(r, sort_keys=True) + "\n" for r in self.records)
            Path(self.params.path).write_text(lines)


def record(name: str, msg: Message) -> dict[str, object]:
    """One message as comparable plain values: header, type and a digest of its wire bytes."""
    digest = hashlib.sha1()
    for frame in encode(msg):
        digest.update(frame)
    h = msg.header
    return {
        "input": name,
        "type": msg.type_name,
        "source": h.source,
        "seq": h.seq,
        "stamp": h.stamp,
        "digest": digest.hexdigest(),
    }
