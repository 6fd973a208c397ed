"""A fault on one stream, for drills: between a sensor and its consumers, silent or NaN for a
window of graph time.

A robot's safety is tested by breaking it on purpose: a laser whose cable comes loose (its
stream goes *silent*), a sensor that reports garbage (every number *NaN*). The fault agent sits
on one stream, ``in`` -> ``out``, and passes every message on unchanged but between ``start``
and ``stop`` seconds of graph time, when it drops them (``silent``) or sends them with every
float field and array NaN (``nan``; an image's frame comes empty). :func:`insert_fault` puts
one between a producer and all its consumers in a graph's plain mapping, which is how the fault
suite and ``benchmarks/faults.py`` drive the repeat graph blind.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np

from ima.agent import Agent, AgentKind, Input
from ima.config import ParamError
from ima.config.types import Seconds
from ima.messages import (
    Compass,
    Dmu,
    Header,
    Image,
    LaserScan,
    Message,
    Odometry,
    RangeArray,
)
from ima.registry import resolve_kind

Mode = Literal["silent", "nan"]


class FaultAgent(Agent):
    """Passes ``in`` to ``out``, broken as ``mode`` says from ``start`` to ``stop``; one
    subclass per message type (below), so the graph's type check holds across it."""

    kind = AgentKind.RESOURCE
    inputs: ClassVar[dict[str, Input]] = {"in": Input(Message, policy="queue", depth=64)}
    outputs: ClassVar[dict[str, type[Message]]] = {"out": Message}

    @dataclass
    class Params:
        """``mode`` silent | nan; the window ``start`` to ``stop`` in graph seconds (``stop``
        unset: to the end)."""

        mode: Mode = "silent"
        start: Seconds = 0.0
        stop: Seconds | None = None

        def __post_init__(self) -> None:
            if self.stop is not None and self.stop <= self.start:
                raise ParamError(f"stop {self.stop:g} s is not after start {self.start:g}", "stop")

    def setup(self) -> None:
        self.broken = 0  # messages dropped or spoiled

    def active(self, now: float) -> bool:
        p = self.params
        return p.start <= now and (p.stop is None or now < p.stop)

    def on_in(self, msg: Message) -> None:
        if not self.active(self.now()):
            self.publish("out", msg)
            return
        self.broken += 1
        if self.params.mode == "nan":
            self.publish("out", spoiled(msg))


def _typed(cls: type[Message]) -> type[FaultAgent]:
    name = f"{cls.__name__}Fault"
    body = {
        "inputs": {"in": Input(cls, policy="queue", depth=64)},
        "outputs": {"out": cls},
        "__doc__": f"A fault on a {cls.__name__} stream.",
        "__module__": __name__,
        "__qualname__": name,
    }
    return type(name, (FaultAgent,), body)


LaserScanFault = _typed(LaserScan)
RangeArrayFault = _typed(RangeArray)
OdometryFault = _typed(Odometry)
DmuFault = _typed(Dmu)
CompassFault = _typed(Compass)
ImageFault = _typed(Image)
FAULTS: dict[type[Message], type[FaultAgent]] = {
    LaserScan: LaserScanFault,
    RangeArray: RangeArrayFault,
    Odometry: OdometryFault,
    Dmu: DmuFault,
    Compass: CompassFault,
    Image: ImageFault,
}


def spoiled(msg: Message) -> Message:
    """``msg`` with every float field and float array NaN and an image's frame empty."""
    changes: dict[str, Any] = {}
    for f in dataclasses.fields(msg):  # type: ignore[arg-type]
        value = getattr(msg, f.name)
        if isinstance(value, Header):
            changes[f.name] = Header(value.stamp, value.seq, value.source, value.frame_id)
        elif isinstance(value, float):
            changes[f.name] = math.nan
        elif isinstance(value, np.ndarray):
            if isinstance(msg, Image) and f.name == "data":
                changes[f.name] = np.zeros((0, 0, 3), dtype=value.dtype)
            elif np.issubdtype(value.dtype, np.floating):
                changes[f.name] = np.full_like(value, np.nan)
    return dataclasses.replace(msg, **changes)  # type: ignore[type-var]


def insert_fault(
    agents: dict[str, Any],
    address: str,
    mode: Mode,
    start: float,
    stop: float | None = None,
    name: str | None = None,
) -> str:
    """Put a fault agent on ``address`` (``agent/output``) in a graph's plain ``agents``
    mapping: every consumer of ``address`` is fed by the fault agent instead. Its name."""
    producer, _, output = address.partition("/")
    if producer not in agents:
        raise ParamError(f"no agent '{producer}' to put a fault after", "address")
    carried = resolve_kind(agents[producer]["kind"]).outputs.get(output)
    fault = FAULTS.get(carried) if carried is not None else None
    if fault is None:
        raise ParamError(f"no fault agent for '{address}' ({carried})", "address")
    name = name or f"fault-{producer}-{output}"
    fed = 0
    for entry in agents.values():
        for key, source in list((entry.get("inputs") or {}).items()):
            if isinstance(source, dict) and source.get("from") == address:
                entry["inputs"][key] = {**source, "from": f"{name}/out"}
                fed += 1
            elif source == address:
                entry["inputs"][key] = f"{name}/out"
                fed += 1
    if not fed:
        raise ParamError(f"nothing in the graph listens to '{address}'", "address")
    params: dict[str, Any] = {"mode": mode, "start": float(start)}
    if stop is not None:
        params["stop"] = float(stop)
    kind = f"{__name__}:{fault.__name__}"
    agents[name] = {"kind": kind, "params": params, "inputs": {"in": address}}
    return name
