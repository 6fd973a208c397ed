"""The deadman in a real process graph: kill the agent that commands the base, the base stops."""

from __future__ import annotations

import io
import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from ima.graph import Graph
from ima.launcher import Launcher, LaunchResult
from ima.tap import Tap

pytestmark = pytest.mark.e2e

TIMEOUT = 0.5


def deadman_graph() -> Graph:
    return Graph.from_dict({
        "graph": "deadman",
        "clock": "sim",
        "clock_owner": "sim",
        "agents": {
            "sim": {
                "kind": "simulator", "rate": 30,
                "params": {"world": "fgh3", "start": [3.0, 0.0, 0.0], "people": False,
                           "camera": False,
                           "rates": {"laser": 10, "sonar": 10, "odom": 10, "pose": 30}},
                "inputs": {"cmd": "drive/cmd"},
            },
            "cruise": {
                "kind": "agents.behavior.cruise:CruiseAgent",
                "params": {"v": 0.3, "rate": 10},
                # back only long after the test is over: the base must stop on its own
                "restart": {"policy": "on-failure", "max_restarts": 1, "backoff": 60.0},
            },
            "drive": {
                "kind": "drive", "rate": 20,
                "params": {"layers": ["auto"], "timeout": TIMEOUT},
                "inputs": {"auto": "cruise/cmd", "laser": "sim/laser", "sonar": "sim/sonar"},
            },
        },
    })  # fmt: skip


@pytest.mark.slow
def test_killing_the_commanding_agent_stops_the_simulated_base_within_the_timeout(
    tmp_path: Path,
) -> None:
    launcher = Launcher(deadman_graph(), io.StringIO())
    poses: list[tuple[float, float, float, float]] = []  # wall, t, x, y: every physics step
    tap = Tap(launcher.ends)
    tap.subscribe("sim/pose", lambda m: poses.append((time.time(), m.header.stamp, m.x, m.y)))
    tap.start()
    result: list[LaunchResult] = []
    thread = threading.Thread(target=lambda: result.append(launcher.run(timeout=12.0)))
    thread.start()
    deadline = time.monotonic() + 120.0  # a loaded machine starts processes slowly
    cruise = launcher.workers["cruise"]
    while not (launcher.started and cruise.proc is not None) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert launcher.started, "the graph did not start"
    time.sleep(3.0)  # driving at 0.3 m/s
    assert cruise.proc is not None
    os.killpg(cruise.proc.pid, signal.SIGKILL)
    killed = time.time()
    thread.join(40.0)
    tap.close()
    assert result and result[0].exit_code == 0, result[0].reason if result else "no result"
    assert result[0].agents["cruise"].restarts == 1  # crashed, restart pending when we stopped

    rows = np.asarray(sorted(poses, key=lambda r: r[1]))
    wall, t = rows[1:, 0], rows[1:, 1]
    v = np.hypot(*np.diff(rows[:, 2:4], axis=0).T) / np.diff(rows[:, 1])  # the true speed
    before = (wall > killed - 1.5) & (wall < killed - 0.2)
    assert np.all(np.abs(v[before] - 0.3) < 0.01), "the base was not driving before the kill"
    # the simulator's clock runs in real time here: map the kill onto it
    t_kill = float(np.interp(killed, wall, t))
    stopped = t > t_kill + TIMEOUT + 0.2  # the timeout, a drive tick and a physics step, latency
    assert stopped.sum() > 60  # at least 2 s of simulated time after the stop
    assert np.all(np.abs(v[stopped]) < 1e-6)
    moving_after = t[(t > t_kill) & (np.abs(v) > 1e-6)]
    assert len(moving_after) > 0 and moving_after.max() - t_kill <= TIMEOUT + 0.2
