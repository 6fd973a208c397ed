"""Behaviours are plugged in as agents are: an ``ima.behaviors`` entry point names a
:class:`~behaviors.registry.BehaviorSpec`, and FSM files use it by name.

The plug-in is the package in ``tests/plugins/ima-hello-plugin``, installed by pip into a folder
of its own; a broken entry point is an ImaError naming it, and breaks no other behaviour.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import textwrap
from importlib.metadata import EntryPoint
from pathlib import Path

import pytest

from behaviors import registry
from behaviors.command import Command
from behaviors.perception import Perception
from behaviors.registry import BEHAVIOR_GROUP, BEHAVIORS, get_behavior
from ima.errors import ImaError

PLUGIN = Path(__file__).resolve().parents[1] / "plugins" / "ima-hello-plugin"
BUILT_IN = {"move_forward", "turn", "stop", "follow_heading", "potential_field"}


def test_the_built_in_behaviours_are_entry_points() -> None:
    from importlib.metadata import entry_points

    declared = {ep.name: ep.value for ep in entry_points(group=BEHAVIOR_GROUP)}
    assert set(declared) >= BUILT_IN
    assert all(declared[n].startswith("behaviors.builtin:") for n in BUILT_IN)
    assert set(BEHAVIORS) >= BUILT_IN and get_behavior("turn").name == "turn"


@pytest.fixture
def plugged(monkeypatch: pytest.MonkeyPatch) -> None:
    """The plug-in's entry points beside the built-in ones, its source on the path."""
    monkeypatch.syspath_prepend(str(PLUGIN))
    eps = dict(registry.group(BEHAVIOR_GROUP))
    for name in ("creep", "misnamed", "not_a_spec"):
        attr = name.upper()
        eps[name] = EntryPoint(name, f"ima_hello_plugin.creep:{attr}", BEHAVIOR_GROUP)
    monkeypatch.setattr(registry, "group", lambda name: eps)


def test_a_plugged_behaviour_is_found_by_name_and_steps(plugged: None) -> None:
    spec = get_behavior("creep")
    assert spec.kind == "behavior"
    params = spec.make_params({"v": 0.07})
    assert spec.step(Perception(), params, None) == (Command(0.07, 0.0), 0)
    assert spec.step(Perception(), params, 0) == (Command(0.07, 0.0), 1)
    assert get_behavior("move_forward").name == "move_forward"


def test_a_broken_entry_point_is_named_and_breaks_no_other(plugged: None) -> None:
    named = re.escape("'misnamed = ima_hello_plugin.creep:MISNAMED'")
    with pytest.raises(ImaError, match=named) as err:
        get_behavior("misnamed")
    assert "loads the behaviour 'crawl'" in str(err.value)
    with pytest.raises(ImaError, match=r"not a behaviors\.registry\.BehaviorSpec"):
        get_behavior("not_a_spec")
    assert get_behavior("creep").name == "creep"


def test_without_the_plugin_the_name_is_unknown() -> None:
    with pytest.raises(ImaError, match="unknown behaviour 'creep'") as err:
        get_behavior("creep")
    assert "move_forward" in (err.value.hint or "")


FSM = """\
ima_fsm: 1
world: fgh3
route: route1
tau: 0.333333
initial: e1
accepting: [e1]
states:
- name: e1
  behavior: {name: creep, params: {v: 0.07}}
  duration: {mean: 9.0, max: 10.0}
  distance: {mean: 0.6, max: 0.7}
  signature: {laser.front: 7.9}
transitions: []
end: {state: e1, guards: [], distance: {mean: 0.6, tolerance: 0.1}}
"""


@pytest.mark.slow
def test_an_installed_plugin_behaviour_is_used_by_an_fsm_file(tmp_path: Path) -> None:
    """pip installs the plug-in; a fresh interpreter reads an FSM file naming its behaviour."""
    source, site = tmp_path / "src", tmp_path / "site"
    shutil.copytree(PLUGIN, source)
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation",
         "--target", str(site), str(source)],
        check=True, capture_output=True,
    )  # fmt: skip
    fsm = tmp_path / "creep.fsm.yaml"
    fsm.write_text(FSM)
    script = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(site)!r})
        from behaviors.registry import get_behavior
        from sequencer.fsm.spec import read_fsm
        spec = read_fsm({str(fsm)!r})
        state = spec.states[0]
        behaviour = get_behavior(state.behavior.name)
        print(state.behavior.name, behaviour.make_params(state.behavior.params))
    """)
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "creep CreepParams(v=0.07)"
