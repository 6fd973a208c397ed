"""A user's project folder with folders named like the framework's packages (``robots/``,
``agents/``, ``commands/``, ``sims/``) does not hide them from the agent processes."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.e2e

HERE = Path(__file__).resolve().parent
SHADOWS = ("robots", "agents", "commands", "sims", "behaviors", "sequencer")


def test_a_graph_launches_from_a_folder_whose_folders_share_the_packages_names(
    tmp_path: Path,
) -> None:
    for name in SHADOWS:
        (tmp_path / name).mkdir()
        (tmp_path / name / "__init__.py").write_text(
            f"raise ImportError('the user folder {name}/ was imported')\n"
        )
    graph = tmp_path / "ask.yaml"
    graph.write_text(
        "graph: ask\nagents:\n"
        "  asker: {kind: 'graph_agents:Asker'}\n"
        "  walker: {kind: 'agents.examples:Walker', rate: 20}\n"
    )
    env = dict(os.environ, PYTHONPATH=str(HERE))
    ima = Path(sys.executable).with_name("ima")
    done = subprocess.run(
        [str(ima), "launch", str(graph)],
        capture_output=True,
        text=True,
        env=env,
        cwd=tmp_path,
        timeout=60,
    )
    out = done.stdout + done.stderr
    assert "was imported" not in out and "Traceback" not in out, out
    assert done.returncode == 0, out
    assert "agent 'asker' stopped the graph" in out, out
