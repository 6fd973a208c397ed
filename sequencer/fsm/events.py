"""What the sequencer says of the route as it goes: typed state changes, on the wire and back.

The sequencer agent publishes an :class:`~ima.messages.StateEvent` on every change (its
``trigger`` a :class:`Trigger` value, the boundary and the guards' evidence in ``evidence``) and
a heartbeat every tick; whoever listens (the trial harness, ``ima run``, a live view) turns a
message back into a :class:`StateChange` with :func:`state_change`, never by reading log text.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any

from ima.messages import StateEvent


class Trigger(enum.StrEnum):
    """What a state event announces, and what fired a transition of the learned FSM (or the end
    of the route): one enum for the runtimes' transitions and the wire's events. The empty
    trigger is the heartbeat of a running state."""

    HEARTBEAT = ""
    START = "start"
    GUARDS = "guards"  # a boundary's vote
    DISTANCE = "distance"  # the guards stayed silent up to the longest demonstration
    TIME = "time"  # a state ended on its demonstrated duration (standing, no distance accrues)
    END_GUARDS = "end-guards"  # the route's end announced by its guards
    END_DISTANCE = "end-distance"  # the end at the demonstrated distance
    FAILURE = "failure"

    @property
    def ends(self) -> bool:
        """Whether it ended the route."""
        return self in (Trigger.END_GUARDS, Trigger.END_DISTANCE)

    @property
    def fires(self) -> bool:
        """Whether it is what fired a transition or the end (a runtime's ``kind``)."""
        return self in FIRED


FIRED = frozenset(
    {Trigger.GUARDS, Trigger.DISTANCE, Trigger.TIME, Trigger.END_GUARDS, Trigger.END_DISTANCE}
)
"""The triggers a runtime's transition can have: what fired it."""

Fired = Trigger
"""The name the runtimes give :class:`Trigger` where it says what fired (one enum, two uses)."""


class StopCode(enum.StrEnum):
    """The codes a sequence agent ends a graph with (``stop_graph(reason, code=...)``)."""

    ROUTE_DONE = "route_done"  # the learned FSM reached the end of the route
    WATCHDOG = "watchdog"  # a state outlived its demonstrations: the route failed
    POLICY_DONE = "policy_done"  # a baseline played its path or profile to the end
    NO_WAY = "no_way"  # a network run found no taught way to its goal: the robot never moved


@dataclass(frozen=True)
class StateChange:
    """One state change as a listener sees it."""

    time: float
    state: str
    previous: str
    trigger: Trigger
    boundary: int | None = None
    fired: tuple[str, ...] = ()  # the guards that had fired
    evidence: dict[str, Any] = field(default_factory=dict, compare=False)

    def __str__(self) -> str:
        return describe(self)


def state_event(change: StateChange) -> StateEvent:
    """The message that carries ``change`` (its stamp is set when it is published)."""
    evidence = dict(change.evidence)
    if change.boundary is not None:
        evidence["boundary"] = change.boundary
    return StateEvent(
        state=change.state,
        previous=change.previous,
        trigger=change.trigger.value,
        evidence=evidence,
    )


def driven_behavior(msg: StateEvent) -> str | None:
    """The behaviour a running state's heartbeat says it drives (None for a state change, or a
    sequencer that does not say): the one place the heartbeat's ``behavior`` is read."""
    if msg.trigger != Trigger.HEARTBEAT:
        return None
    name = (msg.evidence or {}).get("behavior")
    return name if isinstance(name, str) else None


def state_change(msg: StateEvent) -> StateChange | None:
    """The state change a message announces; None for a heartbeat (or an unknown trigger)."""
    try:
        trigger = Trigger(msg.trigger)
    except ValueError:
        return None
    if trigger is Trigger.HEARTBEAT:
        return None
    ev = msg.evidence or {}
    guards = ev.get("guards", {})
    fired = tuple(n for n, g in guards.items() if isinstance(g, dict) and g.get("fired"))
    boundary = ev.get("boundary")
    return StateChange(
        time=msg.header.stamp,
        state=msg.state,
        previous=msg.previous,
        trigger=trigger,
        boundary=int(boundary) if isinstance(boundary, int | float) else None,
        fired=fired,
        evidence=ev,
    )


def describe(change: StateChange) -> str:
    """One line: what changed, when, and why."""
    t = f"t={change.time:7.1f} s"
    ev = change.evidence
    if change.trigger is Trigger.START:
        how = str(ev.get("start"))
        if ev.get("start") == "auto":
            how = "best match"
            if "progress" in ev:
                how += f", {100 * float(ev['progress']):.0f}% along it"
        return f"{t}  start in {change.state} ({how})"
    if change.trigger is Trigger.FAILURE:
        return f"{t}  FAILURE in {change.state}: {ev.get('reason', '')}"
    why = ", ".join(change.fired[:5]) if change.fired else "no guard"
    if len(change.fired) > 5:
        why += f" and {len(change.fired) - 5} more"
    if change.trigger.ends:
        how = "guards" if change.trigger is Trigger.END_GUARDS else "distance"
        return (
            f"{t}  end of the route in {change.state} ({how}: {why}; "
            f"{float(ev.get('distance', 0.0)):.2f} m in the state)"
        )
    what = f"boundary {change.boundary}"
    if change.trigger in (Trigger.DISTANCE, Trigger.TIME):
        what += f" ({change.trigger.value})"
    return (
        f"{t}  {change.previous} -> {change.state}  ({what}: {why}; "
        f"vote {float(ev.get('score', 0.0)):.2f} of {float(ev.get('vote', 0.0)):.2f})"
    )
