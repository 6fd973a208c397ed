"""Real process graphs: same messages as inline, crash and restart, slow subscribers, services."""

from __future__ import annotations

import io
import itertools
import json
from pathlib import Path
from typing import Any

import pytest

from ima.graph import Graph
from ima.inline import InlineRunner
from ima.launcher import run_graph

pytestmark = pytest.mark.e2e


def lockstep_graph(transport: str, tape: str = "") -> Graph:
    return Graph.from_dict(
        {
            "graph": "equivalence",
            "clock": "sim",
            "clock_owner": "walker",
            "lockstep": True,
            "transport": transport,
            "insecure": transport == "tcp",  # loopback tcp without keys: said so
            "agents": {
                "tape": {
                    "kind": "agents.examples:Tape",
                    "params": {"path": tape},
                    "inputs": {
                        "in0": "walker/pose",
                        "in1": "follower/cmd",
                        "in2": {"from": "chatter/words", "policy": "latest"},
                        "in3": "chatter/words",
                        "in4": "walker/clock",
                    },
                },
                "follower": {
                    "kind": "agents.examples:Follower",
                    "params": {"target": 3.0, "rate": 7},
                    "inputs": {"pose": "walker/pose"},
                },
                "chatter": {"kind": "graph_agents:Chatter", "inputs": {"pose": "walker/pose"}},
                "walker": {
                    "kind": "agents.examples:Walker",
                    "rate": 20,
                    "params": {"seed": 11, "noise": 0.2, "steps": 120},
                    "inputs": {"cmd": "follower/cmd"},
                },
            },
        }
    )


@pytest.mark.slow
@pytest.mark.parametrize("transport", ["ipc", "tcp"])
def test_a_lockstep_graph_gives_the_same_messages_inline_and_as_processes(
    tmp_path: Path, transport: str
) -> None:
    path = tmp_path / "tape.jsonl"
    result = run_graph(lockstep_graph(transport, str(path)), timeout=30, output=io.StringIO())
    assert result.exit_code == 0, result.reason
    assert result.reason == "agent 'walker' stopped the graph: walked 120 steps"
    processes = [json.loads(line) for line in path.read_text().splitlines()]
    with InlineRunner(lockstep_graph(transport)) as runner:
        runner.run()
        inline = runner.agents["tape"].records  # type: ignore[attr-defined]
    assert len(inline) == 120 * 2 + 120 * 4 + 42  # poses, clocks, words (all, newest), cmds
    assert processes == inline


@pytest.mark.slow
def test_a_crashed_agent_is_restarted_and_the_graph_goes_on(tmp_path: Path) -> None:
    g = Graph.from_dict(
        {
            "agents": {
                "crasher": {
                    "kind": "graph_agents:Crasher",
                    "params": {"state": str(tmp_path / "runs"), "crashes": 2},
                    "restart": {"policy": "on-failure", "max_restarts": 3, "backoff": 0.05},
                },
                "talker": {"kind": "agents.examples:Talker", "rate": 20},
            }
        }
    )
    out = io.StringIO()
    result = run_graph(g, timeout=20, output=out)
    assert result.exit_code == 0, result.reason
    assert result.reason == "agent 'crasher' stopped the graph: recovered in run 2"
    assert result.agents["crasher"].restarts == 2
    assert "[crasher] RuntimeError: boom in run 1" in out.getvalue()
    assert result.agents["crasher"].backoffs == [0.05, 0.10]  # the back-off doubles


@pytest.mark.slow
@pytest.mark.parametrize(("policy", "restarts"), [("never", 0), ("on-failure", 2)])
def test_past_the_limit_the_graph_stops_naming_the_agent_and_its_traceback(
    tmp_path: Path, policy: str, restarts: int
) -> None:
    g = Graph.from_dict(
        {
            "agents": {
                "crasher": {
                    "kind": "graph_agents:Crasher",
                    "params": {"state": str(tmp_path / "runs"), "crashes": 10},
                    "restart": {"policy": policy, "max_restarts": 2, "backoff": 0.01},
                },
                "talker": {"kind": "agents.examples:Talker", "rate": 20},
            }
        }
    )
    result = run_graph(g, timeout=20, output=io.StringIO())
    assert result.exit_code == 1
    assert result.reason.startswith("agent 'crasher' failed with exit code 1")
    assert f"RuntimeError: boom in run {restarts}" in result.reason
    assert "Traceback (most recent call last)" in result.reason
    assert result.agents["crasher"].restarts == restarts
    assert result.agents["talker"].exit_code == 0  # stopped cleanly, not killed


@pytest.mark.slow
def test_a_slow_subscriber_gets_the_newest_message_and_counts_what_it_missed() -> None:
    g = Graph.from_dict(
        {
            "agents": {
                "stamper": {"kind": "graph_agents:Stamper", "params": {"rate": 1000}},
                "sloth": {
                    "kind": "graph_agents:Sloth",
                    "params": {"delay": 0.05, "count": 8},
                    "inputs": {"now": "stamper/now"},
                },
            }
        }
    )
    out = io.StringIO()
    result = run_graph(g, timeout=20, output=out)
    assert result.exit_code == 0, result.reason
    report: dict[str, Any] = json.loads(result.reason.split("stopped the graph: ", 1)[1])
    ages, seqs = report["ages"][1:], report["seqs"]
    # each message handled after a 50 ms nap is the newest one, not one queued 50 ms ago
    assert max(ages) < 0.025, report
    steps = [b - a for a, b in itertools.pairwise(seqs)]
    assert min(steps) >= 5, report  # up to 50 published per nap at 1 kHz, all but one dropped
    assert report["gaps"] == sum(s - 1 for s in steps)
    assert result.agents["sloth"].gaps["now"] >= report["gaps"]  # the launcher's count too


def test_a_service_answers_across_processes() -> None:
    g = Graph.from_dict(
        {
            "agents": {
                "walker": {"kind": "agents.examples:Walker", "rate": 20},
                "asker": {"kind": "graph_agents:Asker"},
            }
        }
    )
    result = run_graph(g, timeout=20, output=io.StringIO())
    assert result.reason == "agent 'asker' stopped the graph: ima/Pose2D from walker"


@pytest.mark.slow
def test_a_free_running_simulated_clock_stamps_with_simulated_time(tmp_path: Path) -> None:
    g = lockstep_graph("ipc", str(tmp_path / "tape.jsonl")).to_dict()
    g["lockstep"] = False
    g["agents"]["walker"]["params"]["steps"] = 10
    g["agents"]["walker"]["rate"] = g["agents"]["walker"]["params"]["rate"] = 50
    result = run_graph(Graph.from_dict(g), timeout=20, output=io.StringIO())
    assert result.exit_code == 0, result.reason
    tape = [json.loads(line) for line in (tmp_path / "tape.jsonl").read_text().splitlines()]
    poses = [t["stamp"] for t in tape if t["input"] == "in0"]
    assert poses == pytest.approx([k * 0.02 for k in range(1, len(poses) + 1)])
    assert 8 <= len(poses) <= 10
