"""Small worlds built in the tests, with analytic answers."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest
from sim_worlds import BOX

from sims.world import World
from sims.world_file import load_world


@pytest.fixture
def write_world(tmp_path: Path) -> Callable[[str], Path]:
    def write(text: str, name: str = "world.yaml") -> Path:
        path = tmp_path / name
        path.write_text(text)
        return path

    return write


@pytest.fixture
def box(write_world: Callable[[str], Path]) -> World:
    """A 10 m x 6 m room, painted walls of a known colour."""
    return load_world(write_world(BOX.format(colour="[40, 160, 60]")))
