"""The drive base: subsumption over the command layers, a deadman, the emergency stop, limits.

Thesis ch. VII: every source of motion (the teleoperator, the learned sequencer, a wandering
reflex) offers the base a command at its priority layer; the highest fresh one wins and the rest
are suppressed, and when nothing fresh arrives within ``timeout`` seconds of the graph's clock
the base stops, so a crashed or cut-off source can never leave the robot driving. A NaN, an
infinity or a malformed command is refused, logged with its source agent, and stops the base
(its layer is poisoned, see :mod:`behaviors.arbiter`). The winner then passes the emergency
stop, a *behaviour* whose ``stop_distance`` is fixed in the graph, and the base's limits.

Sonar cross-talk makes a lone transducer read short now and then; taken at face value it would
stop the robot in an open corridor. The laser covers the whole front half-plane at one degree,
so ahead nothing depends on the sonar; for the sonar, a transducer counts the *longer* of its
last two readings (``sonar_confirm`` sweeps, default 2), so a short echo must repeat before it
stops the base. A real obstacle behind the robot is thus seen one sweep later (0.1 s at 10 Hz,
3 cm at Scooter's backing speed), which the stop distance absorbs; nothing the laser sees is
delayed.

The emergency stop lets turning pass so the robot can recover, but a rectangular body turning
on the spot swings its corners: :mod:`~behaviors.turn_guard` refuses just the rotation
that would bring the outline onto an echo (``turn_guard``, on by default). Beside and behind
the body the laser is blind, so with an ``odom`` input the guard also reasons over the laser's
echoes of the last ``echo_memory`` seconds, kept in the odometry frame: a box the robot has
drawn level with still stops its rear corner swinging into it. Only the remembered echoes now
behind the laser count: in front of it the fresh scan has measured again, and the ghost of a
person who has walked on would otherwise refuse a turn into the space they left. Six seconds
cover a robot crawling at a walker's pace (0.25 m/s) past a 0.6 m box, its corner level with
the rear the whole while; much longer, and the ghosts people leave behind the laser wall the
robot in.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from behaviors.arbiter import DEADMAN_TIMEOUT, Arbiter
from behaviors.command import Command, Limits
from behaviors.emergency_stop import STOP_DISTANCE, emergency_stop
from behaviors.perception import Perception
from behaviors.sonar_filter import SonarDebounce
from behaviors.turn_guard import turn_blocked
from ima.agent import Agent, AgentKind, Input
from ima.config import ParamError
from ima.messages import LaserScan, Message, Odometry, RangeArray, Status, Twist

# Inputs a graph may connect; the active ones and their order come from the ``layers`` param.
LAYER_INPUTS = ("reflex", "teleop", "sequencer", "auto", "avoid", "wander", "layer0", "layer1")


@dataclass
class DriveState:
    """What one drive tick decided, for the status message and for tests."""

    command: Command
    winner: str | None
    estop: bool
    rejections: int
    turn_blocked: bool = False


class DriveAgent(Agent):
    """Arbitrates the layers' commands and sends the one the base may safely drive."""

    kind = AgentKind.RESOURCE
    inputs: ClassVar[dict[str, Input]] = {
        **{name: Input(Twist, policy="queue", depth=16) for name in LAYER_INPUTS},
        "laser": Input(LaserScan),
        "sonar": Input(RangeArray),
        "odom": Input(Odometry),
    }
    outputs: ClassVar[dict[str, type[Message]]] = {"cmd": Twist, "status": Status}

    @dataclass
    class Params:
        """``layers`` highest priority first; ``half_length``/``half_width`` the body from its
        centre of rotation (the simulated Scooter's by default), ``side_margin`` widened onto
        the swept lane; ``laser_origin`` and ``sonar_origins`` where the sensors sit."""

        layers: list[str] = field(default_factory=lambda: ["teleop", "auto", "wander"])
        rate: float = 20.0
        timeout: float = DEADMAN_TIMEOUT
        stop_distance: float = STOP_DISTANCE
        max_v: float = 0.5
        max_v_back: float = 0.3
        max_omega: float = 1.0
        half_length: float = 0.5
        half_width: float = 0.35
        side_margin: float = 0.05
        laser_origin: tuple[float, float] = (0.0, 0.0)
        sonar_origins: list[tuple[float, float]] | None = None
        sonar_confirm: int = 2
        estop: bool = True
        turn_guard: bool = True
        turn_margin: float = 0.05
        echo_memory: float = 6.0

        def __post_init__(self) -> None:
            if not self.layers:
                raise ParamError("the drive needs at least one layer", "layers")
            for i, name in enumerate(self.layers):
                if name not in LAYER_INPUTS:
                    raise ParamError(
                        f"unknown layer '{name}' (drive inputs: {', '.join(LAYER_INPUTS)})",
                        f"layers[{i}]",
                    )
            if len(set(self.layers)) != len(self.layers):
                raise ParamError(f"layers repeat in {self.layers}", "layers")
            for key in ("rate", "timeout", "max_v", "max_v_back", "max_omega"):
                value = getattr(self, key)
                if not math.isfinite(value) or value <= 0:
                    raise ParamError(f"{key} must be a positive number, got {value}", key)
            for key in ("stop_distance", "half_length", "half_width", "side_margin"):
                value = getattr(self, key)
                if not math.isfinite(value) or value < 0:
                    raise ParamError(f"{key} must be >= 0 m, got {value}", key)
            if self.sonar_confirm < 1:
                raise ParamError("sonar_confirm must be at least 1 sweep", "sonar_confirm")

    def setup(self) -> None:
        p = self.params
        limits = Limits(max_v=p.max_v, max_omega=p.max_omega, max_v_back=p.max_v_back)
        self.arbiter = Arbiter(p.layers, timeout=p.timeout, limits=limits)
        self.debounce = SonarDebounce(p.sonar_confirm)
        self.sonar_ranges: np.ndarray | None = None
        self.rejections = 0
        self.last_rejection: dict[str, Any] | None = None
        self.state = DriveState(Command(), None, False, 0)
        self._ignored: set[str] = set()
        self._echoes: list[tuple[float, np.ndarray]] = []  # (stamp, laser echoes, odom frame)

    def on_input(self, name: str, msg: Message) -> None:
        if name == "laser":
            self._remember(msg.header.stamp)
            return  # kept in self.latest
        if name == "odom":
            return  # kept in self.latest
        if name == "sonar":
            assert isinstance(msg, RangeArray)
            self.sonar_ranges = self.debounce(msg.ranges)
            return
        assert isinstance(msg, Twist)
        if name not in self.arbiter.layers:
            if name not in self._ignored:
                self._ignored.add(name)
                self.log.warning("input '%s' is not one of the layers %s: ignored", name, (
                    list(self.arbiter.layers)))  # fmt: skip
            return
        rejection = self.arbiter.offer(name, msg.v, msg.omega, msg.header.stamp)
        if rejection is not None:
            self.rejections += 1
            self.last_rejection = {
                "layer": name,
                "source": msg.header.source,
                "reason": rejection.reason,
                "stamp": rejection.stamp,
            }
            self.log.warning(
                "refused a command on layer '%s' from agent '%s': %s%s",
                name,
                msg.header.source,
                rejection.reason,
                " (base stopped)" if rejection.poisoned else "",
            )

    def _remember(self, stamp: float) -> None:
        """Keep the laser's echoes ``echo_memory`` s in the odometry frame (when it is wired)."""
        odom = self.latest.get("odom")
        if self.params.echo_memory <= 0.0 or not isinstance(odom, Odometry):
            return
        pts = self.perception().laser_points()
        c, s = math.cos(odom.theta), math.sin(odom.theta)
        world = pts @ np.array([[c, s], [-s, c]]) + (odom.x, odom.y)
        self._echoes = [e for e in self._echoes if stamp - e[0] <= self.params.echo_memory]
        self._echoes.append((stamp, world))

    def remembered(self) -> np.ndarray:
        """The remembered echoes in today's robot frame (none without odometry)."""
        odom = self.latest.get("odom")
        if not self._echoes or not isinstance(odom, Odometry):
            return np.zeros((0, 2))
        c, s = math.cos(odom.theta), math.sin(odom.theta)
        pts = np.concatenate([e[1] for e in self._echoes])
        pts = (pts - (odom.x, odom.y)) @ np.array([[c, -s], [s, c]])
        # in front of the laser, today's scan has measured again what was there
        return pts[pts[:, 0] < self.params.laser_origin[0]]

    def perception(self) -> Perception:
        """The range sensors as the emergency stop sees them (sonar debounced)."""
        p = self.params
        scan = self.latest.get("laser")
        sonar = self.latest.get("sonar")
        laser_ranges = laser_angles = None
        laser_max = 8.0
        if isinstance(scan, LaserScan):
            laser_ranges = np.asarray(scan.ranges, dtype=float)
            laser_angles = scan.angle_min + np.arange(len(laser_ranges)) * scan.angle_increment
            laser_max = scan.range_max if scan.range_max > 0 else laser_max
        sonar_angles = origins = None
        sonar_max = 10.0
        if isinstance(sonar, RangeArray) and self.sonar_ranges is not None:
            sonar_angles = np.asarray(sonar.angles, dtype=float)
            sonar_max = sonar.range_max if sonar.range_max > 0 else sonar_max
            if p.sonar_origins is not None:
                origins = np.asarray(p.sonar_origins, dtype=float)
        return Perception(
            laser_ranges=laser_ranges,
            laser_angles=laser_angles,
            sonar_ranges=self.sonar_ranges if sonar_angles is not None else None,
            sonar_angles=sonar_angles,
            laser_max=laser_max,
            sonar_max=sonar_max,
            laser_origin=p.laser_origin,
            sonar_origins=origins,
        )

    def decide(self, now: float) -> DriveState:
        """One arbitration: the winner, through the emergency stop; pure but for the inputs."""
        p = self.params
        cmd, winner = self.arbiter.output(now)
        estop = blocked = False
        if p.estop and (cmd.v != 0.0 or cmd.omega != 0.0):
            seen = self.perception()
            safe = emergency_stop(
                cmd,
                seen,
                stop_distance=p.stop_distance,
                half_width=p.half_width + p.side_margin,
                half_length=p.half_length,
            )
            estop = safe.v != cmd.v
            if p.turn_guard and safe.omega != 0.0:
                safe, blocked = self._guard_turn(seen, safe)
            cmd = safe
        return DriveState(cmd, winner, estop, self.rejections, blocked)

    def _guard_turn(self, seen: Perception, cmd: Command) -> tuple[Command, bool]:
        """``cmd`` if its arc is clear; else straight on (already checked by the emergency
        stop), else turning on the spot, else standing still."""
        p = self.params
        points = np.concatenate([seen.obstacles(), self.remembered()])

        def hits(c: Command) -> bool:
            return turn_blocked(
                points, c.omega, p.half_length, p.half_width, margin=p.turn_margin, v=c.v
            )

        if not hits(cmd):
            return cmd, False
        for option in (Command(cmd.v, 0.0), Command(0.0, cmd.omega)):
            if (option.v != 0.0 or option.omega != 0.0) and not hits(option):
                return option, True
        return Command(0.0, 0.0), True

    def tick(self) -> None:
        self.state = state = self.decide(self.now())
        self.publish("cmd", Twist(v=state.command.v, omega=state.command.omega))
        data: dict[str, Any] = {
            "winner": state.winner,
            "estop": state.estop,
            "turn_blocked": state.turn_blocked,
            "rejections": state.rejections,
            "poisoned": self.arbiter.poisoned(self.now()),
        }
        if self.last_rejection is not None:
            data["last_rejection"] = self.last_rejection
        level = "warn" if state.estop or data["poisoned"] else "info"
        text = f"winner {state.winner or 'none (deadman)'}" + (", estop" if state.estop else "")
        self.publish("status", Status(level=level, text=text, data=data))
