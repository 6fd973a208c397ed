"""The filter sequencer in closed loop: the same FSM file drives the route by its belief, and the
U-turn at a dead end, whose two lanes look alike, is driven out and back."""

from __future__ import annotations

import pytest

from commands.harness.trial import Ending, TrialSpec, run_trial
from sequencer.fsm.events import Trigger

pytestmark = [pytest.mark.slow]


def test_the_filter_drives_route1_to_its_target(route_models) -> None:
    res = run_trial(
        TrialSpec(route_models.fsm("route1"), "fgh3", "route1", seed=3, sequencer="filter")
    )
    assert res.ending is Ending.ROUTE_DONE, res.report
    assert res.final_error < 1.0, res.final_error
    changes = [c for c in res.changes if c.trigger is not Trigger.START]
    assert [c.state for c in changes][:2] == ["e2", "e3"]
    assert all("belief" in c.evidence for c in changes)


def test_the_filter_drives_the_dead_end_out_and_back(route_models) -> None:
    fsm = route_models.fsm("u_turn", world="deadend")
    res = run_trial(TrialSpec(fsm, "deadend", "u_turn", seed=1, sequencer="filter"))
    assert res.ending is Ending.ROUTE_DONE, res.report
    assert res.final_error < 1.5, res.final_error
    visited = [c.state for c in res.changes]
    assert visited[0] == "e1" and visited[-1] == visited[-2]  # the end, in the last state
    assert len(set(visited)) == 5  # every state of the U-turn, none skipped
