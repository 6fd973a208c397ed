"""The learned FSM, executed: guards fed sample by sample, a vote per boundary, a watchdog, the end.

:class:`FsmRuntime` turns an :class:`~sequencer.fsm.spec.FsmSpec` into a ``transitions.Machine``
with one state per learned behaviour and one transition per boundary. The file is data: every name
in it is looked up in a project registry (behaviours in :mod:`behaviors.registry`, features in
:mod:`sequencer.features.candidates`, detector forms in :mod:`sequencer.features.detectors`) and the
machine is handed only bound methods built here. ``transitions`` would import a callback given as a
dotted string, so no string from the file ever reaches it as a callback, and state names must be
plain identifiers.

One call of :meth:`FsmRuntime.update` per feature sample (the sample period ``tau`` the guards
were fitted at): each guard of the current state's outgoing transitions is a
:class:`~sequencer.features.detectors.Detector` (smoothing, hysteresis, arming and confirmation live
there, as in learning); a transition fires when the weights of its fired guards reach its
``vote``, so one failing feature does not stop the route. The final state ends on its guards
or on the distance travelled in it (below). A state that lasts
``watchdog`` times its longest demonstration (in time or distance, plus a small slack) without
firing is a :class:`Failure`: which state, which guards, what they saw.

Distance is a prior on where a transition fires, not a gate (``arm_distance``, ``max_distance``
in the file): the guards are fed from the moment the state is entered, and within the window
from ``arm_distance`` to ``max_distance`` of distance travelled in the state their vote decides
as learned. Short of the window the link fires only on strong evidence: the vote weighted by how
far each fired guard has gone towards its learned value after the boundary (half way or more
counts in full) must reach ``strong`` (0.9), with at least two guards fired, so a corridor
shorter than taught still turns where its features say, while a box ahead that pulls one guard
across its level does not. Reaching the window, a guard that fired on the way but is no longer
across its level starts over. At ``max_distance`` the link fires on distance alone
(:attr:`Trigger.DISTANCE`) if the guards have not (a ``stop`` state on time, at ``max_duration``:
:attr:`Trigger.TIME`). The state the run *started* in has the window (from the place its profile
found, :meth:`FsmRuntime.locate`) and fires on distance alone only ``LOCATE_SLACK`` of its mean
distance beyond it: where it was put down is an estimate; unless ``bound_started`` (the
distance chain, which has nothing else and takes the estimate as it is), or the link has no
guards (nothing would come to correct the estimate by waiting). Started
anywhere, a state with a profile is also credited with the distance and time the profile places
the robot at, so the final state ends at the target, not a whole episode on. The end is the
same: the end guards' vote within ``[end.arm, end.max]``, strong evidence before it, then
``end.lead`` metres more (how far the demonstrations went on after their guards had spoken);
else the distance at ``end.max`` (the mean, when there are no guards).

A state with a learned ``heading`` (a straight driven at a steady compass heading) is held at
that heading: :meth:`FsmRuntime.heading_setpoint` turns it into a yaw set point for
``move_forward`` (:mod:`sequencer.features.heading`).
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass, field
from functools import partial
from typing import Any

from transitions import Machine, State

from behaviors.registry import BehaviorSpec, get_behavior
from ima.errors import ImaError
from ima.geometry import wrap
from sequencer.features.candidates import is_candidate, is_relative, period_of
from sequencer.features.detectors import DIRECTIONS, FORMS, Detector, DetectorSpec
from sequencer.features.heading import heading_setpoint
from sequencer.fsm.events import Trigger
from sequencer.fsm.spec import FsmSpec, StateSpec, TransitionSpec

_STATE_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
WATCHDOG_FACTOR = 2.0  # "far beyond its longest demonstration"
WATCHDOG_SLACK_TIME = 5.0  # s, so a state demonstrated in a few seconds is not cut at once
WATCHDOG_SLACK_DISTANCE = 1.0  # m
STRONG_EVIDENCE = 0.9  # the strength-weighted vote that fires a link short of its window
STRONG_GUARDS = 2  # and how many of its guards must agree: one feature alone never overrides it
LOCATE_SLACK = 0.25  # of the mean distance: how far beyond the window a started state waits


@dataclass(frozen=True)
class Transition:
    """A state change (or, with an ending ``kind``, the route's end) and the evidence for it."""

    source: str
    dest: str
    boundary: int
    kind: Trigger
    time: float
    evidence: dict[str, Any]

    @property
    def ended(self) -> bool:
        return self.kind.ends


@dataclass(frozen=True)
class Failure:
    """The watchdog's report: the state outlived its demonstrations without its guard firing."""

    state: str
    reason: str
    time: float
    elapsed: float
    distance: float
    guards: dict[str, dict[str, Any]]

    def text(self) -> str:
        seen = ", ".join(
            f"{n}={g['value']:.4g} (level {g['level']:.4g}, fired={g['fired']})"
            for n, g in self.guards.items()
            if g["value"] is not None
        )
        return f"state {self.state}: {self.reason}; guards saw: {seen or 'nothing'}"


@dataclass
class _Link:
    """A boundary at run time: its spec, its trigger name and one detector per guard;
    ``armed`` once the distance in the state has reached the link's window."""

    spec: TransitionSpec
    trigger: str
    detectors: list[Detector] = field(default_factory=list)
    armed: bool = False


class _Model:
    """The object ``transitions`` decorates (``state``, ``trigger``); nothing else lives here."""

    state: str
    trigger: Callable[..., bool]  # added by ``transitions``' Machine


def _check_guard(g: DetectorSpec, where: str) -> None:
    if not is_candidate(g.feature):
        raise ImaError(
            f"{where}: unknown feature '{g.feature}'",
            key=where,
            hint="guards name registered candidates (sequencer.features.candidates)",
        )
    if g.form not in FORMS or g.direction not in DIRECTIONS:
        raise ImaError(
            f"{where}: unknown detector form '{g.form}' / direction '{g.direction}'",
            key=where,
            hint=f"forms: {', '.join(FORMS)}; directions: {', '.join(DIRECTIONS)}",
        )
    if not all(math.isfinite(x) for x in (g.level, g.before, g.after, g.tolerance, g.weight)):
        raise ImaError(f"{where}: guard numbers must be finite", key=where)


def bind_behaviors(spec: FsmSpec) -> dict[str, tuple[BehaviorSpec, Any]]:
    """Every state's behaviour from the registry with its typed parameters, the states' names,
    signatures and profiles checked on the way (a spec built in code has not been through the
    file reader).

    Args:
        spec: the FSM.

    Returns:
        State name -> (behaviour, parameters).

    Raises:
        ImaError: a state name that is not an identifier, an unknown behaviour or feature, a
            profile of the wrong length, a reference to a state that does not exist.
    """
    out: dict[str, tuple[BehaviorSpec, Any]] = {}
    names = [s.name for s in spec.states]
    for i, s in enumerate(spec.states):
        key = f"states[{i}]"
        if not _STATE_NAME.match(s.name):
            raise ImaError(
                f"state name {s.name!r} is not a plain identifier",
                key=f"{key}.name",
                hint="letters, digits and '_', not starting with a digit",
            )
        b = get_behavior(s.behavior.name, path=("states", i, "behavior", "name"))
        params = b.make_params(s.behavior.params, path=("states", i, "behavior", "params"))
        out[s.name] = (b, params)
        for f in s.signature:
            if not is_candidate(f):
                raise ImaError(f"{key}: unknown signature feature '{f}'", key=key)
        if s.profile is not None:
            for f, vs in s.profile.features.items():
                if not is_candidate(f) or len(vs) != len(s.profile.at):
                    raise ImaError(
                        f"{key}: profile feature '{f}' is unknown or has {len(vs)} values "
                        f"for {len(s.profile.at)} places",
                        key=f"{key}.profile",
                    )
    for ref in (spec.initial, spec.end.state, *spec.accepting):
        if ref not in names:
            raise ImaError(f"unknown state '{ref}'", hint=f"states: {', '.join(names)}")
    return out


def outlived(
    s: StateSpec,
    elapsed: float,
    travelled: float,
    factor: float,
    slack_time: float,
    slack_distance: float,
    by_distance: bool = True,
) -> str | None:
    """Why a state has outlived its demonstrations (the watchdog's words), or None.

    Args:
        s: the state.
        elapsed: seconds in it.
        travelled: metres driven in it.
        factor: how many times its longest demonstration it may last.
        slack_time: seconds added to the time limit.
        slack_distance: metres added to the distance limit.
        by_distance: whether distance bounds it too (a turn measured by its rotation: no).

    Returns:
        The reason, or None while the state is within its limits.
    """
    if elapsed > factor * s.duration["max"] + slack_time:
        return f"{elapsed:.1f} s in the state, demonstrated at most {s.duration['max']:.1f} s"
    if by_distance and travelled > factor * s.distance["max"] + slack_distance:
        return f"{travelled:.2f} m in the state, demonstrated at most {s.distance['max']:.2f} m"
    return None


def _wrapped(d: Any, period: float | None) -> Any:
    return d if period is None else wrap(d, period)


class FsmRuntime:
    """Run one learned FSM; feed it :meth:`update` once per feature sample."""

    def __init__(
        self,
        spec: FsmSpec,
        watchdog: float = WATCHDOG_FACTOR,
        slack_time: float = WATCHDOG_SLACK_TIME,
        slack_distance: float = WATCHDOG_SLACK_DISTANCE,
        bound_started: bool = False,
        strong: float = STRONG_EVIDENCE,
    ) -> None:
        if not watchdog > 0:
            raise ImaError(f"watchdog factor must be positive, got {watchdog}", key="watchdog")
        self.spec = spec
        self.watchdog = watchdog
        self.slack_time = slack_time
        self.slack_distance = slack_distance
        self.bound_started = bound_started
        if not 0.0 < strong <= 1.0:
            raise ImaError(f"strong evidence must be in (0, 1], got {strong}", key="strong")
        self.strong = strong
        self._entries: dict[int, float | None] = {}
        self._end_armed = False
        self._end_seen: float | None = None
        self._behaviors = bind_behaviors(spec)
        names = [s.name for s in spec.states]
        self._links: dict[str, list[_Link]] = {n: [] for n in names}
        transitions: list[dict[str, Any]] = []
        for i, t in enumerate(spec.transitions):
            if t.source not in names or t.dest not in names:
                raise ImaError(f"transitions[{i}] joins unknown states", key=f"transitions[{i}]")
            for j, g in enumerate(t.guards):
                _check_guard(g, f"transitions[{i}].guards[{j}]")
            link = _Link(t, f"boundary_{i}", [Detector(g) for g in t.guards])
            self._links[t.source].append(link)
            transitions.append(
                {
                    "trigger": link.trigger,
                    "source": t.source,
                    "dest": t.dest,
                    "conditions": [partial(self._vote_passes, link)],
                }
            )
        for j, g in enumerate(spec.end.guards):
            _check_guard(g, f"end.guards[{j}]")
        self._end = [Detector(g) for g in spec.end.guards]
        self._model = _Model()
        self.machine = Machine(
            model=self._model,
            states=[State(n, final=n in spec.accepting) for n in names],
            transitions=transitions,
            initial=spec.initial,
            auto_transitions=False,
            ignore_invalid_triggers=False,
            after_state_change=[self._entered],
        )
        self.time = 0.0
        self.distance = 0.0
        self.done: Transition | None = None
        self.failure: Failure | None = None
        self._features: Mapping[str, float] = {}
        self._pending_entry = True
        self._entry_time = 0.0
        self._entry_distance = 0.0
        self._bounded = bound_started  # entered by a transition: distance bounds its links
        self._credit = 0.0  # fraction of the started state already behind the robot
        self._forced: _Link | None = None
        self._scales = self._signature_scales()

    # --- what the sequencer reads -----------------------------------------------------------
    @property
    def state(self) -> str:
        return self._model.state

    @property
    def finished(self) -> bool:
        return self.done is not None or self.failure is not None

    @property
    def behavior(self) -> tuple[str, dict[str, Any]]:
        """The current state's behaviour: its registry name and its parameters as in the file."""
        s = self.spec.state(self.state)
        return s.behavior.name, dict(s.behavior.params)

    @property
    def behavior_step(self) -> tuple[BehaviorSpec, Any]:
        """The current state's behaviour from the registry and its typed parameters."""
        return self._behaviors[self.state]

    @property
    def elapsed(self) -> tuple[float, float]:
        """Time (s) and distance (m) since the current state was entered."""
        return self.time - self._entry_time, self.distance - self._entry_distance

    # --- starting ---------------------------------------------------------------------------
    def start(self, state: str | None = None, progress: float = 0.0) -> None:
        """(Re)start in ``state`` (the initial state by default); the next sample is its entry.
        ``progress``: the fraction of the state already behind the robot (see :meth:`locate`)."""
        state = state or self.spec.initial
        if not 0.0 <= progress <= 1.0:
            raise ImaError(f"progress must be in [0, 1], got {progress}", key="progress")
        if state not in self._links:
            raise ImaError(
                f"no state '{state}' in the FSM",
                key="start",
                hint=f"states: {', '.join(self._links)}",
            )
        self.machine.set_state(state, model=self._model)
        self.done = None
        self.failure = None
        self._pending_entry = True
        self._bounded = self.bound_started
        self._credit = progress

    def heading_setpoint(self, yaw: float | None, compass_deg: float | None) -> float | None:
        """The yaw to hold in the current state (its learned compass heading seen from the
        current ``yaw`` and compass reading), or None when it has none or a sensor is missing."""
        h = self.spec.state(self.state).heading
        if h is None or yaw is None or compass_deg is None:
            return None
        if not (math.isfinite(yaw) and math.isfinite(compass_deg)):
            return None
        return heading_setpoint(yaw, compass_deg, h["compass"])

    def _distance(self, features: Mapping[str, float], learned: Mapping[str, float]) -> float:
        """RMS distance of the live features from learned values, each feature scaled by its
        spread across the states' signatures (relative features and those missing live are
        left out); inf when nothing is comparable."""
        total, n = 0.0, 0
        for f, mean in learned.items():
            scale = self._scales.get(f)
            x = features.get(f)
            if scale is None or x is None or not math.isfinite(x):
                continue
            total += (_wrapped(float(x) - mean, period_of(f)) / scale) ** 2
            n += 1
        return math.sqrt(total / n) if n else math.inf

    def _placed(self, features: Mapping[str, float]) -> dict[str, tuple[float, float]]:
        """Per state, (distance, fraction): the closest point of its profile, or its signature
        at fraction 0 when it has no profile (or none of the profile's features is comparable)."""
        out: dict[str, tuple[float, float]] = {}
        for s in self.spec.states:
            best = (math.inf, 0.0)
            if s.profile is not None:
                fs = s.profile.features
                points = [
                    (self._distance(features, {f: vs[i] for f, vs in fs.items()}), a)
                    for i, a in enumerate(s.profile.at)
                ]
                best = min(points, key=lambda p: p[0])
            if not math.isfinite(best[0]):
                best = (self._distance(features, s.signature), 0.0)
            out[s.name] = best
        return out

    def match_distances(self, features: Mapping[str, float]) -> dict[str, float]:
        """Per state, how far the live features are from it: from the closest point of its
        profile, or from its signature when it has none."""
        return {name: d for name, (d, _) in self._placed(features).items()}

    def locate(
        self, features: Mapping[str, float], among: Collection[str] | None = None
    ) -> tuple[str, float]:
        """Where on the route ``features`` were seen: the best-matching state (of ``among``,
        every state by default) and the fraction of it behind the robot (the first candidate
        at 0 when no learned feature is live)."""
        placed = self._placed(features)
        names = [s.name for s in self.spec.states if among is None or s.name in among]
        if not names:
            raise ImaError(f"no such state among {sorted(among or ())}", key="start")
        best = min(names, key=lambda n: placed[n][0])
        if not math.isfinite(placed[best][0]):
            return (self.spec.initial if among is None else names[0]), 0.0
        return best, placed[best][1]

    def start_anywhere(self, features: Mapping[str, float]) -> str:
        """The state whose learned profile or signature matches ``features`` best."""
        return self.locate(features)[0]

    def _signature_scales(self) -> dict[str, float]:
        values: dict[str, list[float]] = {}
        for s in self.spec.states:
            for f, v in s.signature.items():
                if not is_relative(f):
                    values.setdefault(f, []).append(v)
        scales = {}
        for f, vs in values.items():
            if len(vs) < 2:
                continue
            p = period_of(f)
            ref = vs[0]
            d = [_wrapped(v - ref, p) for v in vs]
            m = sum(d) / len(d)
            sd = math.sqrt(sum((x - m) ** 2 for x in d) / len(d))
            if sd > 1e-9 * max(1.0, abs(ref)):
                scales[f] = sd
        return scales

    # --- running ----------------------------------------------------------------------------
    def update(
        self, features: Mapping[str, float], distance: float, time: float
    ) -> Transition | None:
        """One feature sample: ``distance`` is the path length travelled so far (odometry),
        ``time`` the graph clock. Returns the transition (or the end) it fired, else None;
        after the end or a failure it does nothing."""
        if self.finished:
            return None
        self._features = features
        self.time = float(time)
        self.distance = float(distance)
        if self._pending_entry:
            self._enter()
            return None
        _, travelled = self.elapsed
        for link in self._links[self.state]:
            if not link.armed and travelled >= link.spec.arm_distance:
                link.armed = True  # near the place: what fired on the way and passed starts over
                self._refresh(link.detectors)
            for det in link.detectors:
                det.update(self._value(det.spec.feature))
        if self.state == self.spec.end.state:
            if not self._end_armed and travelled >= (self.spec.end.arm_distance or 0.0):
                self._end_armed = True
                self._refresh(self._end)
            for det in self._end:
                det.update(self._value(det.spec.feature))
        source = self.state
        spent, _ = self.elapsed
        located = 0.0 if self._bounded else LOCATE_SLACK * self.spec.state(source).distance["mean"]
        for link in self._links[source]:
            most, longest = link.spec.max_distance, link.spec.max_duration
            by_time = self._bounded and longest is not None and spent >= longest
            slack = located if link.detectors else 0.0
            longest_seen = self.spec.state(source).distance["max"]
            forced = (
                by_time
                or (most is not None and travelled >= most + slack)
                or (travelled >= longest_seen and _witnessed(link.detectors, link.spec.agree))
                or (travelled >= longest_seen and _blind(link.detectors))
            )
            ev = self._evidence(link.detectors, link.spec.vote, source, link.spec.agree)
            early = not link.armed
            if early:
                ev["strength"] = round(_strong_score(link.detectors), 6)
                ev["arm_distance"] = link.spec.arm_distance
            self._forced = link if forced else None
            try:
                fired = self._model.trigger(link.trigger)
            finally:
                self._forced = None
            if fired:
                if forced and ev["score"] < link.spec.vote - 1e-9:
                    if by_time:
                        ev["max_duration"] = longest
                        kind = Trigger.TIME
                    else:
                        ev["max_distance"] = most
                        kind = Trigger.DISTANCE
                else:
                    kind = Trigger.GUARDS
                return Transition(source, link.spec.dest, link.spec.boundary, kind, self.time, ev)
        if source == self.spec.end.state:
            ended = self._check_end(source)
            if ended is not None:
                self.done = ended
                return ended
        self._check_watchdog()
        return None

    def _value(self, name: str) -> float:
        x = self._features.get(name)
        return math.nan if x is None else float(x)

    def _vote_passes(self, link: _Link) -> bool:
        if link is self._forced:
            return True
        if not link.armed:  # short of the window: only strong evidence
            return bool(link.detectors) and _strong_score(link.detectors) >= self.strong - 1e-9
        return _score(link.detectors, link.spec.agree) >= link.spec.vote - 1e-9

    def _refresh(self, dets: list[Detector]) -> None:
        """Detectors that fired on the way but are no longer across their level start over, so
        what passed (a box ahead, a person) does not carry into the window."""
        for det in dets:
            if det.fired and not _across(det):
                entry = self._entries.get(id(det))
                det.reset(entry if det.spec.form == "change" else None)

    def _entered(self) -> None:  # transitions' after_state_change: a new state begins
        self._credit = 0.0
        self._enter()
        self._bounded = True

    def _enter(self) -> None:
        self._pending_entry = False
        s = self.spec.state(self.state)
        self._entry_time = self.time - self._credit * s.duration["mean"]
        self._entry_distance = self.distance - self._credit * s.distance["mean"]
        self._credit = 0.0
        for link in self._links[self.state]:
            link.armed = False
        self._end_armed = False
        self._end_seen = None
        dets = [d for link in self._links[self.state] for d in link.detectors]
        if self.state == self.spec.end.state:
            dets += self._end
        for det in dets:
            entry = self._value(det.spec.feature)
            ok = det.spec.form == "change" and math.isfinite(entry)
            det.reset(entry if ok else None)
            self._entries[id(det)] = entry if ok else None

    def _check_end(self, source: str) -> Transition | None:
        spec = self.spec.end
        _, travelled = self.elapsed
        most = spec.max_distance
        if most is None:
            most = spec.distance_mean + spec.distance_tolerance
        if self._end_seen is None and self._end:
            if self._end_armed and _score(self._end, spec.agree) >= spec.vote - 1e-9:
                self._end_seen = travelled
            elif not self._end_armed and _strong_score(self._end) >= self.strong - 1e-9:
                self._end_seen = travelled  # before the window, on strong evidence
        if self._end_seen is not None and travelled >= self._end_seen + spec.lead - 1e-9:
            kind = Trigger.END_GUARDS  # announced, and the demonstrations' lead driven
        elif not self._end and travelled >= spec.distance_mean:
            kind = Trigger.END_DISTANCE
        elif self._end and travelled >= most:
            kind = Trigger.END_DISTANCE  # the guards were silent: the demonstrations' distance
        elif (
            self._end
            and travelled >= spec.distance_mean + spec.distance_tolerance
            and _witnessed(self._end, spec.agree)
        ):
            kind = Trigger.END_DISTANCE  # past the demonstrations with witnesses, short of weight
        else:
            return None
        ev = self._evidence(self._end, spec.vote, source, spec.agree)
        ev["distance_mean"] = spec.distance_mean
        ev["distance_tolerance"] = spec.distance_tolerance
        if self._end:
            ev["strength"] = round(_strong_score(self._end), 6)
            if self._end_seen is not None:
                ev["announced_at"] = round(self._end_seen, 4)
                ev["lead"] = spec.lead
        return Transition(source, source, 0, kind, self.time, ev)

    def _check_watchdog(self) -> None:
        s = self.spec.state(self.state)
        dt, dd = self.elapsed
        reason = outlived(s, dt, dd, self.watchdog, self.slack_time, self.slack_distance)
        if reason is None:
            return
        dets = [d for link in self._links[self.state] for d in link.detectors]
        if self.state == self.spec.end.state:
            dets += self._end
        self.failure = Failure(
            self.state, reason + " without its guards firing", self.time, dt, dd, _guards(dets)
        )

    def _evidence(
        self, dets: list[Detector], vote: float, state: str, agree: int = 1
    ) -> dict[str, Any]:
        dt, dd = self.elapsed
        return {
            "state": state,
            "score": round(_score(dets), 6),  # the weighted vote, however many agree
            "vote": vote,
            "agree": agree,
            "elapsed": round(dt, 4),
            "distance": round(dd, 4),
            "guards": _guards(dets),
        }


def _past(det: Detector) -> float:
    """How far the detector's smoothed value is beyond its level, in the learned direction."""
    s = det.spec
    if det.value is None:
        return -math.inf
    d = _wrapped(det.value - s.level, s.period) if s.form == "level" else det.value - s.level
    return d if s.direction == "rising" else -d


def _across(det: Detector) -> bool:
    return _past(det) >= 0.0


def _strength(det: Detector) -> float:
    """0..1: a fired detector's value half way or more from its level to the learned value
    after the boundary counts 1, one just across its level about 0."""
    if not det.fired:
        return 0.0
    s = det.spec
    reach = abs(_wrapped(s.after - s.level, s.period) if s.form == "level" else s.after - s.level)
    return float(min(1.0, max(0.0, _past(det) / max(0.5 * reach, 1e-12))))


def _strong_score(dets: list[Detector]) -> float:
    """The vote weighted by each fired guard's strength (:func:`_strength`); 0 unless at least
    :data:`STRONG_GUARDS` guards have fired (one feature met in the wrong place, a box ahead,
    never outweighs the distance)."""
    total = sum(d.spec.weight for d in dets)
    if total <= 0 or sum(d.fired for d in dets) < STRONG_GUARDS:
        return 0.0
    return sum(d.spec.weight * _strength(d) for d in dets) / total


def _witnessed(dets: list[Detector], agree: int) -> bool:
    """Whether ``agree`` guards (at least one) have fired and still see it, whatever their
    weight: past the demonstrated distance that is enough. Far beyond it, a heavy guard that a
    changed place never shows would otherwise hold the robot to the window's end; one that
    fired on a passer-by and fell back is no witness."""
    seeing = sum(d.fired and _across(d) for d in dets)
    return bool(dets) and seeing >= max(1, min(agree, len(dets)))


def _blind(dets: list[Detector]) -> bool:
    """Whether none of the guards has even seen its ``before`` side: here they cannot fire, so
    past the longest demonstration the distance decides rather than the window's end."""
    return bool(dets) and not any(d.armed or d.fired for d in dets)


def _score(dets: list[Detector], agree: int = 1) -> float:
    """The weighted vote of the fired guards, as a share of all the guards' weight; 0 while
    fewer than ``agree`` have fired (of a link with that many guards), so one sensor that a
    passer-by fools never decides alone, however heavy its weight."""
    total = sum(d.spec.weight for d in dets)
    if total <= 0 or sum(d.fired for d in dets) < min(agree, len(dets)):
        return 0.0
    return sum(d.spec.weight for d in dets if d.fired) / total


def _guards(dets: list[Detector]) -> dict[str, dict[str, Any]]:
    return {
        d.spec.feature: {
            "form": d.spec.form,
            "level": d.spec.level,
            "direction": d.spec.direction,
            "value": None if d.value is None else round(float(d.value), 6),
            "fired": bool(d.fired),
            "weight": d.spec.weight,
        }
        for d in dets
    }


__all__ = ["Failure", "FsmRuntime", "Transition", "bind_behaviors", "outlived"]
