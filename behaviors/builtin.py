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
from behaviors.registry import BehaviorSpec

MOVE_FORWARD = BehaviorSpec("move_forward", move_forward, MoveForwardParams, "behavior")
TURN = BehaviorSpec("turn", turn, TurnParams, "behavior")
STOP = BehaviorSpec("stop", stop, StopParams, "behavior")
FOLLOW_HEADING = BehaviorSpec("follow_heading", follow_heading, FollowHeadingParams, "skill")
POTENTIAL_FIELD = BehaviorSpec("potential_field", potential_field, FieldParams, "skill")

__all__ = ["FOLLOW_HEADING", "MOVE_FORWARD", "POTENTIAL_FIELD", "STOP", "TURN"]
