"""Shutdown: on SIGINT every agent's teardown runs, each within its own grace."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

pytestmark = pytest.mark.e2e

AGENTS = 61
SLACK = 10.0  # seconds a loaded machine may add to a stop


def graph_file(tmp: Path, lingers: dict[str, tuple[float, float]]) -> Path:
    """One talker and listeners, all tape-like Markers; ``lingers``: name -> (linger, grace)."""
    folder = tmp / "marks"
    folder.mkdir()
    agents: dict[str, dict[str, object]] = {}
    for i in range(AGENTS):
        name = f"tape{i:02d}"
        linger, grace = lingers.get(name, (0.2, 3.0))
        entry: dict[str, object] = {
            "kind": "runtime_agents:Marker",
            "params": {"folder": str(folder), "linger": linger, "talk": i == 0},
            "grace": grace,
        }
        if i:
            entry["inputs"] = {"words": "tape00/words"}
        agents[name] = entry
    path = tmp / "tapes.yaml"
    path.write_text(yaml.safe_dump({"graph": "tapes", "agents": agents}))
    return path


def launch(path: Path, tmp: Path) -> subprocess.Popen[str]:
    ima = Path(sys.executable).with_name("ima")
    env_path = str(Path(__file__).parent)
    import os

    env = dict(os.environ, PYTHONPATH=os.pathsep.join([env_path, os.environ.get("PYTHONPATH", "")]))
    return subprocess.Popen(
        [str(ima), "launch", str(path)],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
        cwd=tmp,
    )


@pytest.mark.slow
def test_sigint_runs_the_teardown_of_all_61_agents_each_within_its_grace(tmp_path: Path) -> None:
    # one agent closes its file slowly (2.5 s, more than the old fixed 1.5 s) within its 4 s
    path = graph_file(tmp_path, {"tape30": (2.5, 4.0)})
    marks = tmp_path / "marks"
    proc = launch(path, tmp_path)
    deadline = time.monotonic() + 120
    while len(list(marks.glob("*.up"))) < AGENTS and time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate()[0]
        time.sleep(0.1)
    assert len(list(marks.glob("*.up"))) == AGENTS
    t0 = time.monotonic()
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=60)
    took = time.monotonic() - t0
    closed = sorted(p.name for p in marks.iterdir() if not p.name.endswith(".up"))
    assert closed == [f"tape{i:02d}" for i in range(AGENTS)], out
    assert proc.returncode == 0 and "stopped by SIGINT" in out
    assert "killed" not in out
    assert 2.5 <= took < 4.0 + SLACK, took  # waited for the slow one (2.5 s), and no kill


@pytest.mark.slow
def test_an_agent_past_its_grace_is_killed_and_said_so(tmp_path: Path) -> None:
    global AGENTS
    many, AGENTS = AGENTS, 3
    try:
        path = graph_file(tmp_path, {"tape02": (5.0, 0.5)})
        marks = tmp_path / "marks"
        proc = launch(path, tmp_path)
        deadline = time.monotonic() + 60
        while len(list(marks.glob("*.up"))) < 3 and time.monotonic() < deadline:
            time.sleep(0.05)
        t0 = time.monotonic()
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=30)
        took = time.monotonic() - t0
    finally:
        AGENTS = many
    assert "agent 'tape02' did not stop within 0.5 s; killed" in out
    assert (marks / "tape00").exists() and (marks / "tape01").exists()
    assert not (marks / "tape02").exists()
    assert took < 3.0
