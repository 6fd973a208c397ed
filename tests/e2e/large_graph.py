"""A large graph of the real agent kinds: the repeat graph's simulator and judge, its chain of
features, sequencer, motor schema and drive 14 times over (one drive drives the base, the
others' commands go nowhere) and three more judges: 61 agents, 61 processes."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from commands.harness.trial import TrialSpec, trial_graph
from ima.graph import Graph

CHAIN = ("features", "sequencer", "schema", "drive")


def _renamed(source: str, k: int) -> str:
    agent, _, output = source.partition("/")
    return f"{agent}{k}/{output}" if agent in CHAIN else source


def large_graph(fsm: Path, chains: int = 14, judges: int = 4, lockstep: bool = True) -> Graph:
    """``1 + 4 * chains + judges`` agents (61 by default) on the learned route ``fsm``."""
    data = trial_graph(TrialSpec(fsm, "fgh3", "route1")).to_dict()
    agents: dict[str, Any] = data["agents"]
    for k in range(1, chains):
        for name in CHAIN:
            entry = json.loads(json.dumps(agents[name]))
            for i, source in entry["inputs"].items():
                if isinstance(source, str):
                    entry["inputs"][i] = _renamed(source, k)
                else:
                    source["from"] = _renamed(source["from"], k)
            agents[f"{name}{k}"] = entry
    for k in range(1, judges):
        agents[f"judge{k}"] = json.loads(json.dumps(agents["judge"]))
    data["lockstep"] = lockstep
    return Graph.from_dict(data)
