"""The FSM file: the learned chain as data (``ima_fsm: 1``, YAML), and its validating reader.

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
        profile: {at: [<fraction of the episode, ascending in [0, 1]>, ...],   # optional
                  features: {<candidate feature>: [<value at each fraction>, ...]}}
    transitions:                  # delta: one per boundary
      - {source: <state>, dest: <state>, boundary: <int >= 1>, vote: <(0, 1]>, guards: [<guard>],
         arm_distance: <m >= 0, optional>, max_distance: <m > 0, optional>}
    end: {state: <state>, guards: [<guard>], distance: {mean: <m>, tolerance: <m>}}

    guard: {feature: <candidate feature>, form: level|change, level: <float>,
            direction: rising|falling, before: <float>, after: <float>, tolerance: <float >= 0>,
            smoothing: <int >= 1>, confirm: <int >= 1>, weight: <float >= 0>}

``arm_distance``: the guards are fed only once the robot has travelled that far in the source
state (when it was entered by a transition); ``max_distance``: the transition fires on distance
alone if its guards have not fired by then. ``profile``: the features along the episode, with
which starting anywhere finds both the state and how far along it the robot is (without it, the
signature gives the state alone). See :mod:`sequencer.fsm.runtime`.

Names are looked up in registries, never imported: a behaviour must be in
``behaviors.registry.BEHAVIORS`` (its params are checked by its parameter class), a feature in the
candidate registry. Errors name the file, the line and the dotted key.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from itertools import pairwise
from pathlib import Path
from typing import Any

import yaml

from behaviors.registry import BEHAVIORS, get_behavior
from ima.errors import ImaError
from sequencer.features.candidates import is_candidate, period_of
from sequencer.features.detectors import DIRECTIONS, FORMS, DetectorSpec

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


@dataclass(frozen=True)
class ProfileSpec:
    at: tuple[float, ...]
    features: dict[str, tuple[float, ...]]


@dataclass(frozen=True)
class TransitionSpec:
    source: str
    dest: str
    boundary: int
    vote: float
    guards: tuple[DetectorSpec, ...]
    arm_distance: float = 0.0
    max_distance: float | None = None


@dataclass(frozen=True)
class EndSpec:
    state: str
    guards: tuple[DetectorSpec, ...]
    distance_mean: float
    distance_tolerance: float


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


class _Doc:
    """The parsed data with the line of every dotted key, for errors that point at the file."""

    def __init__(self, text: str, file: str | None) -> None:
        self.file = file
        self.lines: dict[str, int] = {}
        try:
            loader = yaml.SafeLoader(text)
            try:
                node = loader.get_single_node()
                self.data = loader.construct_document(node) if node is not None else None
            finally:
                loader.dispose()
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            raise ImaError(
                f"not valid YAML: {getattr(exc, 'problem', exc)}",
                file=file,
                line=mark.line + 1 if mark else None,
            ) from None
        if node is not None:
            self._index(node, "")

    def _index(self, node: yaml.Node, path: str) -> None:
        self.lines[path] = node.start_mark.line + 1
        if isinstance(node, yaml.MappingNode):
            for k, v in node.value:
                key = f"{path}.{k.value}" if path else str(k.value)
                self._index(v, key)
                self.lines[key] = k.start_mark.line + 1
        elif isinstance(node, yaml.SequenceNode):
            for i, v in enumerate(node.value):
                self._index(v, f"{path}[{i}]")

    def error(self, key: str, what: str, hint: str | None = None) -> ImaError:
        probe = key
        while probe and probe not in self.lines:
            probe = probe.rsplit(".", 1)[0] if "." in probe else ""
        return ImaError(
            what, file=self.file, line=self.lines.get(probe), key=key or None, hint=hint
        )


def _mapping(
    doc: _Doc, value: Any, key: str, required: tuple[str, ...], optional: tuple[str, ...] = ()
) -> Mapping[str, Any]:
    if not isinstance(value, dict):
        raise doc.error(key, f"expected a mapping, got {type(value).__name__}")
    for k in value:
        if k not in required and k not in optional:
            raise doc.error(
                f"{key}.{k}" if key else str(k),
                f"unknown key '{k}'",
                hint=f"allowed: {', '.join(required + optional)}",
            )
    for k in required:
        if k not in value:
            raise doc.error(key, f"missing key '{k}'")
    return value


def _number(
    doc: _Doc,
    value: Any,
    key: str,
    lo: float = -math.inf,
    hi: float = math.inf,
    open_lo: bool = False,
) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise doc.error(key, f"expected a finite number, got {value!r}")
    if value < lo or value > hi or (open_lo and value == lo):
        raise doc.error(key, f"{value!r} is out of range", hint=f"allowed: {lo}..{hi}")
    return float(value)


def _integer(doc: _Doc, value: Any, key: str, lo: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < lo:
        raise doc.error(key, f"expected an integer >= {lo}, got {value!r}")
    return int(value)


def _text(doc: _Doc, value: Any, key: str) -> str:
    if not isinstance(value, str):
        raise doc.error(key, f"expected a string, got {value!r}")
    return value


def _feature(doc: _Doc, value: Any, key: str) -> str:
    name = _text(doc, value, key)
    if not is_candidate(name):
        raise doc.error(
            key,
            f"unknown feature '{name}'",
            hint="features must be registered candidates (sequencer.features.candidates)",
        )
    return name


def _guards(doc: _Doc, value: Any, key: str) -> tuple[DetectorSpec, ...]:
    if not isinstance(value, list):
        raise doc.error(key, "expected a list of guards")
    out = []
    for i, g in enumerate(value):
        k = f"{key}[{i}]"
        g = _mapping(doc, g, k, GUARD_KEYS)
        feature = _feature(doc, g["feature"], f"{k}.feature")
        form = _text(doc, g["form"], f"{k}.form")
        if form not in FORMS:
            raise doc.error(f"{k}.form", f"unknown form '{form}'", hint=f"use {' or '.join(FORMS)}")
        direction = _text(doc, g["direction"], f"{k}.direction")
        if direction not in DIRECTIONS:
            raise doc.error(
                f"{k}.direction",
                f"unknown direction '{direction}'",
                hint=f"use {' or '.join(DIRECTIONS)}",
            )
        out.append(
            DetectorSpec(
                feature=feature,
                form=form,
                direction=direction,
                level=_number(doc, g["level"], f"{k}.level"),
                before=_number(doc, g["before"], f"{k}.before"),
                after=_number(doc, g["after"], f"{k}.after"),
                tolerance=_number(doc, g["tolerance"], f"{k}.tolerance", 0.0),
                smoothing=_integer(doc, g["smoothing"], f"{k}.smoothing", 1),
                confirm=_integer(doc, g["confirm"], f"{k}.confirm", 1),
                weight=_number(doc, g["weight"], f"{k}.weight", 0.0),
                period=period_of(feature),
            )
        )
    return tuple(out)


def _stats(doc: _Doc, value: Any, key: str) -> dict[str, float]:
    m = _mapping(doc, value, key, ("mean", "max"), ("std",))
    return {k: _number(doc, v, f"{key}.{k}", 0.0) for k, v in m.items()}


def _state(doc: _Doc, value: Any, key: str) -> StateSpec:
    s = _mapping(
        doc,
        value,
        key,
        ("name", "behavior", "duration", "distance", "signature"),
        ("heading", "profile"),
    )
    b = _mapping(doc, s["behavior"], f"{key}.behavior", ("name", "params"))
    bname = _text(doc, b["name"], f"{key}.behavior.name")
    line = doc.lines.get(f"{key}.behavior.name")
    spec = get_behavior(bname, file=doc.file, line=line, key=f"{key}.behavior.name")
    params = b["params"] if b["params"] is not None else {}
    if not isinstance(params, dict):
        raise doc.error(f"{key}.behavior.params", "expected a mapping of parameters")
    spec.make_params(
        params,
        file=doc.file,
        line=doc.lines.get(f"{key}.behavior.params"),
        key=f"{key}.behavior.params",
    )
    sig = s["signature"] if s["signature"] is not None else {}
    if not isinstance(sig, dict):
        raise doc.error(f"{key}.signature", "expected a mapping of feature values")
    signature = {
        _feature(doc, f, f"{key}.signature.{f}"): _number(doc, v, f"{key}.signature.{f}")
        for f, v in sig.items()
    }
    heading = None
    if "heading" in s:
        h = _mapping(doc, s["heading"], f"{key}.heading", ("compass", "spread"))
        heading = {
            "compass": _number(doc, h["compass"], f"{key}.heading.compass", 0.0, 360.0),
            "spread": _number(doc, h["spread"], f"{key}.heading.spread", 0.0),
        }
    return StateSpec(
        _text(doc, s["name"], f"{key}.name"),
        BehaviorRef(bname, dict(params)),
        _stats(doc, s["duration"], f"{key}.duration"),
        _stats(doc, s["distance"], f"{key}.distance"),
        signature,
        heading,
        _profile(doc, s["profile"], f"{key}.profile") if "profile" in s else None,
    )


def _numbers(
    doc: _Doc, value: Any, key: str, lo: float = -math.inf, hi: float = math.inf
) -> tuple[float, ...]:
    if not isinstance(value, list) or not value:
        raise doc.error(key, "expected a non-empty list of numbers")
    return tuple(_number(doc, v, f"{key}[{i}]", lo, hi) for i, v in enumerate(value))


def _profile(doc: _Doc, value: Any, key: str) -> ProfileSpec:
    m = _mapping(doc, value, key, ("at", "features"))
    at = _numbers(doc, m["at"], f"{key}.at", 0.0, 1.0)
    if any(b <= a for a, b in pairwise(at)):
        raise doc.error(f"{key}.at", "fractions must be strictly ascending")
    feats = m["features"]
    if not isinstance(feats, dict) or not feats:
        raise doc.error(f"{key}.features", "expected a non-empty mapping of feature value lists")
    out = {}
    for f, vs in feats.items():
        k = f"{key}.features.{f}"
        name = _feature(doc, f, k)
        values = _numbers(doc, vs, k)
        if len(values) != len(at):
            raise doc.error(k, f"{len(values)} values for {len(at)} fractions in '{key}.at'")
        out[name] = values
    return ProfileSpec(at, out)


def parse_fsm(text: str, file: str | Path | None = None) -> FsmSpec:
    """Validate FSM file text; every problem is an :class:`ImaError` with file, line and key."""
    doc = _Doc(text, None if file is None else str(file))
    top = _mapping(
        doc,
        doc.data,
        "",
        (
            "ima_fsm",
            "world",
            "route",
            "tau",
            "initial",
            "accepting",
            "states",
            "transitions",
            "end",
        ),
    )
    if top["ima_fsm"] != VERSION:
        raise doc.error(
            "ima_fsm",
            f"unsupported FSM file version {top['ima_fsm']!r}",
            hint=f"this reader knows version {VERSION}",
        )
    if not isinstance(top["states"], list) or not top["states"]:
        raise doc.error("states", "expected a non-empty list of states")
    states = tuple(_state(doc, s, f"states[{i}]") for i, s in enumerate(top["states"]))
    names = [s.name for s in states]
    for i, n in enumerate(names):
        if names.index(n) != i:
            raise doc.error(f"states[{i}].name", f"state '{n}' is defined twice")

    def ref(value: Any, key: str) -> str:
        n = _text(doc, value, key)
        if n not in names:
            raise doc.error(key, f"unknown state '{n}'", hint=f"states: {', '.join(names)}")
        return n

    if not isinstance(top["accepting"], list) or not top["accepting"]:
        raise doc.error("accepting", "expected a non-empty list of states")
    if not isinstance(top["transitions"], list):
        raise doc.error("transitions", "expected a list of transitions")
    transitions = []
    for i, t in enumerate(top["transitions"]):
        k = f"transitions[{i}]"
        t = _mapping(
            doc,
            t,
            k,
            ("source", "dest", "boundary", "vote", "guards"),
            ("arm_distance", "max_distance"),
        )
        arm = _number(doc, t.get("arm_distance", 0.0), f"{k}.arm_distance", 0.0)
        most = t.get("max_distance")
        if most is not None:
            most = _number(doc, most, f"{k}.max_distance", 0.0, open_lo=True)
            if most <= arm:
                raise doc.error(
                    f"{k}.max_distance",
                    f"max_distance {most} is not beyond arm_distance {arm}",
                    hint="the guards need some distance in which to fire",
                )
        transitions.append(
            TransitionSpec(
                ref(t["source"], f"{k}.source"),
                ref(t["dest"], f"{k}.dest"),
                _integer(doc, t["boundary"], f"{k}.boundary", 1),
                _number(doc, t["vote"], f"{k}.vote", 0.0, 1.0, open_lo=True),
                _guards(doc, t["guards"], f"{k}.guards"),
                arm,
                most,
            )
        )
    end = _mapping(doc, top["end"], "end", ("state", "guards", "distance"))
    dist = _mapping(doc, end["distance"], "end.distance", ("mean", "tolerance"))
    return FsmSpec(
        world=_text(doc, top["world"], "world"),
        route=_text(doc, top["route"], "route"),
        tau=_number(doc, top["tau"], "tau", 0.0, open_lo=True),
        initial=ref(top["initial"], "initial"),
        accepting=tuple(ref(a, f"accepting[{i}]") for i, a in enumerate(top["accepting"])),
        states=states,
        transitions=tuple(transitions),
        end=EndSpec(
            ref(end["state"], "end.state"),
            _guards(doc, end["guards"], "end.guards"),
            _number(doc, dist["mean"], "end.distance.mean", 0.0),
            _number(doc, dist["tolerance"], "end.distance.tolerance", 0.0),
        ),
    )


def read_fsm(path: str | Path) -> FsmSpec:
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise ImaError(f"cannot read FSM file: {exc.strerror}", file=path) from None
    return parse_fsm(text, path)


__all__ = ["BEHAVIORS", "FsmSpec", "parse_fsm", "read_fsm"]
