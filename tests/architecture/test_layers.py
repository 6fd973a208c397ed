"""The house's layers hold: no import goes up a layer and no package has a module cycle.

The contracts are in ``pyproject.toml`` (``[tool.importlinter]``); this runs them as the
``lint-imports`` command would, so a violation fails the suite with import-linter's report.
"""

from __future__ import annotations

import os
from pathlib import Path

from importlinter.cli import lint_imports

ROOT = Path(__file__).resolve().parents[2]


def test_the_import_contracts_are_kept(capsys) -> None:
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        code = lint_imports(config_filename=str(ROOT / "pyproject.toml"), no_cache=True)
    finally:
        os.chdir(cwd)
    report = capsys.readouterr().out
    assert code == 0, report
    assert "BROKEN" not in report


def test_an_import_up_a_layer_breaks_the_contract(tmp_path: Path) -> None:
    """The check can fail: the same contracts on a copy of the tree where the framework imports
    a command."""
    import shutil
    import subprocess
    import sys

    for package in ("ima", "behaviors", "sequencer", "sims", "agents", "commands"):
        shutil.copytree(ROOT / package, tmp_path / package, ignore=shutil.ignore_patterns("*.yaml"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    errors = tmp_path / "ima" / "errors.py"
    errors.write_text(errors.read_text() + "\nimport commands.demo  # noqa\n")
    run = subprocess.run(
        [
            sys.executable,
            "-c",
            "import sys; from importlinter.cli import lint_imports_command;"
            " sys.exit(lint_imports_command())",
            "--no-cache",
        ],
        cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(tmp_path)},
        capture_output=True,
        text=True,
    )
    assert run.returncode != 0
    assert "ima.errors -> commands.demo" in run.stdout
