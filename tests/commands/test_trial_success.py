"""A trial succeeds where it ends; on a loop it must also have gone round."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from commands.harness.trial import SUCCESS_RADIUS, Ending, TrialRun, TrialSpec
from ima.stop import Stop, StopKind
from sims.world_file import load_world


def _run(world: str, route: str, xy: list[tuple[float, float]]) -> TrialRun:
    r = load_world(world).routes[route]
    path = np.array([[x, y, 0.0] for x, y in xy], dtype=float)
    return TrialRun(
        spec=TrialSpec(fsm=Path("fsm.yaml"), world=world, route=route),
        ending=Ending.ROUTE_DONE,
        stop=Stop(StopKind.REQUESTED, "sequencer", "route done"),
        trajectory=path,
        changes=[],
        collisions=0,
        time=1.0,
        wall_seconds=1.0,
        target=r.target,
        checkpoint=r.checkpoint,
    )


def test_standing_still_at_the_start_of_a_loop_is_not_arriving() -> None:
    still = _run("loop", "round_the_block", [(5.0, 0.0), (5.4, 0.0)])
    assert still.final_error < SUCCESS_RADIUS and not still.success
    round_ = _run(
        "loop", "round_the_block", [(5.0, 0.0), (10.0, 0.0), (10.0, 7.0), (0.0, 7.0), (5.0, 0.0)]
    )
    assert round_.passed_checkpoint and round_.success
    # a corner cut by 1.4 m still passes; one cut by 1.6 m does not
    wide = _run("loop", "round_the_block", [(5.0, 0.0), (9.0, 6.0), (5.0, 0.0)])
    gap = float(np.hypot(*(np.array(wide.checkpoint) - (9.0, 6.0))))
    assert gap == pytest.approx(np.hypot(1.0, 1.0)) and wide.success
    wider = _run("loop", "round_the_block", [(5.0, 0.0), (8.9, 5.8), (5.0, 0.0)])
    assert not wider.success


def test_a_route_that_goes_somewhere_is_judged_at_its_end_alone() -> None:
    r = load_world("fgh3").routes["route1"]
    straight = _run("fgh3", "route1", [(8.0, 25.0), (r.target[0] + 1.0, r.target[1])])
    assert straight.checkpoint is None and straight.success
    assert not _run("fgh3", "route1", [(8.0, 25.0), (r.target[0] + 1.6, r.target[1])]).success
    assert not _run("fgh3", "route1", []).success
