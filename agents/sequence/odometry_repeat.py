"""Odometry teach-and-repeat: pure pursuit of the mean demonstrated path, on odometry alone.

The second baseline, what a user would otherwise build: the mean taught path, in odometry
coordinates relative to where the teach trials set off, is laid down at the robot's odometry
pose when it starts, and followed by pure pursuit. It needs no features and no learning, and it
is exactly as good as the start and the odometry: a start elsewhere on the route shifts the whole
path, wheel slip stretches it. Commands go through the drive arbiter and its reflexes. At the end
of the path it stops the base and ends the graph ("path followed").
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import ClassVar

import numpy as np

from behaviors.baselines import PursuitParams, pure_pursuit
from ima.agent import Agent, AgentKind, Input
from ima.config import ParamError
from ima.config.types import Hz, PositiveDistance, Speed
from ima.messages import Message, Odometry, Status, Twist
from sequencer.fsm.events import StopCode
from sequencer.learn.demonstration import compose, read_exemplar


class OdometryRepeatAgent(Agent):
    """Follows the exemplar's odometry path from the first odometry reading it gets."""

    kind = AgentKind.SEQUENCE
    inputs: ClassVar[dict[str, Input]] = {"odom": Input(Odometry, required=True)}
    outputs: ClassVar[dict[str, type[Message]]] = {"cmd": Twist, "status": Status}

    @dataclass
    class Params:
        """``exemplar``: the model folder or its ``exemplar.npz``; the pursuit's ``lookahead``
        (m), ``min_v`` (m/s) and ``goal_tolerance`` (m)."""

        exemplar: str = ""
        rate: Hz = 10.0
        lookahead: PositiveDistance = 1.0
        min_v: Speed = 0.15
        goal_tolerance: PositiveDistance = 0.25
        stop_graph: bool = True

        def __post_init__(self) -> None:
            if not self.exemplar:
                raise ParamError("give the model folder or its exemplar.npz", "exemplar")

    def setup(self) -> None:
        ex = read_exemplar(self.params.exemplar)
        self.relative_path = ex.path_odom
        self.speeds = np.abs(ex.motor[:, 0])
        p = self.params
        self.pursuit = PursuitParams(
            lookahead=p.lookahead, min_v=p.min_v, goal_tolerance=p.goal_tolerance
        )
        self.path: np.ndarray | None = None
        self.progress = 0
        self.done = False

    def tick(self) -> None:
        odom = self.latest.get("odom")
        if self.done or not isinstance(odom, Odometry):
            return  # nothing published: the deadman holds the base until odometry arrives
        pose = (odom.x, odom.y, odom.theta)
        if self.path is None:
            self.path = compose(pose, self.relative_path)
        v, omega, self.progress, done = pure_pursuit(
            pose, self.path, self.speeds, self.progress, self.pursuit
        )
        self.publish("cmd", Twist(v=v, omega=omega))
        if done:
            self.done = True
            data = {"done": True, "progress": self.progress, **asdict(self.pursuit)}
            self.publish("status", Status(text="path followed", data=data))
            if self.params.stop_graph:
                self.stop_graph("path followed", code=StopCode.POLICY_DONE)
