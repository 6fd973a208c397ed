"""Several taught routes as one chain: the legs of a plan joined at the places they share.

The filter sequencer runs a chain; a plan of routes is one chain whose states are the legs'
states in turn (named ``<route>__<state>``). At a junction the last state of one route is
followed by the first of the next, so the robot hands over without stopping: the belief passes
from one to the other as it passes between any two states, weighed by what both models learned
of the place they share (each state's profile begins where the one before it ends).

Each route's yaw profile is in its own frame (0 along its first leg). The frames are chained at
the junctions: the next route begins heading the way the last one ended, so its profile is
turned by the difference. A route whose model has no yaw profile breaks the chain of frames, and
the routes after it are joined without yaw.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

from ima.errors import ImaError
from ima.geometry import wrap
from sequencer.fsm.spec import FsmSpec, ProfileSpec, StateSpec, TransitionSpec

SEPARATOR = "__"  # state names are identifiers


def state_name(route: str, state: str) -> str:
    """A route's state as the joined chain names it."""
    return f"{route}{SEPARATOR}{state}"


def split_name(name: str) -> tuple[str, str]:
    """(route, state) of a joined chain's state name."""
    route, _, state = name.rpartition(SEPARATOR)
    return route, state


def end_heading(spec: FsmSpec) -> float | None:
    """The yaw the route ends on, in its own frame (None without a yaw profile)."""
    last = spec.states[-1].profile
    if last is None or last.heading is None or not last.heading:
        return None
    return float(last.heading[-1])


def start_heading(spec: FsmSpec) -> float | None:
    """The yaw the route begins on, in its own frame (None without a yaw profile)."""
    first = spec.states[0].profile
    if first is None or first.heading is None or not first.heading:
        return None
    return float(first.heading[0])


def _turned(p: ProfileSpec | None, by: float | None) -> ProfileSpec | None:
    if p is None or p.heading is None:
        return p
    if by is None:
        return replace(p, heading=None)
    return replace(p, heading=tuple(float(wrap(h + by)) for h in p.heading))


def join(legs: list[tuple[str, FsmSpec]], first_state: str | None = None) -> FsmSpec:
    """The chain of ``legs`` (route name, its FSM) driven one after the other.

    Args:
        legs: the routes in driving order; each must begin where the one before it ends.
        first_state: the state of the first route to begin at (its states before it are
            left out: the robot is past them); default its initial state.

    Returns:
        One FSM whose states are every leg's, ending where the last route ends.

    Raises:
        ImaError: no legs, differing sample periods, or an unknown ``first_state``.
    """
    if not legs:
        raise ImaError("a plan needs at least one route", key="routes")
    tau = legs[0][1].tau
    states: list[StateSpec] = []
    transitions: list[TransitionSpec] = []
    frame: float | None = 0.0  # the current route's frame, in the first route's
    previous_end: float | None = None
    for j, (route, spec) in enumerate(legs):
        if not math.isclose(spec.tau, tau, rel_tol=1e-9):
            raise ImaError(
                f"route '{route}' samples every {spec.tau} s, the plan's first every {tau} s",
                key="routes",
                hint="learn every route of a network at one tau",
            )
        if j > 0:
            begin = start_heading(spec)
            if frame is None or previous_end is None or begin is None:
                frame = None
            else:
                frame = float(wrap(frame + previous_end - begin))
        order = [s.name for s in spec.states]
        skip = 0
        if j == 0 and first_state is not None:
            if first_state not in order:
                raise ImaError(
                    f"no state '{first_state}' in route '{route}'",
                    key="start",
                    hint=f"states: {', '.join(order)}",
                )
            skip = order.index(first_state)
        kept = list(spec.states[skip:])
        if states:
            transitions.append(
                TransitionSpec(
                    source=states[-1].name,
                    dest=state_name(route, kept[0].name),
                    boundary=len(states),
                    vote=1.0,
                    guards=(),
                )
            )
        inside = {
            (t.source, t.dest): t
            for t in spec.transitions
            if t.source in order[skip:] and t.dest in order[skip:]
        }
        for a, b in itertools.pairwise(kept):
            t = inside.get((a.name, b.name))
            base = t if t is not None else TransitionSpec(a.name, b.name, 0, 1.0, ())
            transitions.append(
                replace(
                    base,
                    source=state_name(route, a.name),
                    dest=state_name(route, b.name),
                    boundary=len(states) + 1 + kept.index(a),
                )
            )
        for s in kept:
            states.append(
                replace(s, name=state_name(route, s.name), profile=_turned(s.profile, frame))
            )
        previous_end = end_heading(spec)
    last_route, last = legs[-1]
    end = replace(last.end, state=state_name(last_route, last.end.state))
    return FsmSpec(
        world=legs[0][1].world,
        route="+".join(r for r, _ in legs),
        tau=tau,
        initial=states[0].name,
        accepting=(states[-1].name,),
        states=tuple(states),
        transitions=tuple(transitions),
        end=end,
    )


__all__ = ["end_heading", "join", "split_name", "start_heading", "state_name"]
