"""A plug-in behaviour from outside the framework: creep ahead at a fixed, slow speed."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from behaviors.command import Command
from behaviors.perception import Perception
from behaviors.registry import BehaviorSpec


@dataclass(frozen=True)
class CreepParams:
    v: float = 0.05


def creep(perception: Perception, params: CreepParams, state: Any) -> tuple[Command, Any]:
    steps = 0 if state is None else state + 1
    return Command(params.v, 0.0), steps


CREEP = BehaviorSpec("creep", creep, CreepParams, "behavior")
MISNAMED = BehaviorSpec("crawl", creep, CreepParams, "behavior")
NOT_A_SPEC = creep
