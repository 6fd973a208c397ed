"""Learned FSMs of the simulated routes, taught and learned once per test session.

``route_models.fsm("route1")`` records five scripted trials of the route (``ima teach``'s
plan: careful operator, seeds 0-4, lockstep) and learns them (``ima learn``'s pipeline with its
defaults) into a session temporary folder, then returns the FSM file; a second call for the same
world and route returns the same file. About 40 s per route on this machine: mark tests that use
it ``slow``.
"""

from __future__ import annotations

import io
import warnings
from pathlib import Path

import pytest

from commands.teach import TeachPlan, teach
from sequencer.learn.dataset import load_trials
from sequencer.learn.model import write_model
from sequencer.learn.pipeline import learn


class RouteModels:
    def __init__(self, root: Path) -> None:
        self.root = root
        self._fsm: dict[tuple[str, str], Path] = {}

    def data(self, route: str = "route1", world: str = "fgh3") -> Path:
        return self.root / world / route / "data"

    def fsm(self, route: str = "route1", world: str = "fgh3", trials: int = 5) -> Path:
        key = (world, route)
        if key not in self._fsm:
            data = self.data(route, world)
            plan = TeachPlan(world=world, route=route, trials=trials, operator="careful", out=data)
            results = teach(plan, stream=io.StringIO())
            assert all(r.reached for r in results), [r.line() for r in results]
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                result = learn(load_trials(data))
            folder = self.root / world / route  # fsm.yaml, exemplar.npz: a model folder
            self._fsm[key] = write_model(result, folder, report=False)
        return self._fsm[key]


@pytest.fixture(scope="session")
def route_models(tmp_path_factory: pytest.TempPathFactory) -> RouteModels:
    """Teach-and-learn on demand, once per (world, route) per session."""
    return RouteModels(tmp_path_factory.mktemp("route-models"))
