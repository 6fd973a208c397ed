"""The registry: behaviours by name, their kinds, and parameters built from a YAML mapping."""

import pytest

from behaviors.basic import FollowHeadingParams, TurnParams
from behaviors.command import Command
from behaviors.perception import Perception
from behaviors.registry import BEHAVIORS, get_behavior
from ima.config import read_yaml
from ima.errors import ImaError


def test_every_basic_behaviour_is_registered_with_its_kind() -> None:
    kinds = {name: spec.kind for name, spec in BEHAVIORS.items()}
    assert kinds == {
        "move_forward": "behavior",
        "turn": "behavior",
        "stop": "behavior",
        "follow_heading": "skill",
        "potential_field": "skill",
    }


def test_a_registered_step_runs_from_its_params() -> None:
    spec = get_behavior("turn")
    params = spec.make_params({"omega": -0.3})
    assert params == TurnParams(omega=-0.3, v=0.0)
    assert spec.step(Perception(), params, None) == (Command(0.0, -0.3), None)
    skill = get_behavior("follow_heading")
    cmd, _ = skill.step(Perception(yaw=0.0), skill.make_params({"heading": 0.2}), None)
    assert cmd.omega == pytest.approx(0.3)


def test_an_unknown_name_lists_the_known_ones() -> None:
    with pytest.raises(ImaError) as err:
        doc = read_yaml("\n" * 10 + "states:\n  s1: {behavior: move_fwd}\n", "route.fsm.yaml")
        get_behavior("move_fwd", doc, ("states", "s1", "behavior"))
    text = err.value.render()
    assert "route.fsm.yaml:12" in text and "move_forward" in text and "follow_heading" in text


def test_bad_parameters_are_refused_where_they_were_written() -> None:
    spec = get_behavior("follow_heading")
    doc = read_yaml("\n\nparams: {headng: 1.0}\n", "g.yaml")
    with pytest.raises(ImaError) as err:
        spec.make_params(doc.value["params"], doc, ("params",))
    assert err.value.key == "params.headng" and err.value.line == 3
    assert "heading" in err.value.render()
    for bad in (".nan", "north", "null", "true", ".inf"):
        doc = read_yaml(f"\n\n\nparams:\n  heading: {bad}\n", "g.yaml")
        with pytest.raises(ImaError) as err:
            spec.make_params(doc.value["params"], doc, ("params",))
        assert err.value.key == "params.heading" and err.value.line == 5
    with pytest.raises(ImaError):
        spec.make_params([1, 2])
    assert spec.make_params(None) == FollowHeadingParams()
