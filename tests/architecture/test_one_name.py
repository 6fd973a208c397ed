"""What fired is one enum, and the built-in behaviours are acted on by typed name.

The runtimes' transitions and the wire's state events share :class:`sequencer.fsm.events.Trigger`;
code that treats a ``stop`` or a ``move_forward`` state apart compares with
:class:`behaviors.registry.Builtin`, so a renamed behaviour is a broken import, not a silent
mismatch. A comparison with a built-in behaviour's name as a string literal is found here.
"""

from __future__ import annotations

import re
from pathlib import Path

from behaviors.builtin import FOLLOW_HEADING, MOVE_FORWARD, POTENTIAL_FIELD, STOP, TURN
from behaviors.registry import BEHAVIORS, Builtin
from sequencer.fsm import events

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("agents", "behaviors", "commands", "ima", "sequencer", "sims")
_NAMES = "|".join(re.escape(b.value) for b in Builtin if "_" in b.value)  # unmistakable
BY_STRING = re.compile(
    rf"""[!=]=\s*["']({_NAMES})["']|["']({_NAMES})["']\s*[!=]="""
    r"""|(behavior|name)\w*\s*[!=]=\s*["'](stop|turn)["']"""  # short words: only as a name
)


def behaviour_names_as_strings(text: str) -> list[int]:
    return [n for n, line in enumerate(text.splitlines(), 1) if BY_STRING.search(line)]


def test_built_in_behaviours_are_compared_by_typed_name() -> None:
    found = {
        str(path.relative_to(ROOT)): hits
        for package in PACKAGES
        for path in sorted((ROOT / package).rglob("*.py"))
        if (hits := behaviour_names_as_strings(path.read_text()))
    }
    assert found == {}


def test_the_check_finds_the_old_forms() -> None:
    old = [
        'if spec.name == "move_forward":',
        'standing = source.behavior.name == "stop"',
        'if going != "move_forward":',
        'if behavior == "turn":',
    ]
    assert [len(behaviour_names_as_strings(line)) for line in old] == [1, 1, 1, 1]
    assert behaviour_names_as_strings('elif key == "stop":  # the keyboard') == []
    assert behaviour_names_as_strings('if self._phase == "turn":  # the operator') == []


def test_the_typed_names_are_the_registered_ones() -> None:
    specs = (MOVE_FORWARD, TURN, STOP, FOLLOW_HEADING, POTENTIAL_FIELD)
    assert [s.name for s in specs] == list(Builtin)
    assert all(BEHAVIORS[b] is s for b, s in zip(Builtin, specs, strict=True))


def test_what_fired_is_one_enum() -> None:
    assert events.Fired is events.Trigger
    assert not [
        name
        for name, value in vars(events).items()
        if isinstance(value, type)
        and issubclass(value, events.enum.Enum)
        and value not in (events.Trigger, events.StopCode)
    ]
    assert {t for t in events.Trigger if t.fires} == events.FIRED
    assert {t.value for t in events.FIRED if t.ends} == {"end-guards", "end-distance"}


def test_the_heartbeat_says_which_behaviour_is_driven() -> None:
    from ima.messages import StateEvent

    beat = StateEvent(state="e1", evidence={"behavior": Builtin.MOVE_FORWARD.value})
    assert events.driven_behavior(beat) == Builtin.MOVE_FORWARD
    change = StateEvent(state="e2", previous="e1", trigger="guards", evidence={"behavior": "turn"})
    assert events.driven_behavior(change) is None  # a change is not a heartbeat
    assert events.driven_behavior(StateEvent(state="e1", evidence={"behavior": 3})) is None
