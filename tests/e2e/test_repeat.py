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

from commands.harness.trial import Ending, TrialSpec, run_trial, trial_graph
from ima.graph import Graph
from ima.launcher import Launcher, LaunchResult
from ima.tap import Tap
from sequencer.fsm.events import describe

pytestmark = [pytest.mark.e2e, pytest.mark.slow]


def test_the_repeat_graph_drives_route1_to_its_target(route_models) -> None:
    said: list[str] = []
    res = run_trial(
        TrialSpec(route_models.fsm("route1"), "fgh3", "route1", seed=3),
        processes=True,
        on_change=lambda c: said.append(describe(c)),
    )
    assert res.ending is Ending.ROUTE_DONE, res.report
    assert res.success and res.final_error < 1.0, (res.final_error, said)
    assert any("start in e1" in s for s in said) and any("e1 -> e2" in s for s in said)


def test_a_swapped_fsm_file_drives_route2(route_models) -> None:
    """The same graph file; only the sequencer's ``fsm`` (and the start it implies) change."""
    res1 = run_trial(TrialSpec(route_models.fsm("route1"), "fgh3", "route1", seed=4))
    res2 = run_trial(TrialSpec(route_models.fsm("route2"), "fgh3", "route2", seed=4), True)
    assert res2.ending is Ending.ROUTE_DONE and res2.success, (res2.final_error, res2.changes)
    assert res1.success
    target_gap = np.hypot(res1.target[0] - res2.target[0], res1.target[1] - res2.target[1])
    assert target_gap > 5.0  # a different route, ending elsewhere
    assert res1.final is not None and res2.final is not None
    final_gap = np.hypot(res1.final[0] - res2.final[0], res1.final[1] - res2.final[1])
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
    graph = trial_graph(TrialSpec(route_models.fsm("route1"), "fgh3", "route1", seed=5))
    launcher = Launcher(_real_time(graph), io.StringIO())
    poses: list[tuple[float, float, float, float]] = []  # wall, t, x, y at 10 Hz
    tap = Tap(launcher.ends)
    tap.subscribe("simulator/pose", lambda m: poses.append((time.time(), m.header.stamp, m.x, m.y)))
    tap.start()
    result: list[LaunchResult] = []
    thread = threading.Thread(target=lambda: result.append(launcher.run(timeout=20.0)))
    thread.start()
    deadline = time.monotonic() + 120.0  # a loaded machine starts processes slowly
    seq = launcher.workers["sequencer"]
    while not (launcher.started and seq.proc is not None) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert launcher.started, "the graph did not start"
    time.sleep(5.0)  # driving the first corridor
    assert seq.proc is not None
    os.killpg(seq.proc.pid, signal.SIGKILL)
    killed = time.time()
    thread.join(40.0)
    tap.close()
    assert result and result[0].exit_code == 0, result[0].reason if result else "no result"
    assert result[0].agents["sequencer"].restarts == 1

    rows = np.asarray(sorted(poses, key=lambda r: r[1]))
    wall, t = rows[1:, 0], rows[1:, 1]
    v = np.hypot(*np.diff(rows[:, 2:4], axis=0).T) / np.diff(rows[:, 1])  # the true speed
    before = (wall > killed - 1.5) & (wall < killed - 0.2)
    assert np.all(v[before] > 0.15), "the base was not driving the route before the kill"
    t_kill = float(np.interp(killed, wall, t))
    stopped = t > t_kill + TIMEOUT + 0.3
    assert stopped.sum() > 20  # at least 2 s of simulated time after the stop (10 Hz)
    assert np.all(np.abs(v[stopped]) < 1e-6)
