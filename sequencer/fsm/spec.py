"""The FSM file: the learned chain as data (``ima_fsm: 1``, YAML), and its validating reader.

The types here are the schema; :mod:`sequencer.fsm.writer` writes a spec back out as a file.

Schema, version 1 (every key required unless marked optional; no other keys allowed)::

    ima_fsm: 1
    world: <str>                  # world the route was taught in
    route: <str>
    tau: <float > 0>              # sample period, s (smoothing and confirm count in samples)
    initial: <state name>         # q0; the sequencer may also start anywhere by signature
    accepting: [<state name>, ...]  # F
    states:                       # Q, in route order
      - name: <str>
        behavior: {name: <behaviour in behaviors.registry>, params: {<param>: <value>}}
        duration: {mean: <s>, max: <s>, std: <s, optional>}
        distance: {mean: <m>, max: <m>, std: <m, optional>}
        signature: {<candidate feature>: <mean value over the episode>}
        heading: {compass: <deg [0, 360)>, spread: <deg >= 0>}   # optional: heading to hold
        rotation: {mean: <rad>, std: <rad >= 0>}   # optional: the yaw turned over the episode
        profile: {at: [<fraction of the episode, ascending in [0, 1]>, ...],   # optional
                  features: {<candidate feature>: [<value at each fraction>, ...]},
                  spread: {<feature>: [<s.d. across trials at each fraction>, ...]},  # optional
                  heading: [<rad, route frame, at each fraction>, ...]}               # optional
    transitions:                  # delta: one per boundary
      - {source: <state>, dest: <state>, boundary: <int >= 1>, vote: <(0, 1]>, guards: [<guard>],
         agree: <int >= 1, optional, 1>, arm_distance: <m >= 0, optional>,
         max_distance: <m > 0, optional>, max_duration: <s > 0, optional>}
    end: {state: <state>, guards: [<guard>], vote: <(0, 1], optional, 0.5>, lead: <m, optional>,
          agree: <int >= 1, optional, 1>,
          distance: {mean: <m>, tolerance: <m>, arm: <m, optional>, max: <m, optional>}}

    guard: {feature: <candidate feature>, form: level|change, level: <float>,
            direction: rising|falling, before: <float>, after: <float>, tolerance: <float >= 0>,
            smoothing: <int >= 1>, confirm: <int >= 1>, weight: <float >= 0>}

``agree``: how many guards must have fired for the vote to count (of a link with that many
guards), so that one heavily weighted feature a passer-by fools does not decide alone.
``arm_distance``: the guards are fed only once the robot has travelled that far in the source
state (when it was entered by a transition); ``max_distance``: the transition fires on distance
alone if its guards have not fired by then; ``max_duration``: likewise on time (a ``stop``
state, where the robot stands and no distance accrues). ``profile``: the features along the
episode, with which starting anywhere finds both the state and how far along it the robot is
(without it, the signature gives the state alone); its ``spread`` (how far the trials stray
from the exemplar there) and ``heading`` (the yaw the trials held there, relative to the
route's first leg) are what the filter sequencer (:mod:`sequencer.fsm.filter`) weighs the live
features and yaw by; ``rotation`` is how far a turn turned. ``end``: the route ends ``lead``
metres after the end guards' vote reaches ``vote`` with the distance in the final state within
``[arm, max]`` (before ``arm``, on strong evidence only), else at ``max`` on distance (without
guards: at ``mean``; without ``arm``/``max``: from the start of the state to ``mean +
tolerance``). See
:mod:`sequencer.fsm.runtime`.

Names are looked up in registries, never imported: a behaviour must be in
``behaviors.registry.BEHAVIORS`` (its params are checked by its parameter class), a feature in the
candidate registry. Errors name the file, the line and the dotted key.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from itertools import pairwise
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field

from behaviors.registry import BEHAVIORS, Builtin, get_behavior
from ima.config import KeyPath, Located, read_yaml, validate
from ima.config.types import (
    Distance,
    Fraction,
    NonNegative,
    PositiveCount,
    PositiveDistance,
    PositiveSeconds,
)
from sequencer.features.candidates import is_candidate, period_of
from sequencer.features.detectors import DetectorSpec

VERSION = 1
GUARD_KEYS = (
    "feature",
    "form",
    "level",
    "direction",
    "before",
    "after",
    "tolerance",
    "smoothing",
    "confirm",
    "weight",
)


@dataclass(frozen=True)
class BehaviorRef:
    name: str
    params: dict[str, Any]


@dataclass(frozen=True)
class StateSpec:
    name: str
    behavior: BehaviorRef
    duration: dict[str, float]
    distance: dict[str, float]
    signature: dict[str, float]
    heading: dict[str, float] | None = None
    profile: ProfileSpec | None = None
    rotation: dict[str, float] | None = None


@dataclass(frozen=True)
class ProfileSpec:
    at: tuple[float, ...]
    features: dict[str, tuple[float, ...]]
    spread: dict[str, tuple[float, ...]] = field(default_factory=dict)
    heading: tuple[float, ...] | None = None


@dataclass(frozen=True)
class TransitionSpec:
    source: str
    dest: str
    boundary: int
    vote: float
    guards: tuple[DetectorSpec, ...]
    arm_distance: float = 0.0
    max_distance: float | None = None
    max_duration: float | None = None
    agree: int = 1


@dataclass(frozen=True)
class EndSpec:
    state: str
    guards: tuple[DetectorSpec, ...]
    distance_mean: float
    distance_tolerance: float
    vote: float = 0.5
    arm_distance: float | None = None
    max_distance: float | None = None
    lead: float = 0.0
    agree: int = 1


@dataclass(frozen=True)
class FsmSpec:
    world: str
    route: str
    tau: float
    initial: str
    accepting: tuple[str, ...]
    states: tuple[StateSpec, ...]
    transitions: tuple[TransitionSpec, ...]
    end: EndSpec
    version: int = VERSION

    def state(self, name: str) -> StateSpec:
        return next(s for s in self.states if s.name == name)


# --- reading ---------------------------------------------------------------------------------
# The file's shape, declared once and checked by the config layer; what spans the document
# (names that must be registered, states that must exist, a route that must end) after it.


@dataclass
class _Guard:
    feature: str
    form: Literal["level", "change"]
    level: float
    direction: Literal["rising", "falling"]
    before: float
    after: float
    tolerance: NonNegative
    smoothing: PositiveCount
    confirm: PositiveCount
    weight: NonNegative


@dataclass
class _Stats:
    mean: NonNegative
    max: NonNegative
    std: NonNegative | None = None


@dataclass
class _Behavior:
    name: str
    params: dict[str, Any] | None = None


@dataclass
class _Heading:
    compass: Annotated[float, Field(ge=0.0, le=360.0)]
    spread: NonNegative


@dataclass
class _Profile:
    at: Annotated[list[Fraction], Field(min_length=1)]
    features: Annotated[dict[str, Annotated[list[float], Field(min_length=1)]], Field(min_length=1)]
    spread: dict[str, list[NonNegative]] | None = None
    heading: list[float] | None = None


@dataclass
class _Rotation:
    mean: float
    std: NonNegative


@dataclass
class _State:
    name: str
    behavior: _Behavior
    duration: _Stats
    distance: _Stats
    signature: dict[str, float] | None
    heading: _Heading | None = None
    profile: _Profile | None = None
    rotation: _Rotation | None = None


@dataclass
class _Transition:
    source: str
    dest: str
    boundary: PositiveCount
    vote: Annotated[float, Field(gt=0.0, le=1.0)]
    guards: list[_Guard]
    arm_distance: Distance = 0.0
    max_distance: PositiveDistance | None = None
    max_duration: PositiveSeconds | None = None
    agree: PositiveCount = 1


@dataclass
class _EndDistance:
    mean: Distance
    tolerance: Distance
    arm: Distance | None = None
    max: PositiveDistance | None = None


@dataclass
class _End:
    state: str
    guards: list[_Guard]
    distance: _EndDistance
    vote: Annotated[float, Field(gt=0.0, le=1.0)] = 0.5
    lead: Distance = 0.0
    agree: PositiveCount = 1


@dataclass
class FsmFile:
    """An FSM file as written (the schema in the module doc)."""

    ima_fsm: int
    world: str
    route: str
    tau: PositiveSeconds
    initial: str
    accepting: Annotated[list[str], Field(min_length=1)]
    states: Annotated[list[_State], Field(min_length=1)]
    transitions: list[_Transition]
    end: _End


def parse_fsm(text: str, file: str | Path | None = None) -> FsmSpec:
    """Validate FSM file text; every problem is an :class:`ImaError` with file, line and key."""
    return _build(read_yaml(text, file, what="FSM file"))


def read_fsm(path: str | Path) -> FsmSpec:
    """Read and validate an FSM file."""
    return _build(read_yaml(Path(path), what="FSM file"))


def _build(doc: Located) -> FsmSpec:
    if not isinstance(doc.value, dict):
        raise doc.error("an FSM file is a mapping (ima_fsm: 1, states: ..., ...)", ())
    if doc.value.get("ima_fsm") != VERSION:
        raise doc.error(
            f"unsupported FSM file version {doc.value.get('ima_fsm')!r}",
            ("ima_fsm",),
            hint=f"this reader knows version {VERSION}",
        )
    raw = validate(FsmFile, doc.value, doc)
    states = tuple(_state(doc, s, ("states", i)) for i, s in enumerate(raw.states))
    names = [s.name for s in states]
    for i, n in enumerate(names):
        if names.index(n) != i:
            raise doc.error(f"state '{n}' is defined twice", ("states", i, "name"))

    def ref(name: str, path: KeyPath) -> str:
        if name not in names:
            raise doc.error(f"unknown state '{name}'", path, hint=f"states: {', '.join(names)}")
        return name

    transitions = []
    for i, tr in enumerate(raw.transitions):
        path: KeyPath = ("transitions", i)
        if tr.agree > max(1, len(tr.guards)):
            raise doc.error(
                f"agree {tr.agree} is more than the transition's {len(tr.guards)} guard(s)",
                (*path, "agree"),
                hint="agree counts how many of the guards must have fired",
            )
        if tr.max_distance is not None and tr.max_distance <= tr.arm_distance:
            raise doc.error(
                f"max_distance {tr.max_distance} is not beyond arm_distance {tr.arm_distance}",
                (*path, "max_distance"),
                hint="the guards need some distance in which to fire",
            )
        transitions.append(
            TransitionSpec(
                ref(tr.source, (*path, "source")),
                ref(tr.dest, (*path, "dest")),
                tr.boundary,
                tr.vote,
                _guards(doc, tr.guards, (*path, "guards")),
                tr.arm_distance,
                tr.max_distance,
                tr.max_duration,
                tr.agree,
            )
        )
    spec = FsmSpec(
        world=raw.world,
        route=raw.route,
        tau=raw.tau,
        initial=ref(raw.initial, ("initial",)),
        accepting=tuple(ref(a, ("accepting", i)) for i, a in enumerate(raw.accepting)),
        states=states,
        transitions=tuple(transitions),
        end=EndSpec(
            ref(raw.end.state, ("end", "state")),
            _guards(doc, raw.end.guards, ("end", "guards")),
            raw.end.distance.mean,
            raw.end.distance.tolerance,
            raw.end.vote,
            raw.end.distance.arm,
            raw.end.distance.max,
            raw.end.lead,
            raw.end.agree,
        ),
    )
    d = raw.end.distance
    if d.arm is not None and d.max is not None and d.max <= d.arm:
        raise doc.error(
            f"end distance max {d.max} is not beyond arm {d.arm}", ("end", "distance", "max")
        )
    _check_route_ends(doc, spec)
    return spec


def distance_chain(spec: FsmSpec) -> FsmSpec:
    """The same machine with every guard taken out: each transition fires once the robot has
    travelled the mean distance demonstrated in its source state (a ``stop`` state: stood its
    mean duration), and the route ends at the final state's mean distance. The ablation that
    says what the learned features add to dead reckoning along the same chain of behaviours."""
    transitions = []
    for t in spec.transitions:
        source = spec.state(t.source)
        standing = source.behavior.name == Builtin.STOP
        transitions.append(
            replace(
                t,
                guards=(),
                arm_distance=0.0,
                max_distance=None if standing else max(source.distance["mean"], 1e-3),
                max_duration=max(source.duration["mean"], 1e-3) if standing else None,
            )
        )
    end = replace(spec.end, guards=(), arm_distance=None, max_distance=None)
    return replace(spec, transitions=tuple(transitions), end=end)


def _check_route_ends(doc: Located, spec: FsmSpec) -> None:
    """The end state is reachable from the initial state, and from every state the robot can
    get to: a machine that could loop for ever, or never start its last leg, is refused."""
    after: dict[str, set[str]] = {s.name: set() for s in spec.states}
    for tr in spec.transitions:
        after[tr.source].add(tr.dest)
    reachable = _closure(spec.initial, after)
    if spec.end.state not in reachable:
        raise doc.error(
            f"the end state '{spec.end.state}' cannot be reached from the initial state "
            f"'{spec.initial}'",
            ("end", "state"),
            hint="every leg of the route needs a transition into the next one",
        )
    for name in sorted(reachable):
        if spec.end.state not in _closure(name, after):
            index = next(i for i, s in enumerate(spec.states) if s.name == name)
            raise doc.error(
                f"state '{name}' has no way on to the end state '{spec.end.state}'",
                ("states", index, "name"),
                hint="a cycle of transitions with no way out would loop until the time limit",
            )


def _closure(start: str, after: dict[str, set[str]]) -> set[str]:
    seen, todo = {start}, [start]
    while todo:
        for nxt in after[todo.pop()]:
            if nxt not in seen:
                seen.add(nxt)
                todo.append(nxt)
    return seen


def _feature(doc: Located, name: str, path: KeyPath) -> str:
    if not is_candidate(name):
        raise doc.error(
            f"unknown feature '{name}'",
            path,
            hint="features must be registered candidates (sequencer.features.candidates)",
        )
    return name


def _guards(doc: Located, guards: list[_Guard], path: KeyPath) -> tuple[DetectorSpec, ...]:
    return tuple(
        DetectorSpec(
            feature=_feature(doc, g.feature, (*path, i, "feature")),
            form=g.form,
            direction=g.direction,
            level=g.level,
            before=g.before,
            after=g.after,
            tolerance=g.tolerance,
            smoothing=g.smoothing,
            confirm=g.confirm,
            weight=g.weight,
            period=period_of(g.feature),
        )
        for i, g in enumerate(guards)
    )


def _stats(s: _Stats) -> dict[str, float]:
    out = {"mean": s.mean, "max": s.max}
    if s.std is not None:
        out["std"] = s.std
    return out


def _state(doc: Located, s: _State, path: KeyPath) -> StateSpec:
    spec = get_behavior(s.behavior.name, doc=doc, path=(*path, "behavior", "name"))
    params = dict(s.behavior.params or {})
    spec.make_params(params, doc, (*path, "behavior", "params"))
    signature = {
        _feature(doc, f, (*path, "signature", f)): v for f, v in (s.signature or {}).items()
    }
    heading = None
    if s.heading is not None:
        heading = {"compass": s.heading.compass, "spread": s.heading.spread}
    profile = None
    if s.profile is not None:
        profile = _profile(doc, s.profile, (*path, "profile"))
    return StateSpec(
        s.name,
        BehaviorRef(s.behavior.name, params),
        _stats(s.duration),
        _stats(s.distance),
        signature,
        heading,
        profile,
        None if s.rotation is None else {"mean": s.rotation.mean, "std": s.rotation.std},
    )


def _profile(doc: Located, p: _Profile, path: KeyPath) -> ProfileSpec:
    at = tuple(p.at)
    if any(b <= a for a, b in pairwise(at)):
        raise doc.error("fractions must be strictly ascending", (*path, "at"))
    out = {}
    for f, values in p.features.items():
        where = (*path, "features", f)
        name = _feature(doc, f, where)
        if len(values) != len(at):
            raise doc.error(f"{len(values)} values for {len(at)} fractions in 'at'", where)
        out[name] = tuple(values)
    spread = {}
    for f, values in (p.spread or {}).items():
        where = (*path, "spread", f)
        if f not in out:
            raise doc.error(f"a spread for '{f}', which the profile's features do not have", where)
        if len(values) != len(at):
            raise doc.error(f"{len(values)} values for {len(at)} fractions in 'at'", where)
        spread[f] = tuple(values)
    heading = None
    if p.heading is not None:
        if len(p.heading) != len(at):
            raise doc.error(
                f"{len(p.heading)} headings for {len(at)} fractions in 'at'", (*path, "heading")
            )
        heading = tuple(p.heading)
    return ProfileSpec(at, out, spread, heading)


__all__ = [
    "BEHAVIORS",
    "BehaviorRef",
    "EndSpec",
    "FsmFile",
    "FsmSpec",
    "ProfileSpec",
    "StateSpec",
    "TransitionSpec",
    "distance_chain",
    "parse_fsm",
    "read_fsm",
]
