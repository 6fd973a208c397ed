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

The emergency stop is only as good as what it sees, so the drive keeps a deadman on its range
sensors too (``sensors``, by default every range sensor the robot's description has: the laser
and the sonar ring). A sensor that has said nothing for longer than ``sensor_timeout`` (0.3 s of
graph time, three scans at 10 Hz, or two periods of a slower sensor; never heard counts as
silent) or whose newest message has no valid reading at all (every range NaN, negative or
below the minimum, or none) stops the base exactly as a silent command layer does, and the
status says which sensor and why (``blind``, values of :class:`Blind`; ``halt``, a
:class:`Halt`). With the drive's 20 Hz tick and the base's next step that is a stop at most
0.4 s after the last good scan; the sensor's next good scan lets the winner drive again.
``estop: false`` (a test without the emergency stop) drives blind: nothing is watched then.

This agent is the robot's *one* way to its base. A base resource agent (the simulator here, a
link to a real base controller on the robot) keeps its own contract beneath it: it stops the
wheels within the robot's ``cmd_timeout`` of the last command it received, whoever died, the
drive included (see ``docs/safety.md``).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from behaviors.arbiter import DEADMAN_TIMEOUT, Arbiter
from behaviors.command import STOP, Command, Limits
from behaviors.emergency_stop import STOP_DISTANCE, emergency_stop
from behaviors.perception import Mounts, Perception
from behaviors.sonar_filter import SonarDebounce
from behaviors.turn_guard import turn_blocked
from ima.agent import Agent, AgentKind, Input
from ima.config import ParamError
from ima.config.types import Distance, Hz, PositiveCount, PositiveSeconds, Seconds
from ima.messages import LaserScan, Message, Odometry, RangeArray, Status, Twist
from ima.robot import Robot, load_robot

# Inputs a graph may connect; the active ones and their order come from the ``layers`` param.
LAYER_INPUTS = ("reflex", "teleop", "sequencer", "auto", "avoid", "wander", "layer0", "layer1")
RANGE_SENSORS = ("laser", "sonar")  # what the emergency stop sees by; the drive watches them
SENSOR_TIMEOUT = 0.3  # s of graph time without a scan before the base stops
FIRST_WORD = 2.0  # s of graph time a watched sensor may take to be heard before it is logged


class Blind(enum.StrEnum):
    """Why the drive cannot trust a range sensor it watches (``Status.data["blind"]``)."""

    SILENT = "silent"  # nothing heard for longer than ``sensor_timeout``, or never
    INVALID = "invalid"  # the newest message holds no valid reading


class Halt(enum.StrEnum):
    """Why the drive holds the base still (``Status.data["halt"]``; ``None`` when it drives)."""

    DEADMAN = "deadman"  # no layer has a fresh command
    POISONED = "poisoned"  # a layer sent a malformed command
    BLIND = "blind"  # a watched range sensor is silent or invalid
    ESTOP = "estop"  # an obstacle within the stop distance (turning may still pass)


def has_valid_reading(ranges: np.ndarray, range_min: float) -> bool:
    """Whether a scan holds at least one range the emergency stop can use: finite and at
    least the minimum, or +inf ("nothing in range", REP 117)."""
    r = np.asarray(ranges, dtype=float)
    with np.errstate(invalid="ignore"):
        return bool(np.any((np.isfinite(r) & (r >= max(range_min, 0.0))) | (r == np.inf)))


@dataclass
class DriveState:
    """What one drive tick decided, for the status message and for tests."""

    command: Command
    winner: str | None
    estop: bool
    rejections: int
    turn_blocked: bool = False
    blind: dict[str, Blind] = field(default_factory=dict)
    halt: Halt | None = None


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
        """``robot`` names the description the body, the limits and the sensor mounts come
        from; ``layers`` highest priority first; ``side_margin`` widens the body onto the swept
        lane; ``sensors`` the range sensors whose silence (``sensor_timeout`` of graph time, 0
        to watch none) or invalid scans stop the base (default: those the robot has)."""

        robot: str = "scooter"
        layers: list[str] = field(default_factory=lambda: ["teleop", "auto", "wander"])
        rate: Hz = 20.0
        timeout: PositiveSeconds = DEADMAN_TIMEOUT
        stop_distance: Distance = STOP_DISTANCE
        side_margin: Distance = 0.05
        sonar_confirm: PositiveCount = 2
        estop: bool = True
        turn_guard: bool = True
        turn_margin: Distance = 0.05
        echo_memory: Seconds = 6.0
        sensors: list[str] | None = None
        sensor_timeout: Seconds | None = None  # default: see :func:`sensor_timeout`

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
            robot = load_robot(self.robot)
            for i, name in enumerate(self.sensors or []):
                if name not in RANGE_SENSORS or name not in robot.present:
                    have = [s for s in RANGE_SENSORS if s in robot.present]
                    what = f"'{name}' is not a range sensor of robot '{robot.name}' ({have})"
                    raise ParamError(what, f"sensors[{i}]")
            given = self.sensor_timeout
            for name in watched_sensors(robot, self.sensors) if given else []:
                period = 1.0 / getattr(robot.sensors, name).rate
                if given is not None and given <= period:
                    what = (
                        f"sensor_timeout {self.sensor_timeout:g} s is not longer than the "
                        f"{name}'s period ({period:g} s at its described rate)"
                    )
                    raise ParamError(what, "sensor_timeout")

    def setup(self) -> None:
        p = self.params
        self.robot = robot = load_robot(p.robot)
        base = robot.base
        self.body = base.footprint
        self.mounts = Mounts.of(robot)
        limits = Limits(max_v=base.max_v, max_omega=base.max_omega, max_v_back=base.reverse_limit)
        self.arbiter = Arbiter(p.layers, timeout=p.timeout, limits=limits)
        self.debounce = SonarDebounce(p.sonar_confirm)
        self.sonar_ranges: np.ndarray | None = None
        self.rejections = 0
        self.last_rejection: dict[str, Any] | None = None
        self.state = DriveState(Command(), None, False, 0)
        self._ignored: set[str] = set()
        self._echoes: list[tuple[float, np.ndarray]] = []  # (stamp, laser echoes, odom frame)
        off = not p.estop or p.sensor_timeout == 0.0
        self.watched: tuple[str, ...] = () if off else tuple(watched_sensors(robot, p.sensors))
        self.sensor_timeout = sensor_timeout(robot, self.watched, p.sensor_timeout)
        self._valid: dict[str, bool] = {}  # watched sensor -> its newest message had a reading
        self._blind_said: dict[str, Blind] = {}
        self._first_tick: float | None = None

    def on_input(self, name: str, msg: Message) -> None:
        if name == "laser":
            assert isinstance(msg, LaserScan)
            self._valid[name] = has_valid_reading(msg.ranges, msg.range_min)
            self._remember(msg.header.stamp)
            return  # kept in self.latest
        if name == "odom":
            return  # kept in self.latest
        if name == "sonar":
            assert isinstance(msg, RangeArray)
            self._valid[name] = has_valid_reading(msg.ranges, msg.range_min)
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
        return pts[pts[:, 0] < self.mounts.laser[0]]

    def perception(self) -> Perception:
        """The range sensors as the emergency stop sees them (sonar debounced)."""
        scan, sonar = self.latest.get("laser"), self.latest.get("sonar")
        return Perception.from_messages(
            scan=scan if isinstance(scan, LaserScan) else None,
            sonar=sonar
            if isinstance(sonar, RangeArray) and self.sonar_ranges is not None
            else None,
            mounts=self.mounts,
            sonar_ranges=self.sonar_ranges,
        )

    def blind(self, now: float) -> dict[str, Blind]:
        """The watched range sensors the emergency stop cannot see by at ``now``: silent past
        ``sensor_timeout`` of graph time (by their messages' stamps), or invalid."""
        out: dict[str, Blind] = {}
        for name in self.watched:
            msg = self.latest.get(name)
            if msg is None or abs(now - msg.header.stamp) > self.sensor_timeout:
                out[name] = Blind.SILENT
            elif not self._valid.get(name, False):
                out[name] = Blind.INVALID
        return out

    def decide(self, now: float) -> DriveState:
        """One arbitration: the winner, through the sensors' deadman and the emergency stop;
        pure but for the inputs."""
        p = self.params
        cmd, winner = self.arbiter.output(now)
        estop = blocked = False
        blind = self.blind(now)
        halt: Halt | None = None
        if winner is None:
            halt = Halt.DEADMAN
        elif winner in self.arbiter.poisoned(now):
            halt = Halt.POISONED
        elif blind:
            cmd, halt = STOP, Halt.BLIND
        elif p.estop and (cmd.v != 0.0 or cmd.omega != 0.0):
            seen = self.perception()
            safe = emergency_stop(cmd, seen, self.body, p.stop_distance, p.side_margin)
            estop = safe.v != cmd.v
            if p.turn_guard and safe.omega != 0.0:
                safe, blocked = self._guard_turn(seen, safe)
            cmd = safe
            halt = Halt.ESTOP if estop else None
        return DriveState(cmd, winner, estop, self.rejections, blocked, blind, halt)

    def _guard_turn(self, seen: Perception, cmd: Command) -> tuple[Command, bool]:
        """``cmd`` if its arc is clear; else straight on (already checked by the emergency
        stop), else turning on the spot, else standing still."""
        p, body = self.params, self.body
        points = np.concatenate([seen.obstacles(), self.remembered()])

        def hits(c: Command) -> bool:
            return turn_blocked(
                points, c.omega, body.half_length, body.half_width, margin=p.turn_margin, v=c.v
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
            "halt": None if state.halt is None else state.halt.value,
            "blind": {name: why.value for name, why in state.blind.items()},
        }
        if self.last_rejection is not None:
            data["last_rejection"] = self.last_rejection
        self._say_blind(state.blind)
        level = "warn" if state.estop or data["poisoned"] or state.blind else "info"
        text = f"winner {state.winner or 'none (deadman)'}" + (", estop" if state.estop else "")
        if state.blind:
            text += ", base stopped: " + ", ".join(f"{n} {w}" for n, w in state.blind.items())
        self.publish("status", Status(level=level, text=text, data=data))

    def _say_blind(self, blind: dict[str, Blind]) -> None:
        """Log each change of a watched sensor's health once, not every tick (a sensor not
        heard yet only after :data:`FIRST_WORD` s: graphs start with nothing heard)."""
        now = self.now()
        if self._first_tick is None:
            self._first_tick = now
        for name in self.watched:
            why = blind.get(name)
            if name not in self.latest and now - self._first_tick < FIRST_WORD:
                continue
            if why is not None and self._blind_said.get(name) is not why:
                self.log.warning("%s %s: base stopped", name, why.value)
            elif why is None and name in self._blind_said:
                self.log.info("%s back", name)
            if why is None:
                self._blind_said.pop(name, None)
            else:
                self._blind_said[name] = why


def sensor_timeout(robot: Robot, watched: tuple[str, ...], given: float | None) -> float:
    """``given``, or :data:`SENSOR_TIMEOUT`, or two periods of the slowest watched sensor if
    that is longer (one lost scan of a 5 Hz lidar does not stop the base)."""
    if given is not None:
        return given
    periods = [1.0 / getattr(robot.sensors, n).rate for n in watched]
    return max([SENSOR_TIMEOUT, *(2.0 * t for t in periods)])


def watched_sensors(robot: Robot, sensors: list[str] | None) -> list[str]:
    """The range sensors a drive watches: ``sensors``, or every one the robot has."""
    names = RANGE_SENSORS if sensors is None else sensors
    return [n for n in names if n in robot.present]
