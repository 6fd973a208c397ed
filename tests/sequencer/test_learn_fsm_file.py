"""The FSM file: round trip, every validation error, nothing ever imported."""

from __future__ import annotations

import itertools

import pytest
import yaml
from synthetic import make_trials

from ima.errors import ImaError
from sequencer.fsm.spec import parse_fsm, read_fsm
from sequencer.fsm.writer import fsm_to_dict
from sequencer.learn.compile import compile_chain, write_fsm
from sequencer.learn.pipeline import learn


@pytest.fixture(scope="module")
def data():
    return fsm_to_dict(
        compile_chain(learn(make_trials(4, seed=7, frames=False, spurious=None)).chain)
    )


def _text(d):
    return yaml.safe_dump(d, sort_keys=False)


def test_round_trip(data, tmp_path):
    path = tmp_path / "fsm.yaml"
    path.write_text(_text(data))
    spec = read_fsm(path)
    assert [s.behavior.name for s in spec.states] == ["move_forward", "turn", "move_forward"]
    t = spec.transitions[0]
    g = data["transitions"][0]["guards"][0]
    assert t.guards[0].feature == g["feature"] and t.guards[0].level == g["level"]
    assert spec.tau == pytest.approx(1 / 3, abs=1e-6)
    again = parse_fsm(_text(data))
    assert again == spec
    profile = spec.states[0].profile
    assert profile is not None
    # the two ends of the episode, and eight bins between them placed by distance driven
    assert profile.at[0] == 0.0 and profile.at[-1] == pytest.approx(1.0, abs=1e-3)
    assert profile.at[1:-1] == pytest.approx([(2 * i + 1) / 16 for i in range(8)], abs=0.06)
    assert set(profile.features) == set(spec.states[0].signature)
    # a learned vote needs two of its guards wherever it has two
    assert [t.agree for t in spec.transitions] == [min(2, len(t.guards)) for t in spec.transitions]
    assert spec.end.agree == max(1, min(2, len(spec.end.guards)))
    assert all(len(v) == len(profile.at) for v in profile.features.values())


def test_a_state_without_a_profile_still_loads(data):
    bare = _mutate(data, ("states", 0, "profile"), KeyError)
    assert parse_fsm(_text(bare)).states[0].profile is None


def _mutate(data, path, value):
    import copy

    d = copy.deepcopy(data)
    node = d
    for k in path[:-1]:
        node = node[k]
    if value is KeyError:
        del node[path[-1]]
    else:
        node[path[-1]] = value
    return d


CASES = [
    (("ima_fsm",), 2, "unsupported FSM file version", "ima_fsm"),
    (
        ("states", 0, "behavior", "name"),
        "os.system",
        "unknown behaviour 'os.system'",
        "states[0].behavior.name",
    ),
    (("states", 0, "callback"), "os.system", "unknown key 'callback'", "states[0].callback"),
    (
        ("transitions", 0, "guards", 0, "feature"),
        "os.system",
        "unknown feature 'os.system'",
        "transitions[0].guards[0].feature",
    ),
    (("transitions", 0, "guards", 0, "form"), "eval", "must be 'level' or 'change'", None),
    (("transitions", 0, "guards", 0, "direction"), "up", "must be 'rising' or 'falling'", None),
    (("transitions", 0, "guards", 0, "tolerance"), -1.0, "greater than or equal to 0", None),
    (("transitions", 0, "guards", 0, "confirm"), 0, "greater than or equal to 1", None),
    (("transitions", 0, "guards", 0, "level"), "high", "must be a valid number", None),
    (("transitions", 0, "dest"), "e9", "unknown state 'e9'", "transitions[0].dest"),
    (("transitions", 0, "vote"), 0.0, "greater than 0", None),
    (("initial",), "nowhere", "unknown state 'nowhere'", "initial"),
    (("tau",), 0.0, "greater than 0", "tau"),
    (("end", "distance", "mean"), KeyError, "missing required key 'mean'", "end.distance.mean"),
    (("states", 1, "behavior", "params"), {"omega": "fast"}, "omega", None),
    (("world",), KeyError, "missing required key 'world'", None),
    (("states", 0, "profile", "at"), [0.5, 0.25], "strictly ascending", "states[0].profile.at"),
    (
        ("states", 0, "profile", "at"),
        [0.5, 1.5],
        "less than or equal to 1",
        "states[0].profile.at[1]",
    ),
    (("states", 0, "profile", "features"), {"os.system": [1.0]}, "unknown feature", None),
    (("states", 0, "profile", "features"), {"laser.front": [1.0]}, "1 values for", None),
    (("states", 0, "profile", "features"), {}, "must not be empty", "states[0].profile.features"),
    (("transitions", 0, "agree"), 99, "more than the transition's", "transitions[0].agree"),
    (("transitions", 0, "agree"), 0, "greater than or equal to 1", "transitions[0].agree"),
]


@pytest.mark.parametrize(("path", "value", "message", "key"), CASES)
def test_each_validation_error(data, path, value, message, key):
    bad = _text(_mutate(data, path, value))
    with pytest.raises(ImaError, match=message) as err:
        parse_fsm(bad, "route1/fsm.yaml")
    assert err.value.file == "route1/fsm.yaml"
    assert err.value.line is not None
    if key is not None:
        assert err.value.key == key


def test_line_numbers_point_at_the_key(data):
    bad = _text(_mutate(data, ("transitions", 0, "guards", 0, "form"), "eval"))
    with pytest.raises(ImaError) as err:
        parse_fsm(bad, "f.yaml")
    line = bad.splitlines()[err.value.line - 1]
    assert "eval" in line or "form" in line


def test_a_behaviour_named_os_system_is_rejected_never_imported(tmp_path, data):
    text = _text(data).replace("name: move_forward", "name: os.system", 1)
    path = tmp_path / "evil.yaml"
    path.write_text(text)
    with pytest.raises(ImaError, match=r"unknown behaviour 'os\.system'") as err:
        read_fsm(path)
    assert str(path) in str(err.value)


def test_python_tags_are_not_constructed():
    with pytest.raises(ImaError, match=r"python/object/apply:os\.system' is not allowed"):
        parse_fsm("ima_fsm: !!python/object/apply:os.system ['true']\n")


def test_not_yaml_and_missing_file(tmp_path):
    with pytest.raises(ImaError, match="malformed YAML"):
        parse_fsm("states: [a, b\n", "x.yaml")
    with pytest.raises(ImaError, match="cannot read FSM file"):
        read_fsm(tmp_path / "none.yaml")


def test_write_fsm_then_read(tmp_path):
    chain = learn(make_trials(3, seed=9, frames=False, spurious=None)).chain
    spec = read_fsm(write_fsm(tmp_path / "m" / "fsm.yaml", chain))
    assert spec.world == "synthetic" and spec.route == "route1"


def test_a_route_that_cannot_end_is_refused(data):
    names = [s["name"] for s in data["states"]]
    assert [(t["source"], t["dest"]) for t in data["transitions"]] == list(
        itertools.pairwise(names)
    )
    first = data["transitions"][0]["source"]
    # only a self-loop out of the initial state: the end is never reached
    looped = _mutate(data, ("transitions", 0, "dest"), first)
    with pytest.raises(ImaError, match="cannot be reached from the initial state") as err:
        parse_fsm(_text(looped), "f.yaml")
    assert err.value.key == "end.state" and err.value.line is not None
    # the second leg leads back to the first: a cycle with no way out
    cycle = _mutate(data, ("transitions", 1, "dest"), first)
    with pytest.raises(ImaError, match="cannot be reached"):
        parse_fsm(_text(cycle), "f.yaml")
    # the end moved to the middle state: the last state, reachable, cannot get back to it
    early = _mutate(data, ("end", "state"), names[1])
    early = _mutate(early, ("accepting",), [names[1]])
    with pytest.raises(ImaError, match=f"state '{names[2]}' has no way on") as err:
        parse_fsm(_text(early), "f.yaml")
    assert err.value.key == "states[2].name"
