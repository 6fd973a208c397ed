"""Open-loop replay of the exemplar's motor commands: a baseline the learned chain must beat.

It plays the mean demonstration's (v, omega) at the sample period from wherever the robot was put
down, blind to everything but the clock. It works only if the start and the world are exactly
as they were taught (the thesis says so); that is the point of measuring it. The commands still
go through the drive arbiter and its reflexes. When the profile is over it stops the base and
ends the graph ("replay finished").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from behaviors.baselines import replay_command
from ima.agent import Agent, AgentKind
from ima.config import ParamError
from ima.config.types import Hz
from ima.messages import Message, Status, Twist
from sequencer.fsm.events import StopCode
from sequencer.learn.demonstration import read_exemplar


class ReplayAgent(Agent):
    """Publishes the exemplar's command standing at each moment since its first tick."""

    kind = AgentKind.SEQUENCE
    outputs: ClassVar[dict[str, type[Message]]] = {"cmd": Twist, "status": Status}

    @dataclass
    class Params:
        """``exemplar``: the model folder or its ``exemplar.npz``; ``stop_graph`` ends the run
        when the profile is over (an evaluation trial), else the agent just falls silent."""

        exemplar: str = ""
        rate: Hz = 10.0
        stop_graph: bool = True

        def __post_init__(self) -> None:
            if not self.exemplar:
                raise ParamError("give the model folder or its exemplar.npz", "exemplar")

    def setup(self) -> None:
        ex = read_exemplar(self.params.exemplar)
        self.motor = ex.motor
        self.tau = ex.tau
        self.t0: float | None = None
        self.done = False

    def tick(self) -> None:
        if self.done:
            return
        now = self.now()
        if self.t0 is None:
            self.t0 = now
        cmd = replay_command(self.motor, self.tau, now - self.t0)
        if cmd is None:
            self.done = True
            self.publish("cmd", Twist(v=0.0, omega=0.0))
            self.publish("status", Status(text="replay finished", data={"done": True}))
            if self.params.stop_graph:
                self.stop_graph("replay finished", code=StopCode.POLICY_DONE)
            return
        self.publish("cmd", Twist(v=cmd[0], omega=cmd[1]))
