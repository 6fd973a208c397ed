"""The sequencer: the learned FSM on the robot, a SEQUENCE agent above the reflexes.

Each new ``features`` sample (the FSM's period tau) is one :meth:`FsmRuntime.update`; every tick
(the graph's rate, faster than tau so the closed-loop behaviour keeps up) the current state's
behaviour is stepped on the latest laser, sonar, DMU and odometry with the pure functions of
:mod:`behaviors` and its command goes out on ``cmd``, to the drive's ``auto`` layer (or the motor
schema's ``desired``), below the reflexes. ``state`` carries a heartbeat on every tick and each
transition with the evidence that fired it; a watchdog failure also goes out on ``status``.

At the end of the route (or on a failure) the agent sends one stop and asks the graph to stop;
it never drives on after either. ``start`` picks the first state: ``initial``, ``auto`` (the
state whose learned profile matches the first features best: see :meth:`FsmRuntime.locate`)
or a state's name; either way the profile of that state says how far along it the robot
stands. Another FSM
file is loaded into the running graph with the ``load_fsm`` service (``Status`` with
``data: {path, start}``), which restarts the route from that file. A sequencer whose process
was restarted mid-route (``self.restarted``) starts as ``auto`` whatever ``start`` says: it
resumes where the robot is, not from the route's beginning.

While a person teleoperates (the drive's winner is its ``teleop`` layer) the sequencer holds
its decisions; when the base is given back it locates the robot on the route again, as a
restarted sequencer does. After the features agent restarts, its first samples are passed over.

A turn that the drive refuses (its status says ``turn_blocked``: the body's corners would swing
onto an echo) is not crept along in silence: after a second of refusal the robot backs off and
turns again (:mod:`behaviors.turn_recovery`); the heartbeat counts these vetoes.

Given a ``network`` file and ``goals`` in place of ``fsm``, the same agent goes to each goal in
turn over the network's taught routes (:class:`~sequencer.network.runtime.NetworkRuntime`): it
locates the robot, plans, hands over between routes without stopping and replans; a goal no
taught way reaches is said on ``status`` and the graph stopped before the robot moves.

A straight state with a learned compass heading holds it: every tick the heading set point of
``move_forward`` is the learned heading seen from the live compass and yaw
(:meth:`FsmRuntime.heading_setpoint`); walls on both sides still take precedence there.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal

from pydantic import Field

from behaviors.basic import HeadingHold
from behaviors.perception import Perception
from behaviors.registry import Builtin
from behaviors.turn_recovery import RecoveryParams, TurnRecovery
from ima.agent import Agent, AgentKind, Input
from ima.config import ParamError
from ima.config.types import Hz
from ima.errors import ImaError
from ima.messages import (
    Compass,
    Dmu,
    Features,
    LaserScan,
    Message,
    Odometry,
    RangeArray,
    StateEvent,
    Status,
    Twist,
)
from sequencer.fsm.events import (
    StateChange,
    StopCode,
    Trigger,
    describe,
    state_change,
    state_event,
)
from sequencer.fsm.filter import FilterRuntime
from sequencer.fsm.runtime import WATCHDOG_FACTOR, Failure, FsmRuntime, Transition
from sequencer.fsm.spec import distance_chain, read_fsm
from sequencer.network.network_file import read_network
from sequencer.network.runtime import NetworkRuntime

FRESH_AFTER_RESTART = 3  # features samples passed over after the features agent restarted


class SequencerAgent(Agent):
    """The FSM file in ``fsm`` drives the route: features in, behaviour commands out."""

    kind = AgentKind.SEQUENCE
    inputs: ClassVar[dict[str, Input]] = {
        "features": Input(Features),
        "laser": Input(LaserScan),
        "sonar": Input(RangeArray),
        "dmu": Input(Dmu),
        "compass": Input(Compass),
        "odom": Input(Odometry),
        "drive": Input(Status),
    }
    outputs: ClassVar[dict[str, type[Message]]] = {
        "cmd": Twist,
        "state": StateEvent,
        "status": Status,
    }
    services: ClassVar[dict[str, str]] = {"load_fsm": "load_fsm"}
    runtime: FsmRuntime | FilterRuntime | NetworkRuntime

    @dataclass
    class Params:
        """``fsm`` the FSM file; ``start`` ``initial`` | ``auto`` | a state name; ``watchdog``
        how many times its longest demonstration a state may last; ``stop_graph`` ends the
        graph at the end of the route or on a failure; ``guards: false`` runs the distance
        chain (:func:`~sequencer.fsm.spec.distance_chain`: the same states, every boundary
        at its mean demonstrated distance), the ablation the learned guards are measured by;
        ``sequencer``: ``filter`` runs the file by a belief over where the robot is along the
        chain (:mod:`sequencer.fsm.filter`), ``fsm`` by its guards' votes and windows.
        ``network`` (a network file, in ``fsm``'s place) with ``goals``: go to each place in
        turn over the network's taught routes (:mod:`sequencer.network.runtime`), ``loops``
        times round (0: until stopped)."""

        fsm: str = ""
        start: str = "initial"
        rate: Hz = 10.0
        watchdog: Annotated[float, Field(gt=0, le=1000)] = WATCHDOG_FACTOR
        stop_graph: bool = True
        guards: bool = True
        sequencer: Literal["fsm", "filter"] = "filter"
        network: str = ""
        goals: list[str] = field(default_factory=list)
        loops: Annotated[int, Field(ge=0, le=1_000_000)] = 1

        def __post_init__(self) -> None:
            if self.network:
                if not self.goals:
                    raise ParamError("a network run needs goals: [PLACE, ...]", "goals")
                return
            if not self.fsm:
                raise ParamError("the sequencer needs an FSM file (fsm: PATH.yaml)", "fsm")

    def setup(self) -> None:
        if self.params.network:
            self._load_network(self.params.network)
        else:
            self._load(self.params.fsm, self.params.start)

    # --- what evaluation reads --------------------------------------------------------------
    @property
    def state(self) -> str:
        return self.runtime.state

    @property
    def done(self) -> Transition | None:
        return self.runtime.done

    @property
    def failure(self) -> Failure | None:
        return self.runtime.failure

    # --- loading ----------------------------------------------------------------------------
    def _reset(self, start: str) -> None:
        self.start = start
        self.started = False
        self.transitions: list[Transition] = []
        self.start_scores: dict[str, float] = {}
        self._behavior_state: Any = None
        self._last_features = -1
        self._stale = 0  # samples still to pass over after the features agent restarted
        self._teleop = False  # a person holds the base (the drive's winner is its teleop layer)
        self._distance = 0.0
        self._last_xy: tuple[float, float] | None = None
        self._ended = False
        self.recovery = TurnRecovery(RecoveryParams())

    def _load_network(self, path: str) -> None:
        self.fsm_path = str(Path(path))
        p = self.params
        self.runtime = NetworkRuntime(
            read_network(path), p.goals, loops=p.loops or None, watchdog=p.watchdog
        )
        self._reset("auto")

    def _load(self, path: str, start: str) -> None:
        self.fsm_path = str(Path(path))
        spec = read_fsm(path)
        guarded = self.params.guards
        if guarded and self.params.sequencer == "filter":
            self.runtime = FilterRuntime(spec, watchdog=self.params.watchdog)
        else:
            self.runtime = FsmRuntime(
                spec if guarded else distance_chain(spec),
                watchdog=self.params.watchdog,
                bound_started=not guarded,
            )
        if start not in ("initial", "auto") and start not in {s.name for s in spec.states}:
            raise ImaError(
                f"start state '{start}' is not in the FSM",
                file=path,
                key="start",
                hint=f"use initial, auto or one of {', '.join(s.name for s in spec.states)}",
            )
        self._reset(start)

    def load_fsm(self, msg: Message) -> Status:
        """Service: load another FSM file into the running graph and start its route."""
        data = msg.data if isinstance(msg, Status) else {}
        path = data.get("path")
        if not isinstance(path, str) or not path:
            return Status(level="error", text="load_fsm needs data: {path: FILE}")
        try:
            self._load(path, str(data.get("start", self.params.start)))
        except ImaError as err:
            return Status(level="error", text=str(err))
        self.log.info("loaded %s", path)
        return Status(level="info", text=f"loaded {path}", data={"path": path})

    # --- running ----------------------------------------------------------------------------
    def on_odom(self, msg: Odometry) -> None:
        if not (math.isfinite(msg.x) and math.isfinite(msg.y)):
            return  # a broken reading: the distance goes on from the last good one
        if self._last_xy is not None:
            self._distance += math.hypot(msg.x - self._last_xy[0], msg.y - self._last_xy[1])
        self._last_xy = (msg.x, msg.y)

    def _perception(self) -> Perception:
        m = self.latest
        return Perception.from_messages(
            scan=m.get("laser") if isinstance(m.get("laser"), LaserScan) else None,  # type: ignore[arg-type]
            sonar=m.get("sonar") if isinstance(m.get("sonar"), RangeArray) else None,  # type: ignore[arg-type]
            dmu=m.get("dmu") if isinstance(m.get("dmu"), Dmu) else None,  # type: ignore[arg-type]
            compass=m.get("compass") if isinstance(m.get("compass"), Compass) else None,  # type: ignore[arg-type]
            odom=m.get("odom") if isinstance(m.get("odom"), Odometry) else None,  # type: ignore[arg-type]
        )

    def _sample(self) -> dict[str, float] | None:
        """The next features sample, or None. After the features agent restarted (its
        sequence numbers start again) its first :data:`FRESH_AFTER_RESTART` samples are passed
        over: they come from windows and frames it has not refilled, and deciding on them
        would be deciding on none."""
        msg = self.latest.get("features")
        if not isinstance(msg, Features) or msg.header.seq == self._last_features:
            return None
        if 0 <= msg.header.seq < self._last_features:
            self._stale = FRESH_AFTER_RESTART
            self.log.warning("the features restarted: waiting for %d fresh samples", self._stale)
        self._last_features = msg.header.seq
        if self._stale > 0:
            self._stale -= 1
            return None
        return {n: float(v) for n, v in zip(msg.names, msg.values, strict=True)}

    def _taken_over(self) -> bool:
        """Whether a person holds the base; on giving it back the route is found again
        (``auto``: the person may have driven it anywhere)."""
        msg = self.latest.get("drive")
        held = isinstance(msg, Status) and msg.data.get("winner") == "teleop"
        if self._teleop and not held and self.started:
            self.log.info("teleop gave the base back: locating the robot on the route again")
            self.started = False
            self.start = "auto"
        self._teleop = held
        return held

    def tick(self) -> None:
        if self._ended:
            return
        rt = self.runtime
        sample = self._sample()
        if self._taken_over():
            return  # the person drives; the route is picked up where they leave the robot
        if sample is not None:
            yaw = self._perception().heading
            if not self.started:
                self._begin(sample, yaw)
                if self._ended:
                    return
            before = rt.state
            if isinstance(rt, FilterRuntime | NetworkRuntime):
                event = rt.update(sample, self._distance, self.now(), yaw=yaw)
            else:
                event = rt.update(sample, self._distance, self.now())
            if event is not None:
                self._transition(event)
            elif rt.state != before:
                self._behavior_state = None
        if not self.started:
            return  # no features yet: the deadman holds the base
        if rt.failure is not None:
            self._fail(rt.failure)
            return
        if rt.done is not None:
            self._end(rt.done)
            return
        spec, params = rt.behavior_step
        perception = self._perception()
        if spec.name == Builtin.MOVE_FORWARD:
            target = rt.heading_setpoint(perception.heading, perception.compass_deg)
            if target is not None:  # a learned compass heading: hold it, not the entry heading
                self._behavior_state = HeadingHold(target)
        cmd, self._behavior_state = spec.step(perception, params, self._behavior_state)
        if spec.name == Builtin.TURN:  # a turn the drive refuses: back off, then turn again
            override = self.recovery.step(self.now(), self._turn_refused())
            cmd = override if override is not None else cmd
        else:
            self.recovery.reset()
        self.publish("cmd", Twist(v=cmd.v, omega=cmd.omega))
        dt, dd = rt.elapsed
        heartbeat: dict[str, Any] = {
            "elapsed": round(dt, 4),
            "distance": round(dd, 4),
            "behavior": spec.name,
            "vetoes": self.recovery.vetoes,
        }
        if isinstance(rt, FilterRuntime | NetworkRuntime):
            heartbeat["belief"] = rt.summary()
        self.publish("state", StateEvent(state=rt.state, evidence=heartbeat))

    def _turn_refused(self) -> bool:
        """Whether the drive's last word was that it refused the commanded rotation."""
        msg = self.latest.get("drive")
        return isinstance(msg, Status) and bool(msg.data.get("turn_blocked"))

    def _begin(self, sample: dict[str, float], yaw: float | None) -> None:
        rt = self.runtime
        start = "auto" if self.restarted else self.start  # a restart resumes mid-route
        if isinstance(rt, NetworkRuntime):
            try:
                first, progress, placed = rt.begin(sample, start, yaw)
            except ImaError as err:  # no taught way there: say so, and never move
                self._no_way(err)
                return
            self.started = True
            placed |= {"network": self.fsm_path, "progress": round(progress, 4)}
            self._announce(StateChange(self.now(), first, "", Trigger.START, evidence=placed))
            if rt.done is not None:  # standing at the goal already
                self._end(rt.done)
            return
        if isinstance(rt, FilterRuntime):
            first, progress, placed = rt.begin(sample, start, yaw)
            self.started = True
            placed |= {"start": start, "fsm": self.fsm_path, "progress": round(progress, 4)}
            if self.restarted:
                placed["restarted"] = True
            self._announce(StateChange(self.now(), first, "", Trigger.START, evidence=placed))
            return
        if start == "auto":
            self.start_scores = rt.match_distances(sample)
            first, progress = rt.locate(sample)
        else:
            first = rt.spec.initial if start == "initial" else start
            first, progress = rt.locate(sample, among=(first,))
        rt.start(first, progress)
        self.started = True
        evidence: dict[str, Any] = {"start": start, "fsm": self.fsm_path}
        if self.restarted:
            evidence["restarted"] = True
        if self.start_scores:
            evidence["match_distance"] = {k: round(v, 4) for k, v in self.start_scores.items()}
        if rt.spec.state(first).profile is not None:
            evidence["progress"] = round(progress, 4)
        self._announce(StateChange(self.now(), first, "", Trigger.START, evidence=evidence))

    def _transition(self, event: Transition) -> None:
        self.transitions.append(event)
        self._behavior_state = None
        boundary = None if event.kind.ends else event.boundary
        change = StateChange(
            self.now(), event.dest, event.source, event.kind, boundary,
            evidence=event.evidence,
        )  # fmt: skip
        self._announce(change)

    def _announce(self, change: StateChange) -> None:
        msg = state_event(change)
        self.publish("state", msg)
        self.log.info("%s", describe(state_change(msg) or change))

    def _stop(self) -> None:
        self._ended = True
        self.publish("cmd", Twist(v=0.0, omega=0.0))

    def _end(self, event: Transition) -> None:
        self._stop()
        reason = f"route done in {event.source} ({event.kind})"
        data = {"done": event.evidence, "vetoes": self.recovery.vetoes}
        self.publish("status", Status(level="info", text=reason, data=data))
        if self.params.stop_graph:
            self.stop_graph(reason, code=StopCode.ROUTE_DONE)

    def _no_way(self, err: ImaError) -> None:
        self._stop()
        text = f"no way: {err}"
        self.log.error("%s", text)
        self.publish("status", Status(level="error", text=text, data={"no_way": err.what}))
        if self.params.stop_graph:
            self.stop_graph(text, code=StopCode.NO_WAY)

    def _fail(self, failure: Failure) -> None:
        self._stop()
        text = f"watchdog: {failure.text()}"
        self.log.error("%s", text)
        self.publish(
            "status",
            Status(
                level="error",
                text=text,
                data={
                    "state": failure.state,
                    "reason": failure.reason,
                    "elapsed": failure.elapsed,
                    "distance": failure.distance,
                    "guards": failure.guards,
                },
            ),
        )
        evidence = {"reason": failure.reason}
        self._announce(
            StateChange(self.now(), failure.state, "", Trigger.FAILURE, evidence=evidence)
        )
        if self.params.stop_graph:
            self.stop_graph(text, code=StopCode.WATCHDOG)
