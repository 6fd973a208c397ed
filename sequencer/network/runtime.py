"""Going anywhere on a network: locate, plan, drive the legs in turn, replan when lost.

:class:`NetworkRuntime` offers the filter sequencer's interface (the sequencer agent drives it as
it drives one route) over a network of taught routes and a list of places to go to:

1. **Locate.** The first features sample is weighed on every route's states at once
   (:class:`~sequencer.network.locate.Locator`): which route the robot is on, and where.
2. **Plan.** A robot in the first metres of a route stands at the place it leaves from, and any
   route from there may be taken; elsewhere it finishes the route it is on. From that place the
   cheapest way to the goal by demonstrated distance (:func:`~sequencer.network.plan.plan`).
   No way there is an error before the robot moves, naming what to teach.
3. **Drive.** The plan's routes are one chain (:func:`~sequencer.network.join.join`), run by the
   filter sequencer: at each junction the belief passes from one route's last state to the
   next's first, and the behaviour goes on without a stop.
4. **Replan.** When a state outlives its demonstrations (the route failed), or when the looks
   at every route say, summed over a while, that the robot is elsewhere than the plan's
   places, it locates the robot again and plans from there, at most :data:`MAX_REPLANS` times
   per goal.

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
from sequencer.fsm.events import Fired
from sequencer.fsm.filter import FilterRuntime
from sequencer.fsm.runtime import WATCHDOG_FACTOR, Failure, Transition
from sequencer.fsm.spec import StateSpec
from sequencer.network.join import join, split_name, state_name
from sequencer.network.locate import Location, Locator
from sequencer.network.network_file import Network, NetworkRoute
from sequencer.network.plan import plan

AT_PLACE = 2.0  # m into a route's first state: the robot is still at the place it leaves from
MAX_REPLANS = 3  # per goal: then the errand has failed
LOST_ODDS = math.log(1000.0)  # looks' summed log odds of "off the plan" that say: replan
MEMORY = 0.97  # each look's share of the sum decays by this at the next (about 11 s at tau)
LOOK_ODDS = 3.0  # the most one look may add or take, in log odds (one odd look is no proof)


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
        self._lost_odds = 0.0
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
        first, progress = self._plan_from(features, yaw, replan=False)
        return first, progress, {"network": self.summary()["network"]}

    def _plan_from(
        self, features: Mapping[str, float], yaw: float | None, replan: bool
    ) -> tuple[str, float]:
        loc = self.locator.locate(features)
        self.located = loc
        here = self.network.route(loc.route)
        first_state = here.spec.states[0].name
        if loc.state == first_state and loc.metres <= AT_PLACE:
            origin, rest = here.origin, None  # at the place it leaves from: any route will do
        else:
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
        self.runtime = FilterRuntime(spec, watchdog=self.watchdog)
        name = state_name(rest.name, loc.state) if rest is not None else spec.initial
        state, progress, _ = self.runtime.begin(features, name, yaw)
        errand.legs[0].outcome = "driving"
        errand.legs[0].started = self.time
        return state, progress

    def _arrived_at_start(
        self, features: Mapping[str, float], yaw: float | None, loc: Location
    ) -> tuple[str, float]:
        """The robot stands at its goal: count it reached, and go on to the next, if any."""
        errand = Errand(self.goal, self.goal, reached=self.time)
        self.errands.append(errand)
        if not self._next_goal():
            here = self.network.route(loc.route)
            self.runtime = FilterRuntime(join([(here.name, here.spec)]), watchdog=self.watchdog)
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
        rt = self._rt
        event = rt.update(features, distance, time, yaw)
        if rt.failure is not None:
            return self._replan(features, yaw, f"route failed: {rt.failure.reason}", rt.failure)
        if event is not None and event.ended:
            return self._arrive(features, distance, time, yaw, event)
        if event is not None:
            self._handover(event)
            return event
        if self._lost(features):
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
        self.runtime = FilterRuntime(spec, watchdog=self.watchdog)
        self.runtime.start(spec.initial, 0.0)
        self.runtime.update(features, distance, time, yaw)  # the entry into its first state
        self.errands[-1].legs[0].outcome = "driving"
        self.errands[-1].legs[0].started = self.time
        self.handovers += 1
        evidence = dict(event.evidence)
        evidence["handover"] = {"from": split_name(source)[0], "to": legs[0].name}
        return Transition(source, spec.initial, 0, event.kind, self.time, evidence)

    def _on_plan(self) -> dict[str, tuple[float, float]]:
        """Where one look may place the robot without contradicting the plan (joined state
        name -> stretch of it): every state of the current and the next route, and the first
        and last :data:`AT_PLACE` m of the routes that leave or reach their places."""
        rt = self._rt
        here, _ = split_name(rt.state)
        routes = list(dict.fromkeys(split_name(s.name)[0] for s in rt.spec.states))
        i = routes.index(here)
        near = set(routes[i : i + 2])
        places = set()
        for name in near:
            leg = self.network.route(name)
            places |= {leg.origin, leg.destination}
        out: dict[str, tuple[float, float]] = {}
        for r in self.network.routes:
            if r.name in near:
                out.update({state_name(r.name, s.name): (0.0, math.inf) for s in r.spec.states})
                continue
            first, last = r.spec.states[0], r.spec.states[-1]
            if r.origin in places:
                out[state_name(r.name, first.name)] = (
                    0.0,
                    AT_PLACE if _metres(first) else math.inf,
                )
            if r.destination in places:
                end = last.distance["mean"] - AT_PLACE if _metres(last) else 0.0
                out[state_name(r.name, last.name)] = (end, math.inf)
        return out

    def _lost(self, features: Mapping[str, float]) -> bool:
        """Whether the looks at the whole network say the robot is off the plan's places: each
        look's log odds of off against on, summed with a fading memory (a sequential test),
        past :data:`LOST_ODDS`."""
        on = self.locator.share(features, self._on_plan())
        if not math.isfinite(on):
            return False
        odds = math.log(max(1.0 - on, 1e-9) / max(on, 1e-9))
        odds = min(max(odds, -LOOK_ODDS), LOOK_ODDS)
        self._lost_odds = max(MEMORY * self._lost_odds + odds, -LOST_ODDS)
        return self._lost_odds >= LOST_ODDS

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
        self._lost_odds = 0.0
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
