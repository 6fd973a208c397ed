"""Typed stops: the kind, the agent and the code of a run's end, the same text as before."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import pytest
from hypothesis import given
from hypothesis import strategies as st

from ima.agent import Agent
from ima.errors import ImaError
from ima.graph import Graph
from ima.inline import InlineRunner
from ima.messages import Clock, Message
from ima.stop import Stop, StopKind, check_code


class Finisher(Agent):
    """Stops the graph with a code at its third tick."""

    @dataclass
    class Params:
        code: str = "route_done"
        rate: float = 200.0

    def setup(self) -> None:
        self.ticks = 0

    def tick(self) -> None:
        self.ticks += 1
        if self.ticks == 3:
            self.stop_graph("route finished", code=self.params.code)


class Ticker(Agent):
    """Owns a simulated clock and counts its steps."""

    outputs: ClassVar[dict[str, type[Message]]] = {"clock": Clock}

    @dataclass
    class Params:
        rate: float = 10.0

    def setup(self) -> None:
        self.step = 0

    def tick(self) -> None:
        self.step += 1
        self.publish("clock", Clock(time=self.step / self.params.rate))


def finisher_graph(code: str = "route_done") -> Graph:
    return Graph.from_dict(
        {
            "agents": {
                "finisher": {
                    "kind": "test_stop:Finisher",
                    "params": {"code": code},
                },
            }
        }
    )


def test_an_agents_request_carries_its_name_words_and_code_inline() -> None:
    with InlineRunner(finisher_graph()) as r:
        stop = r.run(max_time=5.0)
    assert stop.kind is StopKind.REQUESTED
    assert (stop.agent, stop.detail, stop.code) == ("finisher", "route finished", "route_done")
    assert str(stop) == "route finished"  # the text the inline runner always returned
    assert stop.sentence == "agent 'finisher' stopped the graph: route finished"


def test_time_limit_condition_and_nothing_to_tick_are_their_own_kinds() -> None:
    g = Graph.from_dict(
        {
            "clock": "sim",
            "clock_owner": "ticker",
            "agents": {"ticker": {"kind": "test_stop:Ticker"}},
        }
    )
    with InlineRunner(g) as r:
        stop = r.run(max_time=0.5)
        assert stop.kind is StopKind.TIMEOUT and stop.agent is None
        assert str(stop) == "reached 0.5 s of simulated time"
        assert r.agents["ticker"].step == 5  # type: ignore[attr-defined]
        stop = r.run(until=lambda: r.agents["ticker"].step >= 8)  # type: ignore[attr-defined]
        assert stop.kind is StopKind.CONDITION and str(stop) == "condition met"
    idle = Graph.from_dict({"agents": {"listener": {"kind": "agents.examples:Listener"}}})
    with InlineRunner(idle) as r:
        stop = r.run()
    assert stop.kind is StopKind.ALL_FINISHED and str(stop) == "nothing left to tick"


def test_a_stop_is_a_value_with_its_words_beside_it() -> None:
    stop = Stop(StopKind.REQUESTED, "sequencer", "route done in s3 (distance)", "route_done")
    assert str(stop) == "route done in s3 (distance)"
    assert stop.sentence == "agent 'sequencer' stopped the graph: route done in s3 (distance)"
    same = Stop(StopKind.REQUESTED, "sequencer", stop.detail, "route_done")
    assert stop == same and stop != Stop(StopKind.REQUESTED, "sequencer", stop.detail, None)
    assert stop != stop.detail  # compared as a value, never as its text
    assert not StopKind.AGENT_FAILED.clean and StopKind.SIGNAL.clean


@given(st.text(min_size=1).filter(lambda s: not s.isascii() or not s[0].islower() or " " in s))
def test_a_code_that_is_not_machine_readable_is_refused(code: str) -> None:
    if code[0].islower() and code.isascii() and all(c.isalnum() or c in "_.-" for c in code):
        return  # a well-formed code slipped through the filter
    with pytest.raises(ImaError, match="not a machine-readable code"):
        check_code(code)


def test_stop_graph_refuses_a_bad_code_where_the_agent_calls_it() -> None:
    with InlineRunner(finisher_graph("Route Done")) as r, pytest.raises(ImaError, match="code"):
        r.run(max_time=5.0)
