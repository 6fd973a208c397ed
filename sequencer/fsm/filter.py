"""The filter sequencer: the learned FSM run by a belief over where the robot is along it.

:class:`FilterRuntime` reads the same FSM file as :class:`~sequencer.fsm.runtime.FsmRuntime`
and offers the same interface, but replaces its windows, votes and fallbacks with one model,
:class:`~sequencer.fsm.belief.ChainBelief`: a grid filter over (state, progress) whose motion
model is odometry against each state's demonstrated length and whose observation model is every
state's learned profile (features and yaw). Guards, distance and start-anywhere become one
belief:

- the current state changes when the belief says the next state has begun: when the robot is
  at least as likely to be past it as before it (the median of the belief over the chain); the
  state only moves forward, and may skip a state the robot's own behaviour carried it through
  (a corner the corridor following turned by itself);
- the route ends when the robot is more likely past the end of the last state than not;
- starting anywhere is the belief spread over every state, weighed by the first sample;
- where no feature speaks the belief follows the prior, and the prior's median is the
  demonstrations' mean: the distance chain is what this runtime does without evidence.

The yaw is evidence too: the FSM file's profile holds the yaw the trials held along each state,
in the route's frame (0 along its first leg). The odometry frame's offset from the route's is
read off the belief once it is sure of its place, and tracked on straights, so that the two
lanes of an out-and-back corridor are never confused. A transition is reported as fired by
``guards`` when the evidence moved it (the belief without the evidence would not yet have
changed state), else by ``distance``.

The guards of the file are not used here: what they detect, the profiles hold.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Mapping
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from behaviors.registry import BehaviorSpec, Builtin
from ima.errors import ImaError
from ima.geometry import wrap
from sequencer.features.candidates import SELF_MOTION, is_relative, period_of
from sequencer.features.heading import heading_setpoint
from sequencer.fsm.belief import ChainBelief, Leg, Unit, interpolate, leg_grid
from sequencer.fsm.events import Fired
from sequencer.fsm.runtime import (
    WATCHDOG_FACTOR,
    WATCHDOG_SLACK_DISTANCE,
    WATCHDOG_SLACK_TIME,
    Failure,
    Transition,
    bind_behaviors,
    outlived,
)
from sequencer.fsm.spec import FsmSpec, ProfileSpec, StateSpec

TURN_ROTATION = 0.35  # rad: a turn that turns at least this much is measured by its rotation
TURNED_ALREADY = 0.5  # of a turn: more than half turned when the belief reaches it, skipped
SURE = 0.9  # how sure of its place the belief must be before the yaw offset is read off it
TRACK = 0.05  # the offset's gain on a straight the belief is sure of
TRACK_GATE = 0.1  # rad: a yaw further than this from the expected is news, not drift
DEFAULT_NOISE = 0.25  # of a feature's range along the route, where the file has no spread
MIN_NOISE = 0.2  # of that range, the least noise a feature is given
LENGTH_SPREAD = 0.15  # of a straight's length: how far odometry may be off by its end (slip)
DISTURBED = 0.5  # rad off a straight's heading: the robot is turned away
PERSIST = 8.0  # s: turned away longer than this, it is the way the robot now goes
PLACED_SPREAD = 0.03  # of the state's length: how sure a start at a given place is


def _unit(s: StateSpec) -> tuple[Unit, float, float, float]:
    """(unit, mean, s.d., direction) of a state's progress."""
    if s.behavior.name == Builtin.STOP:
        mean = s.duration["mean"]
        return Unit.SECONDS, mean, max(s.duration.get("std", 0.0), 0.15 * mean, 0.3), 1.0
    rot = s.rotation
    if s.behavior.name == Builtin.TURN and rot is not None and abs(rot["mean"]) >= TURN_ROTATION:
        mean = abs(rot["mean"])
        return (
            Unit.RADIANS,
            mean,
            max(rot["std"], 0.1 * mean, 0.08),
            math.copysign(1.0, rot["mean"]),
        )
    mean = s.distance["mean"]
    return Unit.METRES, mean, max(s.distance.get("std", 0.0), LENGTH_SPREAD * mean, 0.15), 1.0


def evidence_features(spec: FsmSpec) -> list[str]:
    """The features the profiles of ``spec`` expect, less the robot's own motion."""
    names: set[str] = set()
    for s in spec.states:
        if s.profile is not None:
            names.update(s.profile.features)
    return sorted(f for f in names if f not in SELF_MOTION and not is_relative(f))


def _continued(p: ProfileSpec, before: ProfileSpec | None) -> ProfileSpec:
    """``p`` beginning where the profile before it ends. At the instant of a boundary nothing
    has changed yet: what a state's first recorded sample shows is already the response to its
    behaviour (the first turn of the wheels brings an echo into a side sonar), and a robot that
    has not begun the behaviour must not be read as not having reached the boundary."""
    if before is None or not p.at or p.at[0] > 0.0:
        return p
    features = dict(p.features)
    spread = dict(p.spread)
    for f, vs in p.features.items():
        if f in before.features:
            features[f] = (before.features[f][-1], *vs[1:])
            if f in spread and f in before.spread:
                spread[f] = (max(spread[f][0], before.spread[f][-1]), *spread[f][1:])
    heading = p.heading
    if heading is not None and before.heading is not None:
        heading = (before.heading[-1], *heading[1:])
    return replace(p, features=features, spread=spread, heading=heading)


def build_legs(spec: FsmSpec, names: list[str]) -> tuple[list[Leg], list[float]]:
    """Every state of ``spec`` on its grid, expecting ``names`` (NaN where its profile lacks
    one); and each leg's direction."""
    ranges: dict[str, float] = {}
    for f in names:
        vals = [v for s in spec.states if s.profile for v in s.profile.features.get(f, ())]
        ranges[f] = max(float(np.ptp(vals)) if vals else 0.0, 1e-6)
    legs, directions = [], []
    before: ProfileSpec | None = None
    for s in spec.states:
        unit, mean, sd, direction = _unit(s)
        cells = leg_grid(mean, unit)
        leg = Leg(s.name, unit, mean, sd, cells, np.empty((len(cells), 0)), np.empty(0), None)
        frac = leg.fraction()
        expected = np.full((len(cells), len(names)), np.nan)
        noise = np.ones((len(cells), len(names)))
        heading = None
        if s.profile is not None:
            p = _continued(s.profile, before)
            for j, f in enumerate(names):
                if f not in p.features:
                    continue
                expected[:, j] = interpolate(p.at, p.features[f], frac, period_of(f))
                floor = MIN_NOISE * ranges[f]
                if f in p.spread:
                    sd_f = np.interp(frac, p.at, p.spread[f])
                    noise[:, j] = np.maximum(sd_f, floor)
                else:
                    noise[:, j] = DEFAULT_NOISE * ranges[f]
            if p.heading is not None:
                heading = interpolate(p.at, p.heading, frac, 2 * math.pi)
        before = s.profile
        legs.append(Leg(s.name, unit, mean, sd, cells, expected, noise, heading))
        directions.append(direction)
    return legs, directions


SPAN_FLOOR = 0.05  # of a feature's span: the least noise any cell gives it, several routes over


def shared_likelihood(legs: list[Leg]) -> tuple[list[Leg], float]:
    """``legs`` of several routes' models made comparable, and how many features a cell's
    mean likelihood counts as (the median number a cell expects).

    The routes learned different features: each cell is weighed by the mean likelihood of the
    features it expects (:class:`~sequencer.fsm.belief.ChainBelief`'s ``average``), and each
    feature has one noise everywhere, its median over the cells that expect it and no less
    than :data:`SPAN_FLOOR` of its span over them all: a route is not preferred either for
    being vague (its own floors are a share of its own range), and a feature one route holds
    constant is not exact."""
    expected = np.concatenate([g.expected for g in legs])
    noise = np.concatenate([g.noise for g in legs])
    known = np.isfinite(expected)
    common = np.ones(expected.shape[1])
    for j in range(expected.shape[1]):
        if known[:, j].any():
            span = max(float(np.ptp(expected[known[:, j], j])), 1e-6)
            common[j] = max(float(np.median(noise[known[:, j], j])), SPAN_FLOOR * span)
    out = [replace(g, noise=np.broadcast_to(common, g.noise.shape).copy()) for g in legs]
    return out, float(np.median(known.sum(axis=1)))


@dataclass(frozen=True)
class Observation:
    """What a chain joined from several routes expects to see: the features (the network's),
    each state's cells with their expectation and noise, and how many features a cell's mean
    likelihood counts as."""

    names: list[str]
    legs: list[Leg]
    average: float


class FilterRuntime:
    """Run one learned FSM by its belief; feed it :meth:`update` once per feature sample.

    Args:
        spec: the FSM (its file's profiles are the observation model).
        watchdog: how many times its longest demonstration a state may last.
        slack_time: seconds added to the watchdog's time limit.
        slack_distance: metres added to its distance limit.
        observation: the chain joins several routes' models (a plan over a network), whose
            features differ: the features expected, each cell's expectation and noise, and how
            many features a cell's mean likelihood counts as (:func:`shared_likelihood`), given
            by the network so that this chain is weighed as the network is.
    """

    def __init__(
        self,
        spec: FsmSpec,
        watchdog: float = WATCHDOG_FACTOR,
        slack_time: float = WATCHDOG_SLACK_TIME,
        slack_distance: float = WATCHDOG_SLACK_DISTANCE,
        observation: Observation | None = None,
    ) -> None:
        if not watchdog > 0:
            raise ImaError(f"watchdog factor must be positive, got {watchdog}", key="watchdog")
        self.spec = spec
        self.watchdog = watchdog
        self.slack_time = slack_time
        self.slack_distance = slack_distance
        self._behaviors = bind_behaviors(spec)
        self.names = evidence_features(spec) if observation is None else observation.names
        self.legs, self._directions = build_legs(spec, self.names)
        average = None
        if observation is not None:
            if len(observation.legs) != len(self.legs):
                raise ImaError("an observation model needs one leg per state", key="observation")
            self.legs = [  # the network's cells, with this chain's yaw (in its own frame)
                replace(o, name=g.name, heading=g.heading)
                for o, g in zip(observation.legs, self.legs, strict=True)
            ]
            average = observation.average
        periods = [period_of(f) for f in self.names]
        self._belief_args: dict[str, Any] = {"average": average}
        self.belief = ChainBelief(self.legs, periods, **self._belief_args)
        self.prior = ChainBelief(self.legs, periods, **self._belief_args)  # no evidence: what fired
        self._index = {s.name: i for i, s in enumerate(spec.states)}
        self.current = self._index[spec.initial]
        self.time = 0.0
        self.distance = 0.0
        self.done: Transition | None = None
        self.failure: Failure | None = None
        self.offset: float | None = None  # odometry's yaw less the route's
        self.surprise = 0.0  # the last sample's log likelihood
        self.observed = False  # whether the last update weighed its sample (into ``surprise``)
        self.swerve = False  # turned off the straight's heading, not for long: no evidence
        self._away_since: float | None = None
        self._last: tuple[float, float, float | None] | None = None
        self._entry_time = 0.0
        self._entry_distance = 0.0
        self._placed: tuple[int, float] | None = None

    # --- what the sequencer reads -----------------------------------------------------------
    @property
    def state(self) -> str:
        return self.spec.states[self.current].name

    @property
    def finished(self) -> bool:
        return self.done is not None or self.failure is not None

    @property
    def behavior(self) -> tuple[str, dict[str, Any]]:
        s = self.spec.states[self.current]
        return s.behavior.name, dict(s.behavior.params)

    @property
    def behavior_step(self) -> tuple[BehaviorSpec, Any]:
        return self._behaviors[self.state]

    @property
    def elapsed(self) -> tuple[float, float]:
        """Time (s) and distance (m) since the current state was entered."""
        return self.time - self._entry_time, self.distance - self._entry_distance

    def summary(self) -> dict[str, Any]:
        """The belief as data, for a live view and the report: each state's probability (and
        ``done``'s), the current state's expected progress, the yaw offset, the surprise."""
        p = self.belief.marginals()
        names = [s.name for s in self.spec.states]
        return {
            "p": {n: round(float(x), 4) for n, x in zip([*names, "done"], p, strict=True)},
            "progress": round(self.belief.progress(self.current), 4),
            "unit": str(self.legs[self.current].unit),
            "offset": None if self.offset is None else round(self.offset, 4),
            "surprise": round(self.surprise, 3),
            "swerve": self.swerve,
        }

    # --- starting ---------------------------------------------------------------------------
    def start(
        self, state: str | None = None, progress: float = 0.0, spread: float = PLACED_SPREAD
    ) -> None:
        """(Re)start in ``state`` (the initial state by default), ``progress`` (a fraction) of
        the way along it; the belief is spread about that place by ``spread`` of the state's
        length."""
        state = state or self.spec.initial
        if state not in self._index:
            raise ImaError(
                f"no state '{state}' in the FSM",
                key="start",
                hint=f"states: {', '.join(self._index)}",
            )
        if not 0.0 <= progress <= 1.0:
            raise ImaError(f"progress must be in [0, 1], got {progress}", key="progress")
        k = self._index[state]
        g = self.legs[k]
        self.belief.place(k, progress * g.mean, spread * g.mean)
        self._placed = (k, progress)
        self._commit_start(k)

    def _commit_start(self, k: int) -> None:
        self.current = k
        self.done = None
        self.failure = None
        self.offset = None
        self._last = None
        self.prior.mass = [m.copy() for m in self.belief.mass]
        self.prior.done = self.belief.done
        self._pending_entry = True

    def _vector(self, features: Mapping[str, float]) -> np.ndarray:
        x = np.full(len(self.names), np.nan)
        for j, f in enumerate(self.names):
            v = features.get(f)
            if v is not None and math.isfinite(float(v)):
                x[j] = float(v)
        return x

    def begin(
        self, features: Mapping[str, float], start: str = "initial", yaw: float | None = None
    ) -> tuple[str, float, dict[str, Any]]:
        """Start from the first sample: ``initial`` (somewhere along the first state), ``auto``
        (anywhere on the route) or a state's name.

        Returns:
            The state, the fraction of it behind the robot, and the evidence for the start.
        """
        among = list(range(len(self.legs)))
        if start == "initial":
            among = [self._index[self.spec.initial]]
        elif start != "auto":
            if start not in self._index:
                raise ImaError(f"no state '{start}' in the FSM", key="start")
            among = [self._index[start]]
        weights = [max(s.duration["mean"], 1e-3) for s in self.spec.states]
        self.belief.spread_over(among, weights)
        self.surprise = self.belief.observe(self._vector(features))
        k = max(among, key=lambda i: float(self.belief.mass[i].sum()))
        self._commit_start(k)
        self._settle_offset(yaw)
        progress = min(1.0, self.belief.progress(k) / max(self.legs[k].mean, 1e-9))
        return self.state, progress, {"belief": self.summary()["p"]}

    def locate(
        self, features: Mapping[str, float], among: Collection[str] | None = None
    ) -> tuple[str, float]:
        """Where on the route ``features`` were seen, on their own: the most likely state (of
        ``among``) and the fraction of it behind the robot."""
        probe = ChainBelief(self.legs, [period_of(f) for f in self.names], **self._belief_args)
        idx = [self._index[n] for n in among] if among is not None else list(range(len(self.legs)))
        if not idx:
            raise ImaError(f"no such state among {sorted(among or ())}", key="start")
        probe.spread_over(idx, [max(s.duration["mean"], 1e-3) for s in self.spec.states])
        probe.observe(self._vector(features))
        k = max(idx, key=lambda i: float(probe.mass[i].sum()))
        m = probe.mass[k]
        cell = int(np.argmax(m)) if m.sum() > 0 else 0
        return self.spec.states[k].name, float(self.legs[k].fraction()[cell])

    def match_distances(self, features: Mapping[str, float]) -> dict[str, float]:
        """Per state, minus the log of its share of the belief the features alone give."""
        probe = ChainBelief(self.legs, [period_of(f) for f in self.names], **self._belief_args)
        probe.spread_over(
            list(range(len(self.legs))), [max(s.duration["mean"], 1e-3) for s in self.spec.states]
        )
        probe.observe(self._vector(features))
        p = probe.marginals()
        return {s.name: float(-math.log(max(p[i], 1e-300))) for i, s in enumerate(self.spec.states)}

    def heading_setpoint(self, yaw: float | None, compass_deg: float | None) -> float | None:
        """The yaw to hold in the current state: its learned compass heading where it has one,
        else the yaw the trials held there (the route's frame seen through the offset)."""
        s = self.spec.states[self.current]
        if yaw is None or not math.isfinite(yaw):
            return None
        if s.heading is not None and compass_deg is not None and math.isfinite(compass_deg):
            return heading_setpoint(yaw, compass_deg, s.heading["compass"])
        route = self.belief.heading(self.current)
        if self.offset is None or route is None or self.legs[self.current].unit != Unit.METRES:
            return None
        return float(wrap(route + self.offset))

    # --- running ----------------------------------------------------------------------------
    def _settle_offset(self, yaw: float | None) -> None:
        if yaw is None or not math.isfinite(yaw):
            return
        o, sure = self.belief.offset(yaw)
        if self.offset is None:
            if sure >= SURE:
                self.offset = o
            return
        p = self.belief.marginals()[self.current]
        innovation = float(wrap(o - self.offset))
        straight = self.legs[self.current].unit == Unit.METRES
        if straight and p >= SURE and sure >= SURE and abs(innovation) <= TRACK_GATE:
            self.offset = float(wrap(self.offset + TRACK * innovation))

    def update(
        self,
        features: Mapping[str, float],
        distance: float,
        time: float,
        yaw: float | None = None,
    ) -> Transition | None:
        """One feature sample.

        Args:
            features: the live features by name.
            distance: the path length travelled so far (odometry).
            time: the graph clock.
            yaw: the heading (DMU or odometry frame), None when unknown. On a straight, a yaw
                more than :data:`DISTURBED` off the state's for less than :data:`PERSIST` s is
                a swerve (round a person, by a reflex), not a new place: meanwhile the samples
                weigh nothing and a turn does not count the rotation as turning. Longer, it is
                the way the robot now goes, and the evidence counts again.

        Returns:
            The state change (or the end) it made, else None; after the end or a failure it
            does nothing.
        """
        self.observed = False
        if self.finished:
            return None
        good_yaw = yaw if yaw is not None and math.isfinite(yaw) else None
        self.time, self.distance = float(time), float(distance)
        if self._pending_entry:
            self._pending_entry = False
            self._last = (self.distance, self.time, good_yaw)
            placed = self._placed
            g = self.legs[self.current]
            credit = 0.0 if placed is None else placed[1]
            if g.unit == Unit.METRES:
                self._entry_distance = self.distance - credit * g.mean
                self._entry_time = (
                    self.time - credit * self.spec.states[self.current].duration["mean"]
                )
            else:
                self._entry_distance, self._entry_time = self.distance, self.time
            self._placed = None
            if self.offset is None:
                self._settle_offset(good_yaw)
            return None
        assert self._last is not None
        d0, t0, y0 = self._last
        turned = 0.0 if good_yaw is None or y0 is None else float(wrap(good_yaw - y0))
        self._last = (self.distance, self.time, good_yaw if good_yaw is not None else y0)
        by_unit = {
            Unit.METRES: self.distance - d0,
            Unit.SECONDS: self.time - t0,
            Unit.RADIANS: turned,
        }
        route_yaw = None
        if good_yaw is not None and self.offset is not None:
            route_yaw = float(wrap(good_yaw - self.offset))
        disturbed = self._swerving(route_yaw)
        if disturbed:
            by_unit[Unit.RADIANS] = 0.0
        steps = [by_unit[g.unit] * d for g, d in zip(self.legs, self._directions, strict=True)]
        for b in (self.belief, self.prior):
            b.predict(steps, floor=self.current)
        if disturbed:  # turned away by something else: what it sees is no evidence of place
            return self._decide()
        self.surprise = self.belief.observe(self._vector(features), route_yaw)
        self.observed = True
        self._settle_offset(good_yaw)
        return self._decide()

    def _swerving(self, route_yaw: float | None) -> bool:
        """Whether the robot is turned off its straight's heading, and not for long yet."""
        expected = None
        if self.legs[self.current].unit == Unit.METRES:
            expected = self.belief.heading(self.current)
        if route_yaw is None or expected is None or abs(wrap(route_yaw - expected)) <= DISTURBED:
            self._away_since = None
            self.swerve = False
            return False
        if self._away_since is None:
            self._away_since = self.time
        self.swerve = self.time - self._away_since <= PERSIST
        return self.swerve

    def _decide(self) -> Transition | None:
        k = len(self.legs)
        m = self.belief.median()
        if m <= self.current:
            self._check_watchdog()
            return None
        g = self.legs[m] if m < k else None
        turned = g is not None and self.belief.progress(m) >= TURNED_ALREADY * g.mean
        if g is not None and g.unit == Unit.RADIANS and m + 1 < k and turned:
            m += 1  # a turn the robot's behaviour has mostly turned already: not begun again
        source = self.state
        after = float(self.belief.marginals()[m:].sum())
        without = float(self.prior.marginals()[m:].sum())
        dt, dd = self.elapsed
        ev: dict[str, Any] = {
            "state": source,
            "p": round(after, 4),
            "p_prior": round(without, 4),
            "elapsed": round(dt, 4),
            "distance": round(dd, 4),
            "belief": self.summary()["p"],
            "offset": None if self.offset is None else round(self.offset, 4),
        }
        moved = without < 0.5
        if m >= k:
            kind = Fired.END_GUARDS if moved else Fired.END_DISTANCE
            ev["distance_mean"] = self.spec.end.distance_mean
            self.done = Transition(source, source, 0, kind, self.time, ev)
            return self.done
        standing = self.spec.states[self.current].behavior.name == Builtin.STOP
        kind = Fired.GUARDS if moved else (Fired.TIME if standing else Fired.DISTANCE)
        if m > self.current + 1:
            ev["skipped"] = [s.name for s in self.spec.states[self.current + 1 : m]]
        boundary = m  # the boundary into state m (1-based boundaries: state m is episode m+1)
        self.current = m
        self._entry_time, self._entry_distance = self.time, self.distance
        return Transition(source, self.state, boundary, kind, self.time, ev)

    def _check_watchdog(self) -> None:
        s = self.spec.states[self.current]
        dt, dd = self.elapsed
        turned = self.legs[self.current].unit == Unit.RADIANS  # a turn: its time bounds it
        reason = outlived(
            s, dt, dd, self.watchdog, self.slack_time, self.slack_distance, by_distance=not turned
        )
        if reason is not None:
            p = self.summary()["p"]
            self.failure = Failure(
                s.name, reason + " without the belief moving on", self.time, dt, dd,
                {"belief": {"value": p.get(s.name), "level": 0.5, "fired": False}},
            )  # fmt: skip


__all__ = ["FilterRuntime", "Observation", "build_legs", "evidence_features", "shared_likelihood"]
