"""A third-party package with an ``ima.agents`` entry point is usable by name, unchanged."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.e2e

PLUGIN = Path(__file__).resolve().parents[1] / "plugins" / "ima-hello-plugin"


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The plug-in installed by pip into a directory of its own (the venv stays untouched)."""
    work = tmp_path_factory.mktemp("plugin")
    source = work / "src"
    shutil.copytree(PLUGIN, source)
    target = work / "site"
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation",
         "--target", str(target), str(source)],
        check=True,
        capture_output=True,
    )  # fmt: skip
    assert list(target.glob("ima_hello_plugin-*.dist-info"))
    return target


@pytest.mark.slow
def test_a_plugin_agent_runs_by_its_entry_point_name(site: Path, tmp_path: Path) -> None:
    graph = tmp_path / "hello.yaml"
    graph.write_text(
        "graph: hello\nagents:\n  greeter:\n    kind: hello\n    params: {name: Scooter}\n"
        "  listener:\n    kind: listener\n    inputs: {words: greeter/greeting}\n"
    )
    env = dict(os.environ, PYTHONPATH=str(site))
    ima = Path(sys.executable).with_name("ima")
    done = subprocess.run(
        [str(ima), "launch", str(graph)], capture_output=True, text=True, env=env, timeout=30
    )
    assert done.returncode == 0, done.stdout + done.stderr
    assert "[greeter] INFO greeter: hello, Scooter" in done.stdout
    assert "agent 'greeter' stopped the graph: greeted" in done.stdout


def test_without_the_plugin_the_kind_is_unknown(tmp_path: Path) -> None:
    graph = tmp_path / "hello.yaml"
    graph.write_text("agents:\n  greeter:\n    kind: hello\n")
    ima = Path(sys.executable).with_name("ima")
    done = subprocess.run([str(ima), "launch", str(graph)], capture_output=True, text=True)
    assert done.returncode == 2
    assert "hello.yaml:3, key 'agents.greeter.kind': unknown agent kind 'hello'" in done.stderr
