"""The judge of a simulated trial: it ends the run when time is up or the robot has stalled.

An evaluation trial has to end even when the route never does: the robot blocked by a wall, or a
policy that gave up. The judge watches the simulator's ground-truth pose and ends the graph (with
a :class:`Verdict` code) at the time limit of simulated time, or once the robot has stood within
``stall_distance`` for ``stall_time``. Being an agent of the trial's graph, it judges the same
way whether the graph runs inline or as processes.
"""

from __future__ import annotations

import enum
import math
from collections import deque
from dataclasses import dataclass
from typing import ClassVar

from ima.agent import Agent, AgentKind, Input
from ima.config.types import Distance, Hz, PositiveSeconds
from ima.messages import Message, Pose2D


class Verdict(enum.StrEnum):
    """The codes the judge ends a trial with."""

    TIMED_OUT = "timed_out"
    STALLED = "stalled"


class JudgeAgent(Agent):
    """Ends a simulated trial at ``time_limit`` s, or after ``stall_time`` s standing still."""

    kind = AgentKind.SEQUENCE
    inputs: ClassVar[dict[str, Input]] = {"pose": Input(Pose2D, required=True)}
    outputs: ClassVar[dict[str, type[Message]]] = {}

    @dataclass
    class Params:
        time_limit: PositiveSeconds = 600.0
        stall_time: PositiveSeconds = 20.0
        stall_distance: Distance = 0.05
        rate: Hz = 2.0

    def setup(self) -> None:
        self._recent: deque[tuple[float, float, float]] = deque()
        self._ended = False
        self._start: float | None = None  # the first tick: a wall clock does not start at 0

    def on_pose(self, msg: Pose2D) -> None:
        self._recent.append((msg.header.stamp, msg.x, msg.y))
        horizon = msg.header.stamp - self.params.stall_time
        while len(self._recent) > 2 and self._recent[1][0] <= horizon:
            self._recent.popleft()

    def tick(self) -> None:
        if self._ended:
            return
        now = self.now()
        if self._start is None:
            self._start = now
        p = self.params
        if now - self._start >= p.time_limit:
            self._end(f"no end after {p.time_limit:.0f} s", Verdict.TIMED_OUT)
        elif self._stalled():
            _, x, y = self._recent[-1]
            self._end(f"stalled: stood {p.stall_time:g} s at ({x:.1f}, {y:.1f})", Verdict.STALLED)

    def _stalled(self) -> bool:
        if len(self._recent) < 2:
            return False
        first, last = self._recent[0], self._recent[-1]
        if last[0] - first[0] < self.params.stall_time - 1e-6:
            return False
        xs = [r[1] for r in self._recent]
        ys = [r[2] for r in self._recent]
        spread = max(max(xs) - min(xs), max(ys) - min(ys))
        return math.isfinite(spread) and spread < self.params.stall_distance

    def _end(self, reason: str, verdict: Verdict) -> None:
        self._ended = True
        self.stop_graph(reason, code=verdict)
