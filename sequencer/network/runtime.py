"""Going anywhere on a network: locate, plan, drive the legs in turn, replan when lost.

:class:`NetworkRuntime` offers the filter sequencer's interface (the sequencer agent drives it as
it drives one route) over a network of taught routes and a list of places to go to:

1. **Locate.** The first features sample is weighed on every route's states at once
   (:class:`~sequencer.network.locate.Locator`): which route the robot is on, and where;
   later, the tracked belief over the network says it.
2. **Plan.** A robot in the first metres of a route stands at the place it leaves from, and any
   route from there may be taken; elsewhere it finishes the route it is on. From that place the
   cheapest way to the goal by demonstrated distance (:func:`~sequencer.network.plan.plan`).
   No way there is an error before the robot moves, naming what to teach.
3. **Drive.** The plan's routes are one chain (:func:`~sequencer.network.join.join`), run by the
   filter sequencer: at each junction the belief passes from one route's last state to the
   next's first, and the behaviour goes on without a stop.
4. **Replan.** Beside the plan's own belief, a belief over the whole network is tracked
   (:class:`~sequencer.network.locate.NetworkBelief`: every route moved by odometry and
   weighed by every sample, passed on at each route's end to the routes leaving its place).
   When a state outlives its demonstrations (the route failed), or when that belief has put
   the robot off the plan's places for a while (a corridor that two routes leaving one place
   share counts as on the plan), the robot is located by it and planned again from there, at
   most :data:`MAX_REPLANS` times per goal.

With several goals (a patrol), reaching one plans on to the next without stopping; ``loops``
rounds of the list (None: until stopped).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from behaviors.registry import BehaviorSpec
from ima.errors import ImaError
from ima.geometry import wrap
from sequencer.fsm.events import Fired
from sequencer.fsm.filter import FilterRuntime
from sequencer.fsm.runtime import WATCHDOG_FACTOR, Failure, Transition
from sequencer.fsm.spec import FsmSpec, StateSpec
from sequencer.network.join import join, split_name, state_name
from sequencer.network.locate import Location, Locator, NetworkBelief
from sequencer.network.network_file import Network, NetworkRoute
from sequencer.network.plan import plan

AT_PLACE = 2.0  # m into a route's first state: the robot is still at the place it leaves from
MAX_REPLANS = 3  # per goal: then the errand has failed
LOST = 0.99  # the network belief's share off the plan's places that says the robot is elsewhere
LOST_TIME = 3.0  # s it must say so on end before the robot is replanned


@dataclass
class Leg:
    """One route of the current plan, and how it went."""

    route: str
    origin: str
    destination: str
    started: float | None = None
    ended: float | None = None
    outcome: str = "planned"  # planned | driving | done | replanned


@dataclass
class Errand:
    """One goal: where it was planned from, its legs, and how it went."""

    goal: str
    origin: str
    legs: list[Leg] = field(default_factory=list)
    replans: int = 0
    reached: float | None = None


class NetworkRuntime:
    """Drive to each of ``goals`` in turn over ``network``.

    Args:
        network: the places and the taught routes.
        goals: places to go to, in order.
        loops: how many times round ``goals`` (None: until stopped); 1 for a single errand.
        watchdog: the filter sequencer's watchdog factor.
    """

    def __init__(
        self,
        network: Network,
        goals: Sequence[str],
        loops: int | None = 1,
        watchdog: float = WATCHDOG_FACTOR,
    ) -> None:
        if not goals:
            raise ImaError("go where? name at least one place", key="goals")
        for i, g in enumerate(goals):
            network.check_place(g, f"goals[{i}]")
        if loops is not None and loops < 1:
            raise ImaError(f"loops must be at least 1, got {loops}", key="loops")
        self.network = network
        self.goals = list(goals)
        self.loops = loops
        self.watchdog = watchdog
        self.locator = Locator(network)
        self.errands: list[Errand] = []
        self.replans = 0
        self.handovers = 0
        self.done: Transition | None = None
        self.failure: Failure | None = None
        self.located: Location | None = None
        self._goal_index = 0
        self.tracker = NetworkBelief(self.locator)
        self._lost_since: float | None = None
        self._odometry: tuple[float, float, float | None] | None = None  # distance, time, yaw
        self.runtime: FilterRuntime | None = None
        self.time = 0.0

    # --- the filter sequencer's interface ---------------------------------------------------
    @property
    def _rt(self) -> FilterRuntime:
        if self.runtime is None:
            raise ImaError("the network runtime has not begun: call begin() first")
        return self.runtime

    @property
    def state(self) -> str:
        return self._rt.state if self.runtime is not None else ""

    @property
    def spec(self) -> Any:
        return self._rt.spec

    @property
    def finished(self) -> bool:
        return self.done is not None or self.failure is not None

    @property
    def behavior(self) -> tuple[str, dict[str, Any]]:
        return self._rt.behavior

    @property
    def behavior_step(self) -> tuple[BehaviorSpec, Any]:
        return self._rt.behavior_step

    @property
    def elapsed(self) -> tuple[float, float]:
        return self._rt.elapsed

    @property
    def goal(self) -> str:
        return self.goals[self._goal_index % len(self.goals)]

    @property
    def laps(self) -> int:
        """Rounds of the goals completed."""
        reached = sum(1 for e in self.errands if e.reached is not None)
        return reached // len(self.goals)

    def heading_setpoint(self, yaw: float | None, compass_deg: float | None) -> float | None:
        return self._rt.heading_setpoint(yaw, compass_deg)

    def summary(self) -> dict[str, Any]:
        """The route belief and the network's view: the goal, the plan's legs and how each
        went, where the robot was last located, the replans."""
        out = self._rt.summary() if self.runtime is not None else {}
        errand = self.errands[-1] if self.errands else None
        out["network"] = {
            "goal": self.goal,
            "leg": self.current_leg.route if self.current_leg else None,
            "legs": [
                {
                    "route": leg.route,
                    "from": leg.origin,
                    "to": leg.destination,
                    "outcome": leg.outcome,
                }
                for leg in (errand.legs if errand else [])
            ],
            "located": None
            if self.located is None
            else {
                "route": self.located.route,
                "state": self.located.state,
                "fraction": round(self.located.fraction, 4),
                "p": self.located.p_route,
            },
            "replans": self.replans,
            "handovers": self.handovers,
            "laps": self.laps,
        }
        return out

    @property
    def current_leg(self) -> Leg | None:
        if not self.errands or self.runtime is None:
            return None
        route, _ = split_name(self.runtime.state)
        for leg in self.errands[-1].legs:
            if leg.route == route and leg.outcome in ("driving", "planned"):
                return leg
        return None

    # --- starting ---------------------------------------------------------------------------
    def begin(
        self, features: Mapping[str, float], start: str = "auto", yaw: float | None = None
    ) -> tuple[str, float, dict[str, Any]]:
        """Locate the robot on the network and plan to the first goal.

        Args:
            features: the first sample.
            start: ignored (a network run always starts where the robot is found).
            yaw: the heading, for the route's yaw profile.

        Returns:
            The first state (``<route>__<state>``), the fraction of it behind the robot, and the
            evidence: where it was located and the plan.

        Raises:
            ImaError: no taught way leads from where the robot is to the goal.
        """
        del start
        self.tracker.begin(features)
        first, progress = self._plan_from(features, yaw, replan=False)
        return first, progress, {"network": self.summary()["network"]}

    def _plan_from(
        self, features: Mapping[str, float], yaw: float | None, replan: bool
    ) -> tuple[str, float]:
        loc = self.tracker.location()
        self.located = loc
        here = self.network.route(loc.route)
        origin, rest = self._at_place(loc), None
        if origin is None:  # between places: on the likeliest route, which it finishes first
            origin, rest = here.destination, here
        legs = plan(self.network, origin, self.goal)
        if rest is None and not legs:  # standing at the goal already
            return self._arrived_at_start(features, yaw, loc)
        chain: list[NetworkRoute] = ([rest] if rest is not None else []) + legs
        errand = Errand(self.goal, here.origin if rest is not None else origin)
        errand.legs = [Leg(r.name, r.origin, r.destination) for r in chain]
        if replan and self.errands and self.errands[-1].goal == self.goal:
            errand.replans = self.errands[-1].replans + 1
            for leg in self.errands[-1].legs:
                if leg.outcome == "driving":
                    leg.outcome = "replanned"
        self.errands.append(errand)
        begin_state = loc.state if rest is not None else None
        spec = join([(r.name, r.spec) for r in chain], begin_state)
        self.runtime = self._plan_runtime(spec)
        name = state_name(rest.name, loc.state) if rest is not None else spec.initial
        state, progress, _ = self.runtime.begin(features, name, yaw)
        errand.legs[0].outcome = "driving"
        errand.legs[0].started = self.time
        return state, progress

    def _plan_runtime(self, spec: FsmSpec) -> FilterRuntime:
        """The filter sequencer on a plan's chain, seeing with the network's cells."""
        return FilterRuntime(
            spec, watchdog=self.watchdog, observation=self.locator.observation(spec)
        )

    def _place_region(self, place: str) -> dict[str, tuple[float, float]]:
        """The first :data:`AT_PLACE` m of the routes leaving ``place`` and the last of the
        routes reaching it: where the robot stands at the place."""
        out: dict[str, tuple[float, float]] = {}
        for r in self.network.routes:
            first, last = r.spec.states[0], r.spec.states[-1]
            if r.origin == place:
                out[state_name(r.name, first.name)] = (
                    0.0,
                    AT_PLACE if _metres(first) else math.inf,
                )
            if r.destination == place:
                end = last.distance["mean"] - AT_PLACE if _metres(last) else 0.0
                out[state_name(r.name, last.name)] = (end, math.inf)
        return out

    def _at_place(self, loc: Location) -> str | None:
        """The place the robot stands at, if any: where its likeliest place on the network is
        within :data:`AT_PLACE` of one, or where the network belief puts half of itself."""
        r = self.network.route(loc.route)
        first, last = r.spec.states[0], r.spec.states[-1]
        if loc.state == first.name and (loc.metres <= AT_PLACE or not _metres(first)):
            return r.origin
        end = last.distance["mean"] - AT_PLACE
        if loc.state == last.name and _metres(last) and loc.metres >= end:
            return r.destination
        shares = {p: self.tracker.share(self._place_region(p)) for p in self.network.places}
        best = max(shares, key=lambda p: shares[p])
        return best if shares[best] >= 0.5 else None

    def _arrived_at_start(
        self, features: Mapping[str, float], yaw: float | None, loc: Location
    ) -> tuple[str, float]:
        """The robot stands at its goal: count it reached, and go on to the next, if any."""
        errand = Errand(self.goal, self.goal, reached=self.time)
        self.errands.append(errand)
        if not self._next_goal():
            here = self.network.route(loc.route)
            self.runtime = self._plan_runtime(join([(here.name, here.spec)]))
            state, progress, _ = self.runtime.begin(features, "auto", yaw)
            self.done = Transition(state, state, 0, Fired.END_GUARDS, self.time, {"at": self.goal})
            return state, progress
        return self._plan_from(features, yaw, replan=False)

    def _next_goal(self) -> bool:
        """Move on to the next goal; False when every round is done."""
        self._goal_index += 1
        return not (self.loops is not None and self._goal_index >= self.loops * len(self.goals))

    # --- running ----------------------------------------------------------------------------
    def update(
        self,
        features: Mapping[str, float],
        distance: float,
        time: float,
        yaw: float | None = None,
    ) -> Transition | None:
        """One feature sample: the plan's chain updated, a handover, an arrival or a replan.

        Returns:
            The state change it made (a handover is one between two routes' states; an
            arrival with more goals to go, one into the next plan's first state), or the end.
        """
        if self.finished:
            return None
        self.time = float(time)
        self._track(features, distance, time, yaw)
        rt = self._rt
        event = rt.update(features, distance, time, yaw)
        if rt.failure is not None:
            return self._replan(features, yaw, f"route failed: {rt.failure.reason}", rt.failure)
        if event is not None and event.ended:
            return self._arrive(features, distance, time, yaw, event)
        if event is not None:
            self._handover(event)
            return event
        if self._lost():
            return self._replan(features, yaw, "found elsewhere", None)
        return None

    def _handover(self, event: Transition) -> None:
        src, _ = split_name(event.source)
        dst, _ = split_name(event.dest)
        if src == dst or not self.errands:
            return
        legs = self.errands[-1].legs
        for leg in legs:
            if leg.route == src and leg.outcome == "driving":
                leg.outcome, leg.ended = "done", self.time
            elif leg.route == dst and leg.outcome == "planned":
                leg.outcome, leg.started = "driving", self.time
                break
        self.handovers += 1
        event.evidence["handover"] = {"from": src, "to": dst}

    def _arrive(
        self,
        features: Mapping[str, float],
        distance: float,
        time: float,
        yaw: float | None,
        event: Transition,
    ) -> Transition:
        errand = self.errands[-1]
        errand.reached = self.time
        for leg in errand.legs:
            if leg.outcome == "driving":
                leg.outcome, leg.ended = "done", self.time
        reached = self.goal
        event.evidence["arrived"] = reached
        if not self._next_goal():
            self.done = event
            return event
        # on to the next goal from here, without stopping: the next plan's first state
        legs = plan(self.network, reached, self.goal)
        if not legs:
            errand = Errand(self.goal, reached, reached=self.time)
            self.errands.append(errand)
            return self._arrive(features, distance, time, yaw, event)
        source = self._rt.state
        self.errands.append(
            Errand(self.goal, reached, [Leg(r.name, r.origin, r.destination) for r in legs])
        )
        spec = join([(r.name, r.spec) for r in legs])
        self.runtime = self._plan_runtime(spec)
        self.runtime.start(spec.initial, 0.0)
        self.runtime.update(features, distance, time, yaw)  # the entry into its first state
        self.errands[-1].legs[0].outcome = "driving"
        self.errands[-1].legs[0].started = self.time
        self.handovers += 1
        evidence = dict(event.evidence)
        evidence["handover"] = {"from": split_name(source)[0], "to": legs[0].name}
        return Transition(source, spec.initial, 0, event.kind, self.time, evidence)

    def _on_plan(self) -> dict[str, tuple[float, float]]:
        """Where the network belief may put the robot without contradicting the plan (joined
        state name -> stretch of it): every state of the current and the next route; and at
        their places, the stretch of every other route that leaves or reaches the place as
        far as the plan's own first or last state there runs (two routes that leave a place
        together share its corridor so far), at least :data:`AT_PLACE` m."""
        rt = self._rt
        here, _ = split_name(rt.state)
        routes = list(dict.fromkeys(split_name(s.name)[0] for s in rt.spec.states))
        i = routes.index(here)
        near = [self.network.route(n) for n in routes[i : i + 2]]
        reach: dict[str, float] = {}  # place -> how far from it the plan's states run
        for q in near:
            for place, s in ((q.origin, q.spec.states[0]), (q.destination, q.spec.states[-1])):
                length = s.distance["mean"] if _metres(s) else 0.0
                reach[place] = max(reach.get(place, AT_PLACE), length)
        names = {q.name for q in near}
        out: dict[str, tuple[float, float]] = {}
        for r in self.network.routes:
            if r.name in names:
                out.update({state_name(r.name, s.name): (0.0, math.inf) for s in r.spec.states})
                continue
            first, last = r.spec.states[0], r.spec.states[-1]
            if r.origin in reach:
                far = reach[r.origin] if _metres(first) else math.inf
                out[state_name(r.name, first.name)] = (0.0, far)
            if r.destination in reach:
                end = last.distance["mean"] - reach[r.destination] if _metres(last) else 0.0
                out[state_name(r.name, last.name)] = (end, math.inf)
        return out

    def _lost(self) -> bool:
        """Whether the network belief has put the robot off the plan's places (all but
        :data:`LOST` of it) for :data:`LOST_TIME` s on end."""
        off = 1.0 - self.tracker.share(self._on_plan())
        if not off >= LOST:
            self._lost_since = None
            return False
        if self._lost_since is None:
            self._lost_since = self.time
        return self.time - self._lost_since >= LOST_TIME

    def _track(
        self, features: Mapping[str, float], distance: float, time: float, yaw: float | None
    ) -> float:
        """The network belief moved on by odometry's increments and weighed by the sample;
        returns the sample's log evidence over the network."""
        good = yaw if yaw is not None and math.isfinite(yaw) else None
        if self._odometry is None:
            self._odometry = (float(distance), float(time), good)
        d0, t0, y0 = self._odometry
        turned = 0.0 if good is None or y0 is None else float(wrap(good - y0))
        self._odometry = (float(distance), float(time), good if good is not None else y0)
        return self.tracker.update(features, max(distance - d0, 0.0), max(time - t0, 0.0), turned)

    def _replan(
        self,
        features: Mapping[str, float],
        yaw: float | None,
        why: str,
        failure: Failure | None,
    ) -> Transition | None:
        errand = self.errands[-1] if self.errands else None
        if errand is not None and errand.replans >= MAX_REPLANS:
            self.failure = failure or Failure(
                self._rt.state, f"{why}, {MAX_REPLANS} replans used", self.time, 0.0, 0.0, {}
            )
            return None
        source = self._rt.state
        self.replans += 1
        self._lost_since = None
        try:
            state, _ = self._plan_from(features, yaw, replan=True)
        except ImaError as err:
            self.failure = Failure(
                source, f"{why}; replanning: {err.what}", self.time, 0.0, 0.0, {}
            )
            return None
        evidence = {"replan": why, "network": self.summary()["network"]}
        return Transition(source, state, 0, Fired.DISTANCE, self.time, evidence)


def _metres(s: StateSpec) -> bool:
    """Whether a state's progress is counted in metres (a straight, not a turn or a stop)."""
    return s.behavior.name not in ("turn", "stop")


__all__ = ["AT_PLACE", "NetworkRuntime"]
