"""The office network's taught models are package data: every route of the world, for the
careful and the joystick operators, found through importlib.resources and named by
pyproject's package-data rules, each a model of that route between its two places."""

from __future__ import annotations

import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

from sequencer.fsm.spec import read_fsm
from sequencer.learn.learned_on import read_learned_on
from sims.world_file import load_world

ROOT = Path(__file__).resolve().parents[2]
MODEL_FILES = ("fsm.yaml", "exemplar.npz", "learned_on.yaml")
OPERATORS = ("careful", "joystick")
OFFICE = load_world("office")


def _folder(operator: str, route: str) -> Path:
    return Path(str(resources.files("commands.networks") / "office" / operator / route))


@pytest.mark.parametrize("operator", OPERATORS)
@pytest.mark.parametrize("route", sorted(OFFICE.routes))
def test_every_route_has_its_model_in_the_package(operator: str, route: str) -> None:
    folder = _folder(operator, route)
    for name in MODEL_FILES:
        assert (folder / name).is_file(), folder / name
    info = read_learned_on(folder)
    assert info is not None and info.world == "office" and info.route == route
    assert OFFICE.route_between(info.origin, info.destination).name == route
    spec = read_fsm(folder / "fsm.yaml")
    assert len(spec.states) >= 1 + len(OFFICE.routes[route].turns)  # a state per turn at least
    with np.load(folder / "exemplar.npz") as exemplar:
        assert len(exemplar.files) > 0


def test_the_package_data_rules_name_every_model_file() -> None:
    rules = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    patterns = rules["package-data"]["commands.networks"]
    base = ROOT / "commands" / "networks"
    shipped = {p for pattern in patterns for p in base.glob(pattern)}
    files = {p for p in (base / "office").rglob("*") if p.is_file()}
    assert len(files) == len(OPERATORS) * len(OFFICE.routes) * len(MODEL_FILES)
    assert files <= shipped
