"""The FSM file written from the reader's own types: an :class:`~sequencer.fsm.spec.FsmSpec` out.

The schema is :mod:`sequencer.fsm.spec`'s, declared once there; this module is its inverse, so
that ``read_fsm(write_fsm_spec(path, spec)) == spec`` for every valid spec. Whatever builds a
machine (``ima learn`` from a chain, a network of routes joined into one) builds an ``FsmSpec``
and writes it here, and the file is checked by the reader before it is written: an FSM file on
disk is one the sequencer can run.

Optional keys are left out where they hold the reader's default (``agree`` 1, no ``std``, no
``heading``...), so the file says only what the machine needs; ``lead`` is kept wherever the end
has guards, since that is where it acts.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from ima.errors import ImaError
from sequencer.features.detectors import DetectorSpec
from sequencer.fsm.spec import (
    VERSION,
    EndSpec,
    FsmSpec,
    ProfileSpec,
    StateSpec,
    TransitionSpec,
    parse_fsm,
)

COMMENT = "data only, read with sequencer.fsm.spec.read_fsm"


def fsm_to_dict(spec: FsmSpec) -> dict[str, Any]:
    """The FSM file's content for a machine, as plain data (YAML-safe, in the file's key order).

    Args:
        spec: the machine, as :func:`~sequencer.fsm.spec.read_fsm` returns it.

    Returns:
        The mapping the file holds (``ima_fsm: 1``, ``world``, ..., ``end``); the reader takes it
        back to an equal spec.
    """
    return {
        "ima_fsm": VERSION,
        "world": spec.world,
        "route": spec.route,
        "tau": float(spec.tau),
        "initial": spec.initial,
        "accepting": list(spec.accepting),
        "states": [_state(s) for s in spec.states],
        "transitions": [_transition(t) for t in spec.transitions],
        "end": _end(spec.end),
    }


def fsm_text(spec: FsmSpec, comment: str | None = COMMENT) -> str:
    """The FSM file's text for a machine.

    Args:
        spec: the machine.
        comment: a first line saying where the file came from (None: no comment line).

    Returns:
        YAML text, block style with short lists inline, as ``ima learn`` writes it.
    """
    text = yaml.safe_dump(fsm_to_dict(spec), sort_keys=False, default_flow_style=None, width=100)
    return text if comment is None else f"# {comment}\n{text}"


def write_fsm_spec(path: str | Path, spec: FsmSpec, comment: str | None = COMMENT) -> Path:
    """Write a machine as an FSM file, creating its folder; the text is read back first.

    Args:
        path: the file to write (``fsm.yaml`` in a model folder, by convention).
        spec: the machine.
        comment: the file's first line, a comment (None: none).

    Returns:
        The path written.

    Raises:
        ImaError: if the spec is not a machine the reader accepts (an unknown state, behaviour or
            feature, a state with no way on to the end...); nothing is written then.
    """
    path = Path(path)
    text = fsm_text(spec, comment)
    try:
        parse_fsm(text, path)
    except ImaError as exc:
        raise ImaError(
            f"not writing an FSM file the sequencer would refuse: {exc.what}",
            file=path,
            key=exc.key,
            hint=exc.hint,
        ) from None
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def _plain(value: Any) -> Any:
    """A behaviour parameter as YAML-safe data (numpy scalars as Python ones)."""
    item = getattr(value, "item", None)
    return item() if callable(item) and not isinstance(value, str | bytes) else value


def _stats(stats: dict[str, float]) -> dict[str, float]:
    out = {"mean": float(stats["mean"]), "max": float(stats["max"])}
    if stats.get("std") is not None:
        out["std"] = float(stats["std"])
    return out


def _floats(values: tuple[float, ...]) -> list[float]:
    return [float(v) for v in values]


def _profile(p: ProfileSpec) -> dict[str, Any]:
    out: dict[str, Any] = {
        "at": _floats(p.at),
        "features": {f: _floats(vs) for f, vs in p.features.items()},
    }
    if p.spread:
        out["spread"] = {f: _floats(vs) for f, vs in p.spread.items()}
    if p.heading is not None:
        out["heading"] = _floats(p.heading)
    return out


def _state(s: StateSpec) -> dict[str, Any]:
    out: dict[str, Any] = {
        "name": s.name,
        "behavior": {
            "name": str(s.behavior.name),
            "params": {k: _plain(v) for k, v in s.behavior.params.items()},
        },
        "duration": _stats(s.duration),
        "distance": _stats(s.distance),
        "signature": {f: float(v) for f, v in s.signature.items()},
    }
    if s.heading is not None:
        out["heading"] = {
            "compass": float(s.heading["compass"]),
            "spread": float(s.heading["spread"]),
        }
    if s.rotation is not None:
        out["rotation"] = {"mean": float(s.rotation["mean"]), "std": float(s.rotation["std"])}
    if s.profile is not None:
        out["profile"] = _profile(s.profile)
    return out


def _guard(g: DetectorSpec) -> dict[str, Any]:
    return {
        "feature": g.feature,
        "form": g.form,
        "level": float(g.level),
        "direction": g.direction,
        "before": float(g.before),
        "after": float(g.after),
        "tolerance": float(g.tolerance),
        "smoothing": int(g.smoothing),
        "confirm": int(g.confirm),
        "weight": float(g.weight),
    }


def _transition(t: TransitionSpec) -> dict[str, Any]:
    out: dict[str, Any] = {
        "source": t.source,
        "dest": t.dest,
        "boundary": int(t.boundary),
        "vote": float(t.vote),
    }
    if t.agree != 1:
        out["agree"] = int(t.agree)
    out["guards"] = [_guard(g) for g in t.guards]
    out["arm_distance"] = float(t.arm_distance)
    if t.max_distance is not None:
        out["max_distance"] = float(t.max_distance)
    if t.max_duration is not None:
        out["max_duration"] = float(t.max_duration)
    return out


def _end(e: EndSpec) -> dict[str, Any]:
    out: dict[str, Any] = {
        "state": e.state,
        "guards": [_guard(g) for g in e.guards],
        "vote": float(e.vote),
    }
    if e.agree != 1:
        out["agree"] = int(e.agree)
    if e.guards or e.lead != 0.0:
        out["lead"] = float(e.lead)
    distance: dict[str, float] = {
        "mean": float(e.distance_mean),
        "tolerance": float(e.distance_tolerance),
    }
    if e.arm_distance is not None:
        distance["arm"] = float(e.arm_distance)
    if e.max_distance is not None:
        distance["max"] = float(e.max_distance)
    out["distance"] = distance
    return out


__all__ = ["COMMENT", "fsm_text", "fsm_to_dict", "write_fsm_spec"]
