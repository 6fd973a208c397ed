"""An FSM file is data: a file that names ``os.system`` anywhere is refused and nothing runs."""

from __future__ import annotations

import os
from dataclasses import replace
from pathlib import Path

import pytest

from ima.errors import ImaError
from sequencer.features.detectors import DetectorSpec
from sequencer.fsm.runtime import FsmRuntime
from sequencer.fsm.spec import BehaviorRef, EndSpec, FsmSpec, StateSpec, TransitionSpec, read_fsm

GOOD = """\
ima_fsm: 1
world: fgh3
route: route1
tau: 0.333333
initial: e1
accepting: [e2]
states:
- name: e1
  behavior: {name: move_forward, params: {v: 0.25}}
  duration: {mean: 30.0, max: 33.0}
  distance: {mean: 7.3, max: 7.5}
  signature: {laser.front: 7.9}
- name: e2
  behavior: {name: stop, params: {}}
  duration: {mean: 1.0, max: 1.0}
  distance: {mean: 0.0, max: 0.0}
  signature: {laser.front: 2.0}
transitions:
- source: e1
  dest: e2
  boundary: 1
  vote: 0.5
  guards:
  - {feature: laser.front, form: level, level: 4.0, direction: falling, before: 8.0, after: 2.0,
     tolerance: 0.2, smoothing: 3, confirm: 2, weight: 1.0}
end: {state: e2, guards: [], distance: {mean: 0.0, tolerance: 0.1}}
"""

EVIL = {
    "behaviour": ("name: move_forward, params", "name: os.system, params"),
    "callback": ("  signature: {laser.front: 7.9}", "  signature: {laser.front: 7.9}\n"
                 "  on_enter: os.system"),
    "guard feature": ("feature: laser.front, form", "feature: os.system, form"),
    "detector form": ("form: level", "form: os.system"),
    "top-level callback": ("initial: e1", "initial: e1\nafter_state_change: os.system"),
}  # fmt: skip


@pytest.fixture
def no_system(monkeypatch: pytest.MonkeyPatch) -> list[str]:
    calls: list[str] = []
    monkeypatch.setattr(os, "system", lambda cmd: calls.append(cmd) or 0)
    return calls


def test_the_good_file_runs(tmp_path: Path):
    path = tmp_path / "fsm.yaml"
    path.write_text(GOOD)
    rt = FsmRuntime(read_fsm(path))
    for k in range(12):
        rt.update({"laser.front": 8.0 if k < 5 else 2.0}, 0.0, k / 3)
    assert rt.done is not None and rt.done.kind == "end-distance"


@pytest.mark.parametrize("where", list(EVIL))
def test_a_file_naming_os_system_is_refused_at_load(
    tmp_path: Path, no_system: list[str], where: str
):
    old, new = EVIL[where]
    assert old in GOOD
    path = tmp_path / "fsm.yaml"
    path.write_text(GOOD.replace(old, new, 1))
    with pytest.raises(ImaError) as err:
        FsmRuntime(read_fsm(path))
    assert err.value.file == str(path) and err.value.line is not None
    assert no_system == []


def _spec(**state_changes: object) -> FsmSpec:
    guard = DetectorSpec("laser.front", "level", 4.0, "falling", 8.0, 2.0, 0.2)
    s1 = StateSpec("e1", BehaviorRef("move_forward", {"v": 0.2}), {"max": 1}, {"max": 1}, {})
    s2 = StateSpec("e2", BehaviorRef("stop", {}), {"max": 1}, {"max": 1}, {})
    s1 = replace(s1, **state_changes)  # type: ignore[arg-type]
    return FsmSpec(
        "w",
        "r",
        1 / 3,
        s1.name,
        ("e2",),
        (s1, s2),
        (TransitionSpec(s1.name, "e2", 1, 0.5, (guard,)),),
        EndSpec("e2", (), 0.0, 0.1),
    )


@pytest.mark.parametrize(
    "changes",
    [
        {"behavior": BehaviorRef("os.system", {})},
        {"behavior": BehaviorRef("move_forward", {"command": "os.system"})},
        {"name": "os.system"},
        {"signature": {"os.system": 1.0}},
    ],
    ids=["behaviour", "behaviour param", "state name", "signature"],
)
def test_a_spec_built_in_code_is_checked_by_the_runtime_too(
    no_system: list[str], changes: dict[str, object]
):
    with pytest.raises(ImaError):
        FsmRuntime(_spec(**changes))
    assert no_system == []
