"""A command source that asks for one fixed twist: the simplest layer above the drive.

It stands in for a teleoperator holding a key or a sequencer in one state, in tests, demos and
benchmarks: it publishes ``(v, omega)`` at its rate between ``start`` and ``stop`` seconds of
graph time (``stop`` 0: for ever), and a fixed ``goal`` once a second if one is given.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ima.agent import Agent, AgentKind
from ima.config import ParamError
from ima.config.types import Hz, Seconds
from ima.messages import Message, Pose2D, Twist


class CruiseAgent(Agent):
    """Publishes a constant ``cmd`` (and optionally a ``goal``) for a while."""

    kind = AgentKind.BEHAVIOR
    outputs: ClassVar[dict[str, type[Message]]] = {"cmd": Twist, "goal": Pose2D}

    @dataclass
    class Params:
        v: float = 0.3
        omega: float = 0.0
        rate: Hz = 10.0
        start: Seconds = 0.0
        stop: Seconds = 0.0
        goal: tuple[float, float] | None = None
        goal_frame: str = "world"

        def __post_init__(self) -> None:
            if self.stop and self.stop <= self.start:
                raise ParamError(f"stop {self.stop} must come after start {self.start}", "stop")

    def setup(self) -> None:
        self._goal_sent: float | None = None

    def tick(self) -> None:
        now = self.now()
        p = self.params
        if now < p.start or (p.stop and now >= p.stop):
            return
        if p.goal is not None and (self._goal_sent is None or now - self._goal_sent >= 1.0):
            goal = Pose2D(x=p.goal[0], y=p.goal[1])
            goal.header.frame_id = p.goal_frame
            self.publish("goal", goal)
            self._goal_sent = now
        self.publish("cmd", Twist(v=p.v, omega=p.omega))
