"""Obstacle avoidance under a commanding layer: Arkin's motor schemas as an agent.

The layer above (the sequencer, a goal-seeker, a teleoperator) says where it wants to go with
``desired``; this agent adds the avoid-obstacle schema of :mod:`behaviors.potential_field` and
sends the vector sum on. The attraction is either

* a ``goal`` point (``Pose2D``; ``frame_id`` ``world`` is steered by the ``pose`` input, any
  other frame by ``odom``), with ``desired.v`` as the speed the upper layer allows; or
* the desired heading: the heading the upper layer's ``omega`` has been asking for, integrated
  from where the robot pointed when ``desired`` became fresh. Integrating it (rather than
  reading ``omega`` as an instantaneous bearing) means a straight command keeps pulling along
  the original line after a swerve round a box, instead of along wherever the swerve left the
  robot. The reference never leads the robot by more than ``max_lead`` so a blocked robot does
  not wind it up.

Under a sequencer's behaviours (the repeat graph) ``hold_while_avoiding`` freezes that
reference, and drops the instantaneous bearing, while an obstacle stands in the robot's lane
within reach and the sequencer (its ``state`` heartbeat) says it is going straight (a turn at a
corner, with the wall ahead, is turned as asked): corridor centring sees a box beside the line
as something to centre away from and back onto, and its corrections would pull the robot into it
before the field gets it past.

A non-positive ``desired.v`` (stop, turn on the spot, back up) is the upper layer's explicit
intent and passes through unchanged; the drive's emergency stop still guards it. When
``desired`` goes stale (older than ``timeout`` since its receipt, :mod:`ima.freshness`) the
agent sends one stop and then nothing, so the base stops at once rather than a deadman later
(the two timeouts in a row would be the layer above's silence plus the drive's), and the
drive's deadman holds it: avoidance never keeps a robot moving on its own.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Annotated, Any, ClassVar

import numpy as np
from pydantic import Field

from behaviors.perception import Mounts, Perception
from behaviors.potential_field import FieldParams, FieldState, potential_field
from behaviors.registry import Builtin
from behaviors.sonar_filter import SonarDebounce
from ima.agent import Agent, AgentKind, Input
from ima.config import ParamError, validate
from ima.config.types import Hz, PositiveCount
from ima.errors import ImaError
from ima.freshness import counts_from
from ima.geometry import wrap
from ima.messages import LaserScan, Message, Odometry, Pose2D, RangeArray, StateEvent, Twist
from ima.robot import load_robot
from sequencer.fsm.events import driven_behavior

_FIELD_KEYS = set(FieldParams.__dataclass_fields__) - {"goal_x", "goal_y", "goal_heading"}


class MotorSchemaAgent(Agent):
    """Potential-field avoidance: ``desired`` (and an optional ``goal``) in, ``cmd`` out."""

    kind = AgentKind.BEHAVIOR
    inputs: ClassVar[dict[str, Input]] = {
        "desired": Input(Twist),
        "laser": Input(LaserScan),
        "sonar": Input(RangeArray),
        "goal": Input(Pose2D),
        "pose": Input(Pose2D),
        "odom": Input(Odometry),
        "state": Input(StateEvent, policy="queue", depth=16),  # every change, the last counts
    }
    outputs: ClassVar[dict[str, type[Message]]] = {"cmd": Twist}
    _sonar: np.ndarray | None  # the debounced ranges, once a scan has come

    def on_sonar(self, msg: RangeArray) -> None:
        self._sonar = self._debounce(msg.ranges)

    @dataclass
    class Params:
        """``robot`` names the description the body, its speed limit and the sensor mounts come
        from; ``field`` overrides :class:`~behaviors.potential_field.FieldParams` gains and
        distances (``influence``, ``safety``, ``obstacle_gain``, ``swirl``, ...);
        ``hold_while_avoiding`` holds the desired heading where it was while something stands
        in the robot's lane within reach of the field and the sequencer's ``state`` says its
        behaviour is ``move_forward`` (which centres between the walls it fits, and whose
        corrections would otherwise steer back onto the obstacle); a turn is turned as asked."""

        robot: str = "scooter"

        rate: Hz = 10.0
        # at most 2 s: a longer one would pass a dead sequencer's last wish on as fresh
        timeout: Annotated[float, Field(gt=0, le=2.0)] = 0.5
        max_lead: Annotated[float, Field(gt=0, le=math.pi)] = math.pi / 2
        field: dict[str, float] = field(default_factory=dict)
        sonar_confirm: PositiveCount = 2
        hold_while_avoiding: bool = False

        def __post_init__(self) -> None:
            for key in self.field:
                if key not in _FIELD_KEYS:
                    known = ", ".join(sorted(_FIELD_KEYS))
                    raise ParamError(f"unknown field parameter '{key}' (known: {known})", (
                        f"field.{key}"))  # fmt: skip
            try:
                validate(FieldParams, {"goal_heading": 0.0, **self.field})
            except ImaError as err:
                raise ParamError(err.what, f"field.{err.key}") from None

    def setup(self) -> None:
        self.state: FieldState | None = None
        self.reference: float | None = None  # the integrated desired heading
        self._last_tick: float | None = None
        self._warned = False
        self._debounce = SonarDebounce(self.params.sonar_confirm)
        self._sonar = None
        self._driving = False  # a fresh ``desired`` was passed on at the last tick
        robot = load_robot(self.params.robot)
        self.mounts = Mounts.of(robot)
        body = robot.base.footprint
        self.body = {"half_length": body.half_length, "half_width": body.half_width}
        self.max_v = robot.base.max_v

    def _fresh(self, desired: Twist) -> bool:
        """Whether ``desired`` is at most ``timeout`` old, counted from its receipt on the
        monotonic clock (a NaN, future or far-past stamp is stale, see :mod:`ima.freshness`)."""
        timeout = self.params.timeout
        got = self.heard_at.get("desired", self.monotonic())
        at = counts_from(desired.header.stamp, self.now(), got, timeout)
        return at is not None and self.monotonic() - at <= timeout

    def tick(self) -> None:
        now = self.now()
        dt = 0.0 if self._last_tick is None else now - self._last_tick
        self._last_tick = now
        desired = self.latest.get("desired")
        if not isinstance(desired, Twist) or not self._fresh(desired):
            self.reference = None  # the next command starts a new reference
            if self._driving:  # the layer above fell silent: say stop once, then nothing
                self._driving = False
                self.publish("cmd", Twist(v=0.0, omega=0.0))
            return
        self._driving = True
        if not (math.isfinite(desired.v) and math.isfinite(desired.omega)):
            # let the drive refuse it with its source named: forwarding keeps the evidence
            self.publish("cmd", Twist(v=desired.v, omega=desired.omega))
            return
        if desired.v <= 0.0:
            self.reference = None
            self.publish("cmd", Twist(v=desired.v, omega=desired.omega))
            return
        cmd = self.step(desired, dt)
        if cmd is not None:
            self.publish("cmd", Twist(v=cmd[0], omega=cmd[1]))

    def step(self, desired: Twist, dt: float) -> tuple[float, float] | None:
        """One schema step for a forward ``desired`` command: (v, omega), or None while a goal
        waits for the pose it is given in (nothing is sent, so the deadman holds the base)."""
        goal = self.latest.get("goal")
        frame = "odom"
        if isinstance(goal, Pose2D) and goal.header.frame_id == "world":
            frame = "world"
        where = self._where(frame)
        fp: dict[str, Any] = {**self.body, **self.params.field}
        fp["max_v"] = min(desired.v, fp.get("max_v", self.max_v))
        fp.setdefault("period", 1.0 / self.params.rate)  # the lead's speed is per step
        if isinstance(goal, Pose2D):
            if where is None:
                if not self._warned:
                    self._warned = True
                    need = "pose" if frame == "world" else "odom"
                    self.log.warning("a goal in frame '%s' waits for the '%s' input", frame, need)
                return None
            params = FieldParams(goal_x=goal.x, goal_y=goal.y, **fp)
            odom: tuple[float, float, float] | None = where
        else:
            bearing = desired.omega / fp.get("k_omega", 1.5)  # what omega asks for right now
            avoiding = self._avoiding(where, fp)
            if avoiding:  # the behaviour's corrections now answer the obstacle too: hold on
                bearing = 0.0
            if where is None:  # blind to the heading: the bearing alone, robot frame
                self.reference = None  # and a new reference once the heading is back
                params = FieldParams(goal_heading=bearing, **fp)
            else:
                heading = where[2]
                if self.reference is None:
                    self.reference = heading
                if not avoiding:
                    self.reference += desired.omega * dt
                lead = wrap(self.reference - heading)
                lead = float(np.clip(lead, -self.params.max_lead, self.params.max_lead))
                self.reference = heading + lead
                params = FieldParams(goal_heading=heading + lead + bearing, **fp)
            odom = where
        cmd, self.state = potential_field(self._perception(odom), params, self.state)
        return cmd.v, cmd.omega

    def _avoiding(self, where: tuple[float, float, float] | None, fp: dict[str, Any]) -> bool:
        """Whether something is within the influence distance ahead, off the line of the walls
        beside the robot: then the layer above (centring between walls it fits, holding a
        heading) is steering round the obstacle's echoes as well, and its corrections are
        held back while the field takes the robot past."""
        if not self.params.hold_while_avoiding:
            return False
        pts = self._perception(where).obstacles()
        if not len(pts):
            return False
        influence = fp.get("influence", FieldParams.influence)
        half = self.body["half_width"] + fp.get("pass_clearance", FieldParams.pass_clearance)
        state = self.latest.get("state")
        going = driven_behavior(state) if isinstance(state, StateEvent) else None
        if going != Builtin.MOVE_FORWARD:
            return False  # a turn (or a layer that does not say) is driven as asked
        near = np.hypot(pts[:, 0], pts[:, 1]) < influence + 1.0
        return bool(np.any((pts[:, 0] > 0.0) & (np.abs(pts[:, 1]) < half) & near))

    def _where(self, frame: str) -> tuple[float, float, float] | None:
        """The robot's pose in ``frame``; None when unknown or not a number (a broken odometry
        must not poison the integrated reference: the schema steers blind until it is back)."""
        odom = self.latest.get("odom") if frame != "world" else None
        if isinstance(odom, Odometry):
            where = (odom.x, odom.y, odom.theta)
        else:
            pose = self.latest.get("pose")
            if not isinstance(pose, Pose2D):
                return None
            where = (pose.x, pose.y, pose.theta)
        return where if all(math.isfinite(v) for v in where) else None

    def _perception(self, odom: tuple[float, float, float] | None) -> Perception:
        scan, sonar = self.latest.get("laser"), self.latest.get("sonar")
        seen = Perception.from_messages(
            scan=scan if isinstance(scan, LaserScan) else None,
            sonar=sonar if isinstance(sonar, RangeArray) and self._sonar is not None else None,
            mounts=self.mounts,
            sonar_ranges=self._sonar,
        )
        return dataclasses.replace(seen, odom=odom, yaw=0.0 if odom is None else None)
