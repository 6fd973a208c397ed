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

Freshness is judged by receipt (:mod:`ima.freshness`): every command and every scan counts from
the instant the drive received it, on its monotonic clock, less its age at receipt; a stamp
that is NaN, infinite, more than ``timeout`` (``sensor_timeout``) in the future or the past, or
behind the one before, is stale: the command is refused, the scan counts as not heard and the
sensor is ``stale`` until a good one comes. A scan is trusted only when it has earned it: a
message of the wrong shape (lengths that disagree with the description or with each other) is
``malformed``; every watched sensor at once seeing nothing at all (every return at or beyond
the described ``range_max``, or not finite) is ``nothing`` (blind, not clear) unless a sensor's
description says ``may_see_nothing: true`` (an open field); and a laser whose description
gives it noise that repeats the very same ranges (``FROZEN_SCANS`` in a row) while the drive
has moved the base (``FROZEN_TRAVEL`` of commanded path) is ``frozen``: a noisy sensor never
repeats itself, a stuck driver does. All of these stop the base as silence does.

The ``teleop`` layer holds the route off (``teleop_hold``, the robot description's, 1.5 s by
default): for that long after a person's last command the layers below it are suppressed, so
between the slow messages of a teleop panel (1 Hz) the base stops under the deadman and drives
again only on the person's next command, not on the route's.

This agent is the robot's *one* way to its base. A base resource agent (the simulator here, a
link to a real base controller on the robot) keeps its own contract beneath it: it stops the
wheels within the robot's ``cmd_timeout`` of the last command it received, whoever died, the
drive included (see ``docs/safety.md``).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Annotated, Any, ClassVar

import numpy as np
from pydantic import Field

from behaviors.arbiter import DEADMAN_TIMEOUT, Arbiter
from behaviors.command import STOP, Command, Limits
from behaviors.emergency_stop import STOP_DISTANCE, emergency_stop
from behaviors.perception import Mounts, Perception
from behaviors.sonar_filter import SonarDebounce
from behaviors.turn_guard import turn_blocked
from ima.agent import Agent, AgentKind, Input
from ima.config import ParamError
from ima.config.types import Hz
from ima.freshness import Freshness, counts_from
from ima.messages import LaserScan, Message, Odometry, RangeArray, Status, Twist
from ima.robot import Laser, Robot, Sonar, load_robot

# Inputs a graph may connect; the active ones and their order come from the ``layers`` param.
LAYER_INPUTS = ("reflex", "teleop", "sequencer", "auto", "avoid", "wander", "layer0", "layer1")
RANGE_SENSORS = ("laser", "sonar")  # what the emergency stop sees by; the drive watches them
SENSOR_TIMEOUT = 0.3  # s of graph time without a scan before the base stops
FIRST_WORD = 2.0  # s of graph time a watched sensor may take to be heard before it is logged
FROZEN_SCANS = 4  # identical scans in a row, while the base moves, before a noisy sensor is frozen
FROZEN_TRAVEL = 0.05  # m of commanded path (turning counted at the body's half length) meanwhile
FROZEN_RETURNS = 5  # a scan with fewer finite returns than this may well repeat: not judged
# Bounds on the safety settings: a deadman of 1e6 s or a stop distance of 0 is not a safety layer
MAX_TIMEOUT = 2.0  # s: the command deadman
MAX_SENSOR_TIMEOUT = 2.0  # s
MIN_STOP_DISTANCE = 0.05  # m
MAX_STOP_DISTANCE = 5.0  # m
DeadmanSeconds = Annotated[float, Field(gt=0, le=MAX_TIMEOUT)]
SensorSeconds = Annotated[float, Field(ge=0, le=MAX_SENSOR_TIMEOUT)]
StopDistance = Annotated[float, Field(ge=MIN_STOP_DISTANCE, le=MAX_STOP_DISTANCE)]
Margin = Annotated[float, Field(ge=0, le=1.0)]


class Blind(enum.StrEnum):
    """Why the drive cannot trust a range sensor it watches (``Status.data["blind"]``)."""

    SILENT = "silent"  # nothing heard for longer than ``sensor_timeout``, or never
    INVALID = "invalid"  # the newest message holds no valid reading
    STALE = "stale"  # the newest message's stamp is NaN, inf, in the future or going back
    MALFORMED = "malformed"  # the newest message's shape disagrees with the description
    NOTHING = "nothing"  # every watched sensor at once sees nothing at all
    FROZEN = "frozen"  # the very same scan, again and again, while the base moves


class Halt(enum.StrEnum):
    """Why the drive holds the base still (``Status.data["halt"]``; ``None`` when it drives)."""

    DEADMAN = "deadman"  # no layer has a fresh command
    POISONED = "poisoned"  # a layer sent a malformed command
    BLIND = "blind"  # a watched range sensor cannot be trusted (see :class:`Blind`)
    HOLD = "hold"  # a person's teleop holds the route off, and their last command is stale
    ESTOP = "estop"  # an obstacle within the stop distance (turning may still pass)


def has_valid_reading(ranges: np.ndarray, range_min: float) -> bool:
    """Whether a scan holds at least one range the emergency stop can use: finite and at
    least the minimum, or +inf ("nothing in range", REP 117)."""
    r = np.asarray(ranges, dtype=float)
    with np.errstate(invalid="ignore"):
        return bool(np.any((np.isfinite(r) & (r >= max(range_min, 0.0))) | (r == np.inf)))


def sees_something(ranges: np.ndarray, range_min: float, range_max: float) -> bool:
    """Whether a scan has at least one return within ``[range_min, range_max)``: every return
    at or beyond the maximum, or not finite, is a sensor that sees nothing."""
    r = np.asarray(ranges, dtype=float)
    with np.errstate(invalid="ignore"):
        return bool(np.any(np.isfinite(r) & (r >= max(range_min, 0.0)) & (r < range_max)))


def malformed(msg: Message, sensor: Laser | Sonar) -> str | None:
    """Why a range message disagrees with its sensor's description (``None``: it agrees)."""
    if isinstance(msg, LaserScan) and isinstance(sensor, Laser):
        r = np.asarray(msg.ranges)
        if r.ndim != 1 or len(r) != sensor.beams:
            return f"{r.size} ranges where the laser has {sensor.beams} beams"
        return None
    if isinstance(msg, RangeArray) and isinstance(sensor, Sonar):
        r, a = np.asarray(msg.ranges), np.asarray(msg.angles)
        n = len(sensor.transducers)
        if r.ndim != 1 or len(r) != n or (a.size and (a.ndim != 1 or len(a) != len(r))):
            return f"{r.size} ranges and {a.size} angles where the ring has {n} transducers"
        return None
    return f"a {type(msg).__name__} where a {type(sensor).__name__} speaks"


@dataclass
class _Watch:
    """One watched range sensor: when it was last heard, and what its newest message said."""

    fresh: Freshness
    valid: bool = False  # the newest message had a reading
    sees: bool = False  # ... one within range
    why: Blind | None = None  # the newest message was stale or malformed
    ranges: np.ndarray | None = None  # the newest good ranges, for the frozen check
    repeats: int = 0  # identical scans in a row
    travel: float = 0.0  # commanded path (m) when the repeats began
    frozen: bool = False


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
    safety_output: ClassVar[str | None] = "cmd"  # the graph check: the base hears only this

    @dataclass
    class Params:
        """``robot`` names the description the body, the limits and the sensor mounts come
        from; ``layers`` highest priority first; ``side_margin`` widens the body onto the swept
        lane; ``sensors`` the range sensors whose silence (``sensor_timeout`` of graph time, 0
        to watch none) or invalid scans stop the base (default: those the robot has);
        ``teleop_hold`` (default: the robot's) how long the ``teleop`` layer holds the layers
        below it after its last command. Timeouts and distances are bounded
        (:data:`MAX_TIMEOUT`, :data:`MIN_STOP_DISTANCE` ...): outside, they are refused."""

        robot: str = "scooter"
        layers: list[str] = field(default_factory=lambda: ["teleop", "auto", "wander"])
        rate: Hz = 20.0
        timeout: DeadmanSeconds = DEADMAN_TIMEOUT
        stop_distance: StopDistance = STOP_DISTANCE
        side_margin: Margin = 0.05
        sonar_confirm: Annotated[int, Field(ge=1, le=10)] = 2
        estop: bool = True
        turn_guard: bool = True
        turn_margin: Margin = 0.05
        echo_memory: Annotated[float, Field(ge=0, le=60.0)] = 6.0
        sensors: list[str] | None = None
        sensor_timeout: SensorSeconds | None = None  # default: see :func:`sensor_timeout`
        teleop_hold: Annotated[float, Field(ge=0, le=10.0)] | None = None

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
            if self.timeout <= 1.0 / self.rate:
                what = f"timeout {self.timeout:g} s is not longer than one tick at {self.rate:g} Hz"
                raise ParamError(what, "timeout")

    def setup(self) -> None:
        p = self.params
        self.robot = robot = load_robot(p.robot)
        base = robot.base
        self.body = base.footprint
        self.mounts = Mounts.of(robot)
        limits = Limits(max_v=base.max_v, max_omega=base.max_omega, max_v_back=base.reverse_limit)
        hold = robot.teleop_hold if p.teleop_hold is None else p.teleop_hold
        holds = {"teleop": hold} if "teleop" in p.layers and hold > 0.0 else {}
        self.arbiter = Arbiter(p.layers, timeout=p.timeout, limits=limits, holds=holds)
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
        self._watch = {n: _Watch(Freshness(self.sensor_timeout)) for n in self.watched}
        self._stamps: dict[str, float] = {}  # layer -> its newest command's sender stamp
        self._blind_said: dict[str, Blind] = {}
        self._malformed_said: set[str] = set()
        self._first_tick: float | None = None
        self._travel = 0.0  # commanded path so far (m; turning at the body's half length)
        self._last_tick: float | None = None

    def on_input(self, name: str, msg: Message) -> None:
        if name in ("laser", "sonar"):
            self._on_range(name, msg)
            return
        if name == "odom":
            return  # kept in self.latest
        assert isinstance(msg, Twist)
        if name not in self.arbiter.layers:
            if name not in self._ignored:
                self._ignored.add(name)
                self.log.warning("input '%s' is not one of the layers %s: ignored", name, (
                    list(self.arbiter.layers)))  # fmt: skip
            return
        stamp = msg.header.stamp
        got = self.heard_at.get(name, self.monotonic())
        at = counts_from(stamp, self.now(), got, self.params.timeout)
        reason = None
        if at is None and isinstance(stamp, float) and math.isfinite(stamp):
            reason = f"stamp {stamp:.3f} is {self.now() - stamp:+.3f} s from now: stale"
        elif at is not None and stamp < self._stamps.get(name, -math.inf):
            reason = f"stamp {stamp:.3f} goes back behind {self._stamps[name]:.3f}: stale"
        rejection = None
        if reason is None:
            # a NaN or inf stamp passes as NaN: the arbiter refuses it and stops the layer
            rejection = self.arbiter.offer(name, msg.v, msg.omega, math.nan if at is None else at)
            if at is not None and rejection is None:
                self._stamps[name] = float(stamp)
        if reason is not None or rejection is not None:
            self.rejections += 1
            why = reason if rejection is None else rejection.reason
            self.last_rejection = {
                "layer": name,
                "source": msg.header.source,
                "reason": why,
                "stamp": stamp,
            }
            self.log.warning(
                "refused a command on layer '%s' from agent '%s': %s%s",
                name,
                msg.header.source,
                why,
                " (base stopped)" if rejection is not None and rejection.poisoned else "",
            )

    def check(self, name: str, msg: Message) -> str | None:
        """A range message the runner drops as malformed leaves its sensor blind, not as it
        was: the emergency stop never looks through an old scan in its place."""
        why = super().check(name, msg)
        if why is not None and name in ("laser", "sonar"):
            self.latest.pop(name, None)
            if name == "sonar":
                self.sonar_ranges = None
            if name in self._watch:
                self._watch[name].why = Blind.MALFORMED
        return why

    def _on_range(self, name: str, msg: Message) -> None:
        """Judge a range message: its stamp, its shape, whether it sees, whether it repeats."""
        watch = self._watch.get(name)
        sensor: Laser | Sonar | None = getattr(self.robot.sensors, name)
        bad = "the robot has no such sensor" if sensor is None else malformed(msg, sensor)
        if bad is not None:
            if watch is not None:
                watch.why = Blind.MALFORMED
            self.latest.pop(name, None)  # never let the emergency stop look through it
            if name == "sonar":
                self.sonar_ranges = None
            if name not in self._malformed_said:
                self._malformed_said.add(name)
                src = msg.header.source
                self.log.warning("malformed %s message from %s dropped: %s", name, src, bad)
            return
        assert isinstance(msg, LaserScan | RangeArray) and sensor is not None
        if watch is not None:
            got = self.heard_at.get(name, self.monotonic())
            if not watch.fresh.heard(msg.header.stamp, self.now(), got):
                watch.why = Blind.STALE
                self.latest.pop(name, None)
                return
            watch.why = None
            lo = max(msg.range_min, sensor.range_min)
            watch.valid = has_valid_reading(msg.ranges, lo)
            watch.sees = sees_something(msg.ranges, lo, min(msg.range_max, sensor.range_max))
            self._judge_repeat(watch, sensor, np.asarray(msg.ranges))
        if name == "laser":
            self._remember(msg.header.stamp)
        else:
            self.sonar_ranges = self.debounce(msg.ranges)

    def _judge_repeat(self, watch: _Watch, sensor: Laser | Sonar, ranges: np.ndarray) -> None:
        """A noisy sensor's scan repeated to the bit while the base is driven is frozen."""
        noisy = isinstance(sensor, Laser) and sensor.noise > 0.0
        finite = int(np.count_nonzero(np.isfinite(ranges) & (ranges < sensor.range_max)))
        same = watch.ranges is not None and np.array_equal(watch.ranges, ranges)
        if not same:
            watch.repeats, watch.travel, watch.frozen = 0, self._travel, False
        else:
            watch.repeats += 1
        watch.ranges = ranges.copy()
        moved = self._travel - watch.travel >= FROZEN_TRAVEL
        watch.frozen = (
            noisy and finite >= FROZEN_RETURNS and watch.repeats >= FROZEN_SCANS and moved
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
        """The watched range sensors the emergency stop cannot see by at ``now`` (the drive's
        monotonic clock, see :meth:`~ima.agent.Agent.monotonic`): silent past
        ``sensor_timeout`` since their last good message was received, stale, malformed,
        invalid, frozen, or every one of them seeing nothing."""
        out: dict[str, Blind] = {}
        for name in self.watched:
            w = self._watch[name]
            if w.why is not None:
                out[name] = w.why
            elif not w.fresh.fresh(now):
                out[name] = Blind.SILENT
            elif not w.valid:
                out[name] = Blind.INVALID
            elif w.frozen:
                out[name] = Blind.FROZEN
        open_field = any(
            getattr(self.robot.sensors, n).may_see_nothing for n in self.watched
        )  # fmt: skip
        if (
            self.watched
            and not open_field
            and not out
            and not any(self._watch[n].sees for n in self.watched)
        ):
            out = {n: Blind.NOTHING for n in self.watched}
        return out

    def decide(self, now: float) -> DriveState:
        """One arbitration at ``now`` on the drive's monotonic clock: the winner, through the
        sensors' deadman and the emergency stop; pure but for the inputs."""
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
        elif cmd == STOP and self.arbiter.holding(now) == winner:
            halt = Halt.HOLD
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
        now = self.monotonic()
        if self._last_tick is not None:  # the path the last command drove, for the frozen check
            c, dt = self.state.command, max(0.0, now - self._last_tick)
            self._travel += (abs(c.v) + abs(c.omega) * self.body.half_length) * dt
        self._last_tick = now
        self.state = state = self.decide(now)
        self.publish("cmd", Twist(v=state.command.v, omega=state.command.omega))
        data: dict[str, Any] = {
            "winner": state.winner,
            "estop": state.estop,
            "turn_blocked": state.turn_blocked,
            "rejections": state.rejections,
            "poisoned": self.arbiter.poisoned(now),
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
