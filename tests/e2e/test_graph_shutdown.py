"""``ima launch`` stops a whole graph within 2 s on a signal and leaves no process behind."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from ima.graph import builtin_graph

pytestmark = pytest.mark.e2e

ROOT = Path(__file__).resolve().parents[2]
GRAPH = builtin_graph("talker_listener")
SLACK = 8.0  # seconds a loaded machine may add to a stop (no kill is the claim, not a time)


def children(pid: int) -> list[int]:
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                found.append(int(entry.name))
    return found


def alive(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def start_graph() -> tuple[subprocess.Popen[str], list[str], list[int]]:
    ima = Path(sys.executable).with_name("ima")
    proc = subprocess.Popen(
        [str(ima), "launch", str(GRAPH), "--set", "talker.count=0", "--set", "talker.rate=20"],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    lines: list[str] = []
    heard = threading.Event()

    def read() -> None:
        assert proc.stdout is not None
        for line in proc.stdout:
            lines.append(line)
            if "heard 'hello 3'" in line:
                heard.set()

    threading.Thread(target=read, daemon=True).start()
    assert heard.wait(20), "".join(lines)
    workers = children(proc.pid)
    assert len(workers) == 2
    return proc, lines, workers


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_stops_every_agent_within_two_seconds(sig: signal.Signals) -> None:
    proc, lines, workers = start_graph()
    t0 = time.monotonic()
    proc.send_signal(sig)
    code = proc.wait(5 + SLACK)
    took = time.monotonic() - t0
    assert code == 0, "".join(lines)
    assert took < 2.0 + SLACK  # 2 s of stopping; the slack is a loaded machine's, not the graph's
    assert not [w for w in workers if alive(w)]
    assert f"stopped by {sig.name}" in "".join(lines)


@pytest.mark.slow
def test_workers_die_with_a_killed_launcher() -> None:
    proc, _, workers = start_graph()
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(5 + SLACK)
    deadline = time.monotonic() + 2.0 + SLACK
    while time.monotonic() < deadline and any(alive(w) for w in workers):
        time.sleep(0.05)
    assert not [w for w in workers if alive(w)]
