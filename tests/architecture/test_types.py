"""The packages type-check: mypy over the files ``[tool.mypy]`` in ``pyproject.toml`` names, and
``ima/`` under ``--strict``.

Slow (a cold mypy run reads numpy's and OpenCV's stubs), so it runs in the marked suite and in
CI. A second case shows the check can fail: a module with a wrong annotation is reported.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from mypy import api

ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.slow


def _mypy(*args: str) -> tuple[str, int]:
    out, err, code = api.run(["--config-file", str(ROOT / "pyproject.toml"), *args])
    return out + err, code


def test_the_packages_type_check() -> None:
    report, code = _mypy(*(str(ROOT / p) for p in _configured()))
    assert code == 0, report


def test_the_framework_is_clean_under_strict() -> None:
    """``ima/``, what every agent and command builds on, passes ``mypy --strict``."""
    report, code = _mypy("--strict", str(ROOT / "ima"))
    assert code == 0, report


def test_strict_refuses_what_the_default_lets_through(tmp_path: Path) -> None:
    loose = tmp_path / "loose.py"
    loose.write_text("import json\n\ndef parse(text: str) -> dict[str, int]:\n"
                     "    return json.loads(text)\n")  # fmt: skip
    assert _mypy(str(loose))[1] == 0
    report, code = _mypy("--strict", str(loose))
    assert code == 1 and "no-any-return" in report, report


def test_a_wrong_annotation_is_reported(tmp_path: Path) -> None:
    bad = tmp_path / "bad.py"
    bad.write_text("def half(x: float) -> int:\n    return x / 2\n")
    report, code = _mypy(str(bad))
    assert code == 1 and "bad.py:2: error" in report, report


def _configured() -> list[str]:
    import tomllib

    doc = tomllib.loads((ROOT / "pyproject.toml").read_text())
    files = doc["tool"]["mypy"]["files"]
    assert files, "[tool.mypy] files lists the packages"
    return list(files)
