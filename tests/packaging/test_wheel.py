"""The project as a user installs it: a wheel, into a fresh virtual environment, not editable.

Graphs, worlds and robot descriptions are package data; a wheel install must find them without
the source tree. This builds the wheel, installs it with its dependencies into a new venv and
runs a short teach, learn and evaluate from an empty folder.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import venv
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]


def run(cmd: list[str], cwd: Path, env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    done = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=900)
    assert done.returncode in (0, 1), f"{cmd}: {done.returncode}\n{done.stdout}\n{done.stderr}"
    return done


def test_a_wheel_install_teaches_learns_and_evaluates(tmp_path: Path) -> None:
    dist = tmp_path / "dist"
    build = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
         "-w", str(dist), str(ROOT)],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert build.returncode == 0, build.stderr
    (wheel,) = dist.glob("ima_scooter-*.whl")
    env_dir = tmp_path / "venv"
    venv.create(env_dir, with_pip=True)
    bin_dir = env_dir / "bin"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env["PATH"] = f"{bin_dir}{os.pathsep}{env['PATH']}"
    install = subprocess.run(
        [str(bin_dir / "python"), "-m", "pip", "install", "-q", str(wheel)],
        capture_output=True, text=True, timeout=900, env=env,
    )  # fmt: skip
    assert install.returncode == 0, install.stderr
    work = tmp_path / "work"
    work.mkdir()
    where = run([str(bin_dir / "python"), "-c", "import ima, commands; print(ima.__file__)"],
                work, env)  # fmt: skip
    assert str(env_dir) in where.stdout  # the installed package, not the source tree
    ima = str(bin_dir / "ima")
    run([ima, "teach", "--trials", "2", "--out", "data", "--no-camera"], work, env)
    assert len(list((work / "data").glob("trial_*.mcap"))) == 2
    run([ima, "learn", "data", "--out", "model"], work, env)
    assert (work / "model" / "fsm.yaml").is_file()
    done = run(
        [ima, "evaluate", "--fsm", "model/fsm.yaml", "--trials", "1", "--policy", "learned",
         "--json"],
        work, env,
    )  # fmt: skip
    summary = json.loads(done.stdout.strip().splitlines()[-1])
    assert summary["trials"] == 1 and summary["policy"] == "learned"
