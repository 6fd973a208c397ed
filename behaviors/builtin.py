"""The behaviours that come with the framework, each registered by name in ``pyproject.toml``
(entry-point group ``ima.behaviors``), as a plug-in package registers its own."""

from __future__ import annotations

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
from behaviors.potential_field import FieldParams, potential_field
from behaviors.registry import BehaviorSpec, Builtin

MOVE_FORWARD = BehaviorSpec(Builtin.MOVE_FORWARD.value, move_forward, MoveForwardParams, "behavior")
TURN = BehaviorSpec(Builtin.TURN.value, turn, TurnParams, "behavior")
STOP = BehaviorSpec(Builtin.STOP.value, stop, StopParams, "behavior")
FOLLOW_HEADING = BehaviorSpec(
    Builtin.FOLLOW_HEADING.value, follow_heading, FollowHeadingParams, "skill"
)
POTENTIAL_FIELD = BehaviorSpec(Builtin.POTENTIAL_FIELD.value, potential_field, FieldParams, "skill")

__all__ = ["FOLLOW_HEADING", "MOVE_FORWARD", "POTENTIAL_FIELD", "STOP", "TURN"]
