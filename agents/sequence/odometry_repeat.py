"""Odometry teach-and-repeat: pure pursuit of the mean demonstrated path, on odometry alone.

The baseline a user would otherwise build: the mean taught path, in odometry coordinates
relative to where the teach trials set off, is laid down where the robot stands and followed by
pure pursuit. It needs no learning, and it is exactly as good as its start and its odometry.
Commands go through the same drive, motor schema and reflexes as the learned chain's.

Where the path is laid (``localise``) decides what the baseline measures:

* ``features`` (the default): the robot is found on the route as the learned FSM finds it, by
  matching the first live features to the states' profiles
  (:meth:`~sequencer.fsm.runtime.FsmRuntime.locate`, among the initial state alone when
  ``start`` is ``initial``); on a straight the laser's corridor walls give its heading and its
  offset from the centre line (:func:`~behaviors.basic.corridor_walls`), elsewhere the mean
  path's own heading is taken. The path is laid from that place on.
* ``oracle``: the truth, given as ``row`` (the exemplar row the start lies at) and ``offset``
  (the start's pose relative to the mean path's pose there), as an evaluation that drew the
  start knows it: the best this baseline can do.
* ``start``: the whole path laid at the first odometry pose, as if the robot stood on the
  taught start; wrong by however far from it the robot was put down.

At the end of the path it stops the base and ends the graph ("path followed").
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import ClassVar, Literal

import numpy as np

from behaviors.baselines import PursuitParams, pure_pursuit
from behaviors.basic import MoveForwardParams, corridor_walls
from behaviors.perception import Perception
from behaviors.registry import Builtin
from ima.agent import Agent, AgentKind, Input
from ima.config import ParamError
from ima.config.types import Hz, PositiveDistance, Speed
from ima.messages import Features, LaserScan, Message, Odometry, Status, Twist
from sequencer.fsm.events import StopCode
from sequencer.fsm.runtime import FsmRuntime
from sequencer.fsm.spec import read_fsm
from sequencer.learn.demonstration import compose, read_exemplar, relative

Pose = tuple[float, float, float]


def wall_offset(scan: LaserScan | None) -> Pose:
    """The robot's pose relative to the corridor's centre line seen by the laser (x 0, y left
    of the line, theta from its axis): both walls give the offset and the angle, one wall the
    angle alone, none nothing."""
    if scan is None:
        return 0.0, 0.0, 0.0
    left, right = corridor_walls(Perception.from_messages(scan=scan), MoveForwardParams())
    if left is not None and right is not None:
        alpha = math.atan(0.5 * (left.slope + right.slope))
        return 0.0, -0.5 * (left.offset + right.offset) * math.cos(alpha), -alpha
    one = left if left is not None else right
    if one is not None:
        return 0.0, 0.0, -math.atan(one.slope)
    return 0.0, 0.0, 0.0


def laid_path(path_odom: np.ndarray, row: int, offset: Pose, odom: Pose) -> np.ndarray:
    """``path_odom[row:]`` laid down so that the robot, standing at ``odom`` and at ``offset``
    from the path's pose at ``row``, is where the path says it is."""
    here = compose(path_odom[row], np.asarray([offset], dtype=float))[0]
    return compose(odom, relative(here, path_odom[row:]))


class OdometryRepeatAgent(Agent):
    """Follows the exemplar's odometry path, laid down where the robot was found."""

    kind = AgentKind.SEQUENCE
    inputs: ClassVar[dict[str, Input]] = {
        "odom": Input(Odometry, required=True),
        "features": Input(Features),
        "laser": Input(LaserScan),
    }
    outputs: ClassVar[dict[str, type[Message]]] = {"cmd": Twist, "status": Status}

    @dataclass
    class Params:
        """``exemplar``: the model folder or its ``exemplar.npz``; ``localise`` how the start
        is found (module doc) with ``fsm`` and ``start`` for ``features``, ``row`` and
        ``offset`` for ``oracle``; the pursuit's ``lookahead`` (m), ``min_v`` (m/s) and
        ``goal_tolerance`` (m)."""

        exemplar: str = ""
        localise: Literal["features", "oracle", "start"] = "start"
        fsm: str = ""
        start: str = "initial"
        row: int = 0
        offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
        rate: Hz = 10.0
        lookahead: PositiveDistance = 1.0
        min_v: Speed = 0.15
        goal_tolerance: PositiveDistance = 0.25
        stop_graph: bool = True

        def __post_init__(self) -> None:
            if not self.exemplar:
                raise ParamError("give the model folder or its exemplar.npz", "exemplar")
            if self.localise == "features" and not self.fsm:
                raise ParamError("localising by features needs the learned FSM file", "fsm")

    def setup(self) -> None:
        ex = read_exemplar(self.params.exemplar)
        self.ex = ex
        self.speeds = np.abs(ex.motor[:, 0])
        p = self.params
        if not 0 <= p.row < len(ex.path_odom):
            raise ParamError(f"row {p.row} is outside the mean path's {len(ex.path_odom)}", "row")
        self.runtime = FsmRuntime(read_fsm(p.fsm)) if p.localise == "features" else None
        self.pursuit = PursuitParams(
            lookahead=p.lookahead, min_v=p.min_v, goal_tolerance=p.goal_tolerance
        )
        self.path: np.ndarray | None = None
        self.path_speeds = self.speeds
        self.progress = 0
        self.done = False
        self.found_at: dict[str, float | str] = {}

    def _lay(self, pose: Pose) -> bool:
        """Lay the path down; False while what localising needs has not arrived."""
        p = self.params
        row, offset = 0, (0.0, 0.0, 0.0)
        if p.localise == "oracle":
            row, offset = p.row, (float(p.offset[0]), float(p.offset[1]), float(p.offset[2]))
        elif p.localise == "features":
            assert self.runtime is not None
            msg = self.latest.get("features")
            if not isinstance(msg, Features):
                return False
            sample = {n: float(v) for n, v in zip(msg.names, msg.values, strict=True)}
            spec = self.runtime.spec
            first = spec.initial if p.start == "initial" else p.start
            among = None if p.start == "auto" else (first,)
            state, fraction = self.runtime.locate(sample, among=among)
            k = [s.name for s in spec.states].index(state)
            row = self.ex.row(k, fraction)
            if spec.state(state).behavior.name == Builtin.MOVE_FORWARD:
                scan = self.latest.get("laser")
                offset = wall_offset(scan if isinstance(scan, LaserScan) else None)
            self.found_at = {"state": state, "fraction": round(fraction, 4), "row": row}
        row = min(row, len(self.ex.path_odom) - 2)
        self.path = laid_path(self.ex.path_odom, row, offset, pose)
        self.path_speeds = self.speeds[row:]
        return True

    def tick(self) -> None:
        odom = self.latest.get("odom")
        if self.done or not isinstance(odom, Odometry):
            return  # nothing published: the deadman holds the base until odometry arrives
        pose = (odom.x, odom.y, odom.theta)
        if self.path is None and not self._lay(pose):
            return
        assert self.path is not None
        v, omega, self.progress, done = pure_pursuit(
            pose, self.path, self.path_speeds, self.progress, self.pursuit
        )
        self.publish("cmd", Twist(v=v, omega=omega))
        if done:
            self.done = True
            data = {"done": True, "progress": self.progress, **asdict(self.pursuit)}
            self.publish("status", Status(text="path followed", data={**data, **self.found_at}))
            if self.params.stop_graph:
                self.stop_graph("path followed", code=StopCode.POLICY_DONE)
