"""A worker rebuilds the launcher's graph with stand-ins for the kinds it does not run: the same
order and connections, and none of the other kinds' modules imported."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from ima.graph import Graph, builtin_graph, load_graph
from ima.stand_in import declarations, standing_in

GRAPHS = ["sim-drive", "sim-teach", "sim-repeat", "walker_sim", "zenoh-repeat"]


def shape(graph: Graph) -> dict[str, object]:
    return {
        "order": graph.order,
        "agents": {
            n: (
                a.kind,
                a.rate,
                a.host,
                [(c.input, c.address, c.policy, c.depth) for c in a.inputs.values()],
            )
            for n, a in graph.agents.items()
        },
        "clock": (graph.clock, graph.clock_owner, graph.lockstep),
    }


@pytest.mark.parametrize("name", GRAPHS)
def test_every_agent_sees_the_launchers_graph(name: str) -> None:
    graph = load_graph(builtin_graph(name))
    data, kinds = graph.to_dict(), declarations(graph)
    for agent, spec in graph.agents.items():
        with standing_in(data, kinds, spec.kind):
            rebuilt = Graph.from_dict(data)
        assert shape(rebuilt) == shape(graph), agent
        assert rebuilt.agents[agent].cls is spec.cls  # its own class, the real one
        assert rebuilt.agents[agent].params == spec.params
        others = [a for a in rebuilt.agents.values() if a.kind != spec.kind]
        assert all(a.cls.__name__.startswith("StandIn[") for a in others), agent


def test_a_graph_with_a_bypass_is_still_refused_with_stand_ins() -> None:
    graph = load_graph(builtin_graph("sim-drive"))
    data, kinds = graph.to_dict(), declarations(graph)
    data["agents"]["sim"]["inputs"]["cmd"] = {
        "from": "avoid/cmd",
        "policy": "latest",
        "depth": 1,
    }  # past the drive
    with standing_in(data, kinds, "simulator"), pytest.raises(Exception, match="unsafe wiring"):
        Graph.from_dict(data)


def test_a_drive_process_imports_neither_the_simulator_nor_the_sequencer(tmp_path: Path) -> None:
    graph = load_graph(builtin_graph("sim-repeat"))
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"graph": graph.to_dict(), "kinds": declarations(graph)}))
    code = (
        "import json, sys\n"
        "from ima.worker import _graph_of\n"
        f"g = _graph_of(json.load(open({str(spec)!r})), 'drive')\n"
        "print(json.dumps(sorted(m for m in sys.modules if m.startswith('agents'))))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    loaded = json.loads(out.stdout.splitlines()[-1])
    assert "agents.resource.drive" in loaded
    for other in ("agents.resource.simulator", "agents.sequence.fsm_agent",
                  "agents.environment.features", "agents.behavior.motor_schema"):  # fmt: skip
        assert other not in loaded, loaded
