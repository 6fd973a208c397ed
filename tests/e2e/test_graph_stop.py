"""Typed stops across processes: the requesting agent and its code reach the launcher."""

from __future__ import annotations

import io

import pytest

from ima.graph import Graph
from ima.launcher import run_graph
from ima.stop import StopKind

pytestmark = pytest.mark.e2e


def test_a_request_names_its_agent_and_carries_its_code_across_processes() -> None:
    g = Graph.from_dict(
        {
            "agents": {
                "finisher": {"kind": "runtime_agents:Finisher", "params": {"after": 3}},
                "talker": {"kind": "agents.examples:Talker", "rate": 20},
            }
        }
    )
    result = run_graph(g, timeout=20, output=io.StringIO())
    assert result.exit_code == 0, result.reason
    stop = result.stop
    assert (stop.kind, stop.agent, stop.code) == (StopKind.REQUESTED, "finisher", "route_done")
    assert result.reason == "agent 'finisher' stopped the graph: route finished"


def test_under_lockstep_the_stop_names_the_agent_that_asked_not_the_clock_owner() -> None:
    g = Graph.from_dict(
        {
            "clock": "sim",
            "clock_owner": "ticker",
            "lockstep": True,
            "agents": {
                "ticker": {"kind": "runtime_agents:Ticker", "params": {"rate": 50}},
                "relay": {
                    "kind": "runtime_agents:Relay",
                    "params": {"stopper": True, "after": 20},
                    "inputs": {"pose": "ticker/pose"},
                },
            },
        }
    )
    result = run_graph(g, timeout=20, output=io.StringIO())
    assert result.exit_code == 0, result.reason
    assert (result.stop.agent, result.stop.code) == ("relay", "relayed")
    assert str(result.stop) == "relayed 20"


def test_a_timeout_is_its_own_kind() -> None:
    g = Graph.from_dict({"agents": {"talker": {"kind": "agents.examples:Talker", "rate": 20}}})
    result = run_graph(g, timeout=0.5, output=io.StringIO())
    assert result.stop.kind is StopKind.TIMEOUT and result.reason == "timeout after 0.5 s"
