"""The repeat graph as real processes: the route is driven, a killed sequencer leaves the base
stopped by the deadman, and another FSM file in the same graph drives another route."""

from __future__ import annotations

import io
import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from commands.run import RunPlan, repeat_graph, run_route
from ima.graph import Graph
from ima.launcher import Launcher, LaunchResult

pytestmark = [pytest.mark.e2e, pytest.mark.slow]


def test_the_repeat_graph_drives_route1_to_its_target(route_models) -> None:
    out = io.StringIO()
    res = run_route(RunPlan(fsm=route_models.fsm("route1"), seed=3), out=out)
    assert res.exit_code == 0, res.reason
    assert res.reached and res.error < 1.0, (res.error, out.getvalue())
    assert "route done" in res.reason
    lines = out.getvalue().splitlines()
    assert any("start in e1" in s for s in lines) and any("e1 -> e2" in s for s in lines)


def test_a_swapped_fsm_file_drives_route2(route_models) -> None:
    """The same graph file; only the sequencer's ``fsm`` (and the start it implies) change."""
    res1 = run_route(RunPlan(fsm=route_models.fsm("route1"), seed=4, inline=True), io.StringIO())
    res2 = run_route(RunPlan(fsm=route_models.fsm("route2"), seed=4), io.StringIO())
    assert res2.exit_code == 0 and res2.reached, (res2.error, res2.states)
    assert res1.reached
    target_gap = np.hypot(res1.target[0] - res2.target[0], res1.target[1] - res2.target[1])
    assert target_gap > 5.0  # a different route, ending elsewhere
    final_gap = np.hypot(res1.final[0] - res2.final[0], res1.final[1] - res2.final[1])  # type: ignore[index]
    assert final_gap > 5.0


TIMEOUT = 0.5  # the drive's deadman in sim-repeat.yaml


def _real_time(graph: Graph) -> Graph:
    """The repeat graph paced by the simulator in real time (no lockstep, so the others run on
    when one process dies), the sequencer's restart held off beyond the test."""
    d = graph.to_dict()
    d["lockstep"] = False
    d["agents"]["sequencer"]["restart"] = {"policy": "on-failure", "max_restarts": 1,
                                           "backoff": 60.0}  # fmt: skip
    return Graph.from_dict(d)


def test_killing_the_sequencer_leaves_the_base_stopped_by_the_deadman(
    route_models, tmp_path: Path
) -> None:
    trace = tmp_path / "trace.csv"
    graph, _ = repeat_graph(RunPlan(fsm=route_models.fsm("route1"), seed=5), trace)
    launcher = Launcher(_real_time(graph), io.StringIO())
    result: list[LaunchResult] = []
    thread = threading.Thread(target=lambda: result.append(launcher.run(timeout=20.0)))
    thread.start()
    deadline = time.monotonic() + 30.0
    seq = launcher.workers["sequencer"]
    while not (launcher.started and seq.proc is not None) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert launcher.started, "the graph did not start"
    time.sleep(5.0)  # driving the first corridor
    assert seq.proc is not None
    os.killpg(seq.proc.pid, signal.SIGKILL)
    killed = time.time()
    thread.join(40.0)
    assert result and result[0].exit_code == 0, result[0].reason if result else "no result"
    assert result[0].agents["sequencer"].restarts == 1

    rows = np.loadtxt(trace, delimiter=",", ndmin=2)
    wall, t, v = rows[:, 0], rows[:, 1], rows[:, 5]
    before = (wall > killed - 1.5) & (wall < killed - 0.2)
    assert np.all(v[before] > 0.15), "the base was not driving the route before the kill"
    t_kill = float(np.interp(killed, wall, t))
    stopped = t > t_kill + TIMEOUT + 0.3
    assert stopped.sum() > 60  # at least 2 s of simulated time after the stop
    assert np.all(np.abs(v[stopped]) < 1e-6)
