"""Subsumption at the drive: the highest layer with a fresh command wins; silence stops the base.

Layers are named by priority, highest first (``["reflex", "teleop", "sequencer", "wander"]``).
Each layer holds at most its latest command. :meth:`Arbiter.output` picks the highest layer
whose command is fresh (``|now - stamp| <= timeout``) and suppresses the rest; when none is
fresh the base stops, the deadman that catches a crashed or cut-off source.

A malformed offer (NaN, inf, not a number) is refused and *poisons its layer*: the layer then
holds a STOP stamped at the refusal, so it suppresses everything below it and the base stops
rather than fall through to a lower layer's stale intent. The poison clears when that layer
offers a valid command, or when it goes stale like any command. The arbiter keeps no clock;
``now`` comes from the caller, on the clock its stamps are on (the drive gives both on its
monotonic clock of receipt, see :mod:`ima.freshness`). Emergency stop is applied by the caller
to the winner.

A layer may *hold* the layers below it (``holds``, seconds per layer): a person teleoperating
sends a command now and then (the Foxglove Teleop panel at 1 Hz), and between two of them the
route's own commands must not take the robot back. For ``hold`` seconds after a held layer's
last valid command the layers below it stay suppressed: the base stops once that command is
older than ``timeout`` (the deadman still holds) and drives again only on the person's next
command, or on the route's once the hold has passed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from behaviors.command import STOP, Command, Limits, finite_real, validate
from ima.errors import ImaError

DEADMAN_TIMEOUT = 0.5


@dataclass(frozen=True, slots=True)
class Rejection:
    """An offer the arbiter refused: the caller logs it with its source."""

    layer: str
    reason: str
    stamp: float
    poisoned: bool


@dataclass(frozen=True, slots=True)
class _Held:
    cmd: Command
    stamp: float
    poisoned: bool = False


class Arbiter:
    """Priority arbitration of drive commands with a deadman and the base's limits."""

    def __init__(
        self,
        layers: Sequence[str],
        timeout: float = DEADMAN_TIMEOUT,
        limits: Limits | None = None,
        holds: dict[str, float] | None = None,
    ) -> None:
        names = list(layers)
        if not names:
            raise ImaError("the arbiter needs at least one layer", key="layers")
        if len(set(names)) != len(names):
            raise ImaError(f"layer names repeat in {names}", key="layers")
        if finite_real(timeout, "timeout") <= 0.0:
            raise ImaError(f"timeout must be positive seconds, got {timeout}", key="timeout")
        self.layers: tuple[str, ...] = tuple(names)
        self.timeout = float(timeout)
        self.limits = limits if limits is not None else Limits()
        self._held: dict[str, _Held] = {}
        self.holds: dict[str, float] = {}
        for layer, hold in (holds or {}).items():
            if layer not in names:
                raise ImaError(f"a hold on '{layer}', which is not a layer", key="holds")
            if finite_real(hold, f"hold of {layer}") < 0.0:
                raise ImaError(f"the hold of '{layer}' must be >= 0 s, got {hold}", key="holds")
            self.holds[layer] = float(hold)
        self._last_valid: dict[str, float] = {}  # held layer -> stamp of its last valid command

    def offer(self, layer: str, v: object, omega: object, stamp: object) -> Rejection | None:
        """Hold ``layer``'s newest command; a :class:`Rejection` when it is refused."""
        if layer not in self.layers:
            raise ImaError(
                f"unknown drive layer '{layer}'",
                key="layer",
                hint=f"layers are {', '.join(self.layers)}",
            )
        try:
            t = finite_real(stamp, "stamp")
        except ImaError as err:
            # Without a usable stamp the refusal cannot be dated: the layer stops now.
            self._held[layer] = _Held(STOP, math.nan, poisoned=True)
            return Rejection(layer, f"bad stamp: {err.what}", math.nan, poisoned=True)
        held = self._held.get(layer)
        if held is not None and math.isfinite(held.stamp) and t < held.stamp:
            return Rejection(layer, f"stamp {t} older than held {held.stamp}", t, poisoned=False)
        try:
            cmd = validate(v, omega)
        except ImaError as err:
            self._held[layer] = _Held(STOP, t, poisoned=True)
            return Rejection(layer, err.what, t, poisoned=True)
        self._held[layer] = _Held(cmd, t)
        if layer in self.holds:
            self._last_valid[layer] = t
        return None

    def output(self, now: float) -> tuple[Command, str | None]:
        """The command to send and the layer it came from (``None``: nothing fresh, STOP; a
        held layer's name with STOP: it holds the layers below it, see :meth:`holding`)."""
        for layer in self.layers:
            held = self._held.get(layer)
            if held is None:
                if self._holds(layer, now):
                    return STOP, layer
                continue
            if not math.isfinite(held.stamp):
                # an undatable refusal is dated by the first output that sees it
                held = self._held[layer] = _Held(STOP, now, poisoned=True)
            age = now - held.stamp
            if age < -self.timeout:
                del self._held[layer]  # stamped in the future by more than a timeout: a bug
                continue
            if age <= self.timeout:
                return self.limits.clamp(held.cmd), layer
            if self._holds(layer, now):
                return STOP, layer
        return STOP, None

    def _holds(self, layer: str, now: float) -> bool:
        last = self._last_valid.get(layer)
        hold = self.holds.get(layer)
        return hold is not None and last is not None and 0.0 <= now - last <= hold

    def holding(self, now: float) -> str | None:
        """The highest layer whose hold still suppresses the layers below it at ``now``."""
        return next((la for la in self.layers if self._holds(la, now)), None)

    def poisoned(self, now: float) -> list[str]:
        """Layers currently held at STOP by a refused offer."""
        return [
            name
            for name, held in self._held.items()
            if held.poisoned and (not math.isfinite(held.stamp) or now - held.stamp <= self.timeout)
        ]

    def forget(self, layer: str) -> None:
        """Drop ``layer``'s command, as when its source announces it is done."""
        self._held.pop(layer, None)
