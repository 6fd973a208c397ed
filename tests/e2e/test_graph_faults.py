"""Faults in a lockstep process graph: a killed agent is stepped around at once, restarts
and rejoins; a restarted agent gets its endpoints back."""

from __future__ import annotations

import io
import json
import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from ima.graph import Graph
from ima.launcher import Launcher, LaunchResult

pytestmark = pytest.mark.e2e

RATE = 50.0


def lockstep_graph(tmp: Path, transport: str) -> Graph:
    return Graph.from_dict(
        {
            "graph": "lockstep-fault",
            "clock": "sim",
            "clock_owner": "ticker",
            "lockstep": True,
            "transport": transport,
            "insecure": transport == "tcp",  # loopback tcp without keys: said so
            "agents": {
                "ticker": {
                    "kind": "runtime_agents:Ticker",
                    "params": {"rate": RATE, "trace": str(tmp / "trace.csv")},
                },
                "relay": {
                    "kind": "runtime_agents:Relay",
                    "params": {"starts": str(tmp / "starts")},
                    "inputs": {"pose": "ticker/pose"},
                    "restart": {"policy": "on-failure", "max_restarts": 2, "backoff": 0.1},
                },
                "counter": {
                    "kind": "runtime_agents:Counter",
                    "params": {"out": str(tmp / "count.json")},
                    "inputs": {"cmd": "relay/cmd"},
                },
            },
        }
    )


def read_json(path: Path) -> dict[str, float]:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return {"count": 0, "last": 0.0, "widest": 0.0}


def trace(path: Path) -> np.ndarray:
    return np.loadtxt(path, delimiter=",", ndmin=2) if path.exists() else np.zeros((0, 3))


def wait_for(what, timeout: float) -> bool:  # type: ignore[no-untyped-def]
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if what():
            return True
        time.sleep(0.02)
    return False


@pytest.mark.slow
@pytest.mark.parametrize("transport", ["ipc", "tcp"])
def test_a_killed_lockstep_agent_stalls_nobody_and_rejoins(tmp_path: Path, transport: str) -> None:
    launcher = Launcher(lockstep_graph(tmp_path, transport), io.StringIO())
    results: list[LaunchResult] = []
    thread = threading.Thread(target=lambda: results.append(launcher.run(timeout=30)))
    thread.start()
    counted = tmp_path / "count.json"
    try:
        assert wait_for(lambda: read_json(counted)["count"] >= 200, 20)
        relay = launcher.workers["relay"].proc
        assert relay is not None
        os.kill(relay.pid, signal.SIGKILL)
        killed_at = time.monotonic()
        starts = tmp_path / "starts"
        assert wait_for(lambda: len(starts.read_text().split()) == 2, 10)
        heard = read_json(counted)["count"]
        assert wait_for(lambda: read_json(counted)["count"] >= heard + 200, 10)  # rejoined
        rejoined_after = time.monotonic() - killed_at
    finally:
        launcher.signalled = "SIGTERM"
        thread.join(15)
    assert results and results[0].exit_code == 0, results[0].reason if results else "none"
    assert results[0].agents["relay"].restarts == 1
    steps = trace(tmp_path / "trace.csv")
    assert np.array_equal(steps[:, 0], np.arange(1, len(steps) + 1))  # no step skipped
    assert np.allclose(np.diff(steps[:, 1]), 1 / RATE)  # simulated time moves evenly
    stall = float(np.diff(steps[:, 2]).max())  # the longest wall time between two steps
    widest = read_json(counted)["widest"] / RATE  # simulated seconds the counter went without
    print(f"\n{transport}: longest step {stall * 1000:.0f} ms, counter's gap {widest:.2f} s of "
          f"simulated time, rejoined {rejoined_after:.2f} s after the kill")  # fmt: skip
    assert stall < 0.5, stall  # lockstep_timeout is 5 s: nobody waited for the dead agent
    assert widest > 0.1  # the relay really was gone for a while, and the counter heard no one


GO_ON = 200  # steps the graph must make once a frozen agent goes on


def steps_between(steps: np.ndarray, t0: float, t1: float) -> int:
    """How many steps the clock owner made between wall times ``t0`` and ``t1``."""
    return int(((steps[:, 2] > t0) & (steps[:, 2] < t1)).sum())


@pytest.mark.slow
@pytest.mark.parametrize("frozen", ["relay", "ticker"])
def test_a_frozen_lockstep_agent_holds_the_clock_and_the_graph_goes_on_in_step(
    tmp_path: Path, frozen: str
) -> None:
    """SIGSTOP for three times ``lockstep_timeout``: nobody steps without the frozen agent (the
    clock owner makes no step while a participant is stopped, and a stopped owner is not left
    behind), then after SIGCONT every agent goes on together, every step once."""
    data = lockstep_graph(tmp_path, "ipc").to_dict()
    data["lockstep_timeout"] = 1.0
    data["agents"]["counter"]["params"]["every"] = 1  # its count exact when read
    launcher = Launcher(Graph.from_dict(data), io.StringIO())
    results: list[LaunchResult] = []
    thread = threading.Thread(target=lambda: results.append(launcher.run(timeout=60)))
    thread.start()
    counted = tmp_path / "count.json"
    try:
        assert wait_for(lambda: read_json(counted)["count"] >= 200, 30)
        proc = launcher.workers[frozen].proc
        assert proc is not None
        os.killpg(proc.pid, signal.SIGSTOP)
        stopped_at = time.monotonic()
        time.sleep(3.0)
        heard_frozen = read_json(counted)["count"]
        # read before the signal: the agents may step before this thread runs again
        continued_at = time.monotonic()
        os.killpg(proc.pid, signal.SIGCONT)
        assert wait_for(lambda: read_json(counted)["count"] >= heard_frozen + GO_ON + 1, 20)
    finally:
        launcher.signalled = "SIGTERM"
        thread.join(15)
    assert not thread.is_alive()
    assert results and results[0].exit_code == 0, results[0].reason if results else "none"
    assert results[0].agents[frozen].restarts == 0
    steps = trace(tmp_path / "trace.csv")
    assert np.array_equal(steps[:, 0], np.arange(1, len(steps) + 1))  # no step skipped
    # at most the steps already under way when the signal came; then nothing for 3 s
    held = steps_between(steps, stopped_at + 0.2, continued_at)
    assert held == 0, held
    # the counter heard GO_ON + 1 twists after the continue; at most one of them answered a
    # step made before it (the step a frozen relay had not yet passed on)
    assert steps_between(steps, continued_at, continued_at + 60) >= GO_ON
    count = read_json(counted)
    # the counter heard every step's twist once: it did not fall behind the clock for good
    assert count["widest"] == 1.0, count


@pytest.mark.slow
def test_the_launchers_stop_ends_a_lockstep_graph_with_a_frozen_agent(tmp_path: Path) -> None:
    data = lockstep_graph(tmp_path, "ipc").to_dict()
    data["agents"]["relay"]["grace"] = 1.0
    launcher = Launcher(Graph.from_dict(data), io.StringIO())
    results: list[LaunchResult] = []
    thread = threading.Thread(target=lambda: results.append(launcher.run(timeout=60)))
    thread.start()
    try:
        assert wait_for(lambda: read_json(tmp_path / "count.json")["count"] >= 100, 30)
        relay = launcher.workers["relay"].proc
        assert relay is not None
        os.killpg(relay.pid, signal.SIGSTOP)
        time.sleep(1.5)
        pids = [w.proc.pid for w in launcher.workers.values() if w.proc is not None]
    finally:
        launcher.signalled = "SIGTERM"
        thread.join(20)
    assert not thread.is_alive()
    assert results and results[0].exit_code == 0
    for pid in pids:  # every agent's process is gone, the frozen one too
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)
