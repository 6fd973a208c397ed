"""Behaviours by name, as graphs and FSM files refer to them.

IMA's distinction: a *behavior* has its parameters fixed where it is declared (a turn's rate in
the FSM state, the centring gains in the graph); a *skill* takes them at run time from the
sequencer (follow heading theta, go to a goal). Every entry's step has the same shape,
``step(perception, params, state) -> (command, state)``, with ``state=None`` on the first call.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Literal

from behaviors.basic import (
    FollowHeadingParams,
    MoveForwardParams,
    StopParams,
    TurnParams,
    follow_heading,
    move_forward,
    stop,
    turn,
)
from behaviors.command import Command
from behaviors.perception import Perception
from behaviors.potential_field import FieldParams, potential_field
from ima.config import KeyPath, Located, dotted, validate
from ima.errors import ImaError

Kind = Literal["behavior", "skill"]
Step = Callable[[Perception, Any, Any], tuple[Command, Any]]


@dataclass(frozen=True)
class BehaviorSpec:
    """A named behaviour: its step function, its parameter class and its IMA kind."""

    name: str
    step: Step
    params: type
    kind: Kind

    def make_params(
        self,
        mapping: Mapping[str, Any] | None = None,
        doc: Located | None = None,
        path: KeyPath = (),
    ) -> Any:
        """This behaviour's parameters from plain values (``doc``/``path``: the YAML they came
        from, for errors that name file, line and key)."""
        return validate(self.params, mapping, doc, path)


BEHAVIORS: Mapping[str, BehaviorSpec] = MappingProxyType(
    {
        spec.name: spec
        for spec in (
            BehaviorSpec("move_forward", move_forward, MoveForwardParams, "behavior"),
            BehaviorSpec("turn", turn, TurnParams, "behavior"),
            BehaviorSpec("stop", stop, StopParams, "behavior"),
            BehaviorSpec("follow_heading", follow_heading, FollowHeadingParams, "skill"),
            BehaviorSpec("potential_field", potential_field, FieldParams, "skill"),
        )
    }
)


def get_behavior(name: str, doc: Located | None = None, path: KeyPath = ()) -> BehaviorSpec:
    """The behaviour called ``name``, or an :class:`ImaError` listing the known names (located
    at ``path`` of ``doc`` when the name came from a file)."""
    try:
        return BEHAVIORS[name]
    except (KeyError, TypeError):
        what = f"unknown behaviour {name!r}"
        hint = f"known behaviours: {', '.join(sorted(BEHAVIORS))}"
        if doc is not None:
            raise doc.error(what, path, hint=hint) from None
        raise ImaError(what, key=dotted(path), hint=hint) from None
