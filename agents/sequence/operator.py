"""The scripted operator agent: a modelled person teleoperating Scooter along a route.

It wraps :class:`sims.operators.ScriptedOperator` (reaction delay, key-press commands, over- and
under-steer, corrections, a speed of its own per trial). The operator watches the robot: its
input is the ground-truth ``pose``, as a person sees the robot, not what the robot senses. Its
``cmd`` goes to the drive's ``teleop`` layer, so the reflexes still protect the base.

When the operator has pressed stop at the target it keeps sending the stop for ``linger``
seconds (so the recording ends on the stopped robot, the route's last event) and then ends the
graph. A scripted operator never gives up on its own, so ``time_limit`` ends a trial that has not
reached the target; the harness reads :attr:`outcome` to tell the two apart.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np

from ima.agent import Agent, AgentKind, Input
from ima.errors import ImaError
from ima.messages import Message, Pose2D, Twist
from ima.robot import load_robot
from sims.operators import ScriptedOperator
from sims.world import Route
from sims.world_file import load_world

Outcome = Literal["driving", "stopped", "timed out"]


def route_time_limit(length: float, cruise_speed: float, factor: float = 3.0) -> float:
    """How long a trial may take before it counts as lost: ``factor`` x length / speed."""
    return factor * length / max(cruise_speed, 1e-3) + 10.0


def robot_operator(route: Route, style: str, seed: int, robot: str) -> ScriptedOperator:
    """The scripted operator of one trial, its keys scaled to the robot's own speed limits
    (a TurtleBot's 0.22 m/s, not Scooter's 0.5), as teleop_twist_keyboard is set up per robot.

    Args:
        route: the route the operator drives.
        style: the operator style's name.
        seed: the trial's seed (the operator's habits are drawn from it).
        robot: a built-in robot's name or a robot description file.

    Returns:
        The operator, not yet driving.
    """
    base = load_robot(robot).base
    return ScriptedOperator(
        route.waypoints, route.target, style, seed, max_v=base.max_v, max_omega=base.max_omega
    )


def teach_time_limit(route: Route, operator: ScriptedOperator) -> float:
    """The time limit of a scripted trial: 3x the route's length at this trial's own cruise
    speed (so from the robot the operator drives), plus 10 s."""
    return route_time_limit(route.length, float(operator.habits["cruise_speed"]))  # type: ignore[arg-type]


class ScriptedOperatorAgent(Agent):
    """Drives the route of ``world`` named ``route`` in the given ``style``, seeded."""

    kind = AgentKind.SEQUENCE
    inputs: ClassVar[dict[str, Input]] = {"pose": Input(Pose2D, required=True)}
    outputs: ClassVar[dict[str, type[Message]]] = {"cmd": Twist}

    @dataclass
    class Params:
        world: str = "fgh3"
        route: str = "route1"
        style: str = "careful"
        seed: int = 0
        rate: float = 10.0
        robot: str = "scooter"  # whose speed limits the operator drives within
        linger: float = 1.0  # s of stop sent after the operator stopped, before the graph ends
        time_limit: float = 0.0  # s; 0: 3x the route's length at the trial's cruise speed

    def setup(self) -> None:
        p = self.params
        world = load_world(p.world)
        route = world.routes.get(p.route)
        if route is None:
            raise ImaError(
                f"world '{world.name}' has no route '{p.route}'",
                file=world.file,
                key=f"{self.name}.route",
                hint=f"routes: {', '.join(world.routes)}",
            )
        self.route = route
        self.operator = robot_operator(route, p.style, p.seed, p.robot)
        self.time_limit = p.time_limit or teach_time_limit(route, self.operator)
        self.outcome: Outcome = "driving"
        self._start: float | None = None
        self._stopped_at: float | None = None

    def tick(self) -> None:
        t = self.now()
        if self._start is None:
            self._start = t
        pose = self.latest.get("pose")
        if self.outcome != "driving" or pose is None:
            self.publish("cmd", Twist(v=0.0, omega=0.0))
            if self._stopped_at is not None and t - self._stopped_at >= self.params.linger:
                self.stop_graph(self._reason())
            return
        assert isinstance(pose, Pose2D)
        v, omega = self.operator.command(t, np.array([pose.x, pose.y, pose.theta]))
        self.publish("cmd", Twist(v=v, omega=omega))
        if self.operator.done:
            self.outcome = "stopped"
            self._stopped_at = t
        elif t - self._start > self.time_limit:
            self.outcome = "timed out"
            self._stopped_at = t
            self.log.warning("no target after %.0f s: the trial is timed out", t - self._start)

    def _reason(self) -> str:
        if self.outcome == "stopped":
            return "the operator stopped at the target"
        return f"the operator did not reach the target within {self.time_limit:.0f} s"

    def distance_to_target(self) -> float:
        """Ground truth, from the last pose the operator saw."""
        pose = self.latest.get("pose")
        if not isinstance(pose, Pose2D):
            return math.inf
        tx, ty = self.route.target
        return math.hypot(pose.x - tx, pose.y - ty)
