"""A sequencer restarted mid-route resumes where the robot is, not at the route's start."""

from __future__ import annotations

from pathlib import Path

import pytest
from test_sequencer import _drive, _fsm

from agents.sequence.fsm_agent import SequencerAgent
from ima.graph import Graph
from ima.inline import InlineRunner
from ima.testing import TestPort
from sequencer.fsm.events import Trigger, state_change


def started(path: Path, restarted: bool, start: str = "initial") -> tuple[SequencerAgent, TestPort]:
    port = TestPort()
    params = SequencerAgent.Params(fsm=str(path), start=start, sequencer="fsm")
    agent = SequencerAgent("sequencer", params, port)
    agent.restarted = restarted  # as the worker sets it, before setup
    agent.setup()
    return agent, port


@pytest.mark.parametrize(("restarted", "first"), [(False, "e1"), (True, "e2")])
@pytest.mark.parametrize("start", ["initial", "e1"])
def test_a_restarted_sequencer_starts_where_the_features_place_it(
    tmp_path: Path, restarted: bool, first: str, start: str
) -> None:
    agent, port = started(_fsm(tmp_path), restarted, start)
    _drive(agent, port, [2.2], compass=3.0)  # the short corridor of e2 ahead
    change = state_change(port.on("state")[0])
    assert change is not None and change.trigger is Trigger.START and change.state == first
    assert change.evidence.get("restarted", False) is restarted
    if restarted:
        assert change.evidence["start"] == "auto" and change.evidence["match_distance"]["e2"] < 0.1


def test_agents_are_never_restarted_inline(tmp_path: Path) -> None:
    graph = Graph.from_dict(
        {"agents": {"sequencer": {"kind": "sequencer", "params": {"fsm": str(_fsm(tmp_path))}}}}
    )
    with InlineRunner(graph) as runner:
        assert runner.agents["sequencer"].restarted is False
