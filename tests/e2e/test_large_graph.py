"""A large graph starts on few cores, and a graph's own start timeout is the one kept."""

from __future__ import annotations

import io
import threading
import time
from pathlib import Path

import pytest
from large_graph import large_graph

from ima.graph import Graph
from ima.launcher import Launcher, LaunchResult
from ima.stop import StopKind

pytestmark = pytest.mark.e2e


def start_then_stop(launcher: Launcher, timeout: float) -> tuple[bool, LaunchResult]:
    results: list[LaunchResult] = []
    thread = threading.Thread(target=lambda: results.append(launcher.run(timeout=timeout)))
    thread.start()
    while thread.is_alive() and not launcher.started:
        time.sleep(0.1)
    started = launcher.started
    launcher.signalled = "SIGTERM"
    thread.join(120)
    assert results, "the launcher did not return"
    return started, results[0]


@pytest.mark.slow
def test_sixty_one_agents_of_the_real_kinds_start_and_stop(route_models, tmp_path: Path) -> None:
    graph = large_graph(route_models.fsm("route1"))
    assert len(graph.agents) == 61
    out = io.StringIO()
    launcher = Launcher(graph, out)
    assert launcher.start_timeout >= 61  # the default grows with the graph
    t0 = time.monotonic()
    started, result = start_then_stop(launcher, timeout=600)
    print(f"\n61 agents ready in {time.monotonic() - t0:.1f} s")
    assert started, (result.reason, out.getvalue()[-3000:])
    assert result.stop.kind is StopKind.SIGNAL, result.reason
    assert all(a.exit_code == 0 for a in result.agents.values()), result.agents


def test_a_graphs_start_timeout_is_the_one_the_launcher_and_its_agents_keep(
    tmp_path: Path,
) -> None:
    data = {
        "graph": "slow-start",
        "start_timeout": 0.1,
        "agents": {
            "talker": {"kind": "talker"},
            "listener": {"kind": "listener", "inputs": {"words": "talker/words"}},
        },
    }
    launcher = Launcher(Graph.from_dict(data), io.StringIO())
    assert launcher.start_timeout == 0.1
    started, result = start_then_stop(launcher, timeout=60)
    # two interpreters are not ready in a tenth of a second: the graph's own bound, not the default
    assert not started and result.stop.kind is StopKind.NOT_READY, result.reason
    assert "after 0.1 s" in result.reason
