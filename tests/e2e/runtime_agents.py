"""Agents for the runtime's process-graph tests (importable by the workers)."""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

from ima.agent import Agent, Input
from ima.messages import Clock, Message, Pose2D, Status, Twist


class Finisher(Agent):
    """Stops the graph with a code after ``after`` ticks."""

    @dataclass
    class Params:
        after: int = 3
        reason: str = "route finished"
        code: str = "route_done"
        rate: float = 50.0

    def setup(self) -> None:
        self.ticks = 0

    def tick(self) -> None:
        self.ticks += 1
        if self.ticks == self.params.after:
            self.stop_graph(self.params.reason, code=self.params.code)


class Ticker(Agent):
    """Owns a simulated clock: one step of ``1 / rate`` per tick; ``steps`` then stop (0: on).
    Writes one line per step (step, sim time, wall time) to ``trace`` if given."""

    outputs: ClassVar[dict[str, type[Message]]] = {"clock": Clock, "pose": Pose2D}

    @dataclass
    class Params:
        rate: float = 50.0
        steps: int = 0
        trace: str = ""

    def setup(self) -> None:
        self.step = 0
        self.file = open(self.params.trace, "a") if self.params.trace else None  # noqa: SIM115

    def tick(self) -> None:
        self.step += 1
        t = self.step / self.params.rate
        self.publish("clock", Clock(time=t))
        self.publish("pose", Pose2D(x=float(self.step)))
        if self.file is not None:
            self.file.write(f"{self.step},{t},{time.monotonic()}\n")
            self.file.flush()
        if self.params.steps and self.step >= self.params.steps:
            self.stop_graph(f"ticked {self.step} steps", code="ticked")

    def teardown(self) -> None:
        if self.file is not None:
            self.file.close()


class Relay(Agent):
    """Passes poses on as twists; records its pid and every start in ``starts``."""

    inputs: ClassVar[dict[str, Input]] = {"pose": Input(Pose2D, policy="queue")}
    outputs: ClassVar[dict[str, type[Message]]] = {"cmd": Twist}

    @dataclass
    class Params:
        starts: str = ""
        stopper: bool = False
        after: int = 0

    def setup(self) -> None:
        if self.params.starts:
            with open(self.params.starts, "a") as f:
                f.write(f"{os.getpid()}\n")
        self.count = 0

    def on_pose(self, msg: Pose2D) -> None:
        self.count += 1
        self.publish("cmd", Twist(v=msg.x))
        if self.params.stopper and self.count == self.params.after:
            self.stop_graph(f"relayed {self.count}", code="relayed")


class Counter(Agent):
    """Counts the twists it hears (``v``: the step they answer); writes the count, the last
    value and the widest jump between two values to ``out``, every ``every`` messages."""

    inputs: ClassVar[dict[str, Input]] = {"cmd": Input(Twist, policy="queue")}

    @dataclass
    class Params:
        out: str = ""
        every: int = 20

    def setup(self) -> None:
        self.count = 0
        self.last = 0.0
        self.widest = 0.0

    def on_cmd(self, msg: Twist) -> None:
        if self.count:
            self.widest = max(self.widest, msg.v - self.last)
        self.count += 1
        self.last = msg.v
        if self.count % self.params.every == 0:
            self._write()

    def _write(self) -> None:
        if self.params.out:
            report = {"count": self.count, "last": self.last, "widest": self.widest}
            tmp = Path(self.params.out + ".tmp")
            tmp.write_text(json.dumps(report))
            tmp.replace(self.params.out)

    def teardown(self) -> None:
        self._write()


class Marker(Agent):
    """A tape-like agent: it writes ``NAME.up`` when it first hears ``words`` (or, talking, at
    its first tick), and in its teardown waits ``linger`` seconds, then writes ``NAME``, as a
    recorder closing its file would. With ``talk`` it publishes ``words`` at its rate."""

    inputs: ClassVar[dict[str, Input]] = {"words": Input(Status, policy="queue")}
    outputs: ClassVar[dict[str, type[Message]]] = {"words": Status}

    @dataclass
    class Params:
        folder: str = ""
        linger: float = 0.0
        talk: bool = False
        rate: float = 5.0

    def setup(self) -> None:
        self.up = False

    def _mark_up(self) -> None:
        if not self.up:
            self.up = True
            Path(self.params.folder, f"{self.name}.up").write_text("up\n")

    def tick(self) -> None:
        if self.params.talk:
            self.publish("words", Status(text="hello"))
            self._mark_up()

    def on_words(self, msg: Status) -> None:
        self._mark_up()

    def teardown(self) -> None:
        time.sleep(self.params.linger)
        Path(self.params.folder, self.name).write_text("closed\n")


class Beacon(Agent):
    """Publishes ``Twist(v=k)`` for k = 1, 2, ... at its rate."""

    outputs: ClassVar[dict[str, type[Message]]] = {"cmd": Twist}

    @dataclass
    class Params:
        rate: float = 50.0

    def setup(self) -> None:
        self.k = 0

    def tick(self) -> None:
        self.k += 1
        self.publish("cmd", Twist(v=float(self.k)))


class Tally(Agent):
    """Counts the twists it hears, and among them the forged ones (``v == forged``); writes
    ``{"heard": n, "forged": m, "sources": [...]}`` to ``out`` at teardown and after each
    ``every`` messages."""

    inputs: ClassVar[dict[str, Input]] = {"cmd": Input(Twist, policy="queue")}

    @dataclass
    class Params:
        out: str = ""
        forged: float = 666.0
        every: int = 10

    def setup(self) -> None:
        self.heard = 0
        self.forged = 0
        self.sources: set[str] = set()

    def on_cmd(self, msg: Twist) -> None:
        self.heard += 1
        self.forged += msg.v == self.params.forged
        self.sources.add(msg.header.source)
        if self.heard % self.params.every == 0:
            self._write()

    def _write(self) -> None:
        if self.params.out:
            report = {"heard": self.heard, "forged": self.forged, "sources": sorted(self.sources)}
            tmp = Path(self.params.out + ".tmp")
            tmp.write_text(json.dumps(report))
            tmp.replace(self.params.out)

    def teardown(self) -> None:
        self._write()
