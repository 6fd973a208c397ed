"""Learning on simulated route trials (issue 6's recorded-trial assertions, issue 7's starts).

Five careful scripted trials of a route are driven on the simulator once per session; held-out
trials (other seeds, every operator style, starts up to 60% along the first leg, 10-15 degrees
of heading error) test that the learned guards fire where the demonstrations turned.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from sim_trials import drive_all, held_out_drives, teach_drives

from sequencer.features.candidates import is_relative
from sequencer.learn.pipeline import LearnConfig, learn
from sequencer.learn.select import SelectionConfig

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
from learn_routes import demo_places, evaluate

pytestmark = pytest.mark.slow  # the module's fixture alone takes seconds

ENVIRONMENT = ("laser", "sonar", "hue", "saturation", "brightness", "edges", "compass")


def _learn(world: str, route: str, lightings=(None,), criterion: str = "thesis"):
    teach = drive_all(world, route, teach_drives(5, lightings=lightings))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return learn(teach, LearnConfig(selection=SelectionConfig(criterion=criterion)))


@pytest.fixture(scope="session")
def route1():
    """The thesis's criterion: the features the thesis names as salient on route 1."""
    return _learn("fgh3", "route1")


@pytest.fixture(scope="session")
def route1_ranked():
    """The default criterion: what the learned FSM runs on."""
    return _learn("fgh3", "route1", criterion="ranked")


@pytest.fixture(scope="session")
def route1_held():
    return drive_all("fgh3", "route1", held_out_drives(6))


def test_route1_three_episodes(route1):
    assert route1.alignment.labels == ("straight", "left", "straight")
    assert not route1.alignment.excluded


def test_route1_dmu_heading_salient_at_both_boundaries(route1):
    for k in (1, 2):
        assert "dmu.yaw" in route1.selection.salient[k]


def test_route1_longest_laser_segment_salient_where_the_lobby_opens(route1):
    assert "laser.longest_segment" in route1.selection.salient[1]


def test_route1_longest_laser_segment_salient_as_the_turn_faces_the_lounge(route1):
    assert "laser.longest_segment" in route1.selection.salient[2]


def test_route1_boundary1_has_an_environment_trigger(route1):
    feats = [u.feature for u in route1.selection.triggers(1)]
    assert any(f.startswith(ENVIRONMENT) for f in feats), feats
    assert not any(is_relative(f) for f in feats)


def test_relative_guards_are_changes_and_not_in_signatures(route1):
    for link in route1.chain.links:
        for g in link.guards:
            if is_relative(g.feature):
                assert g.form == "change", g
    for node in route1.chain.nodes:
        assert not any(is_relative(f) for f in node.signature)


@pytest.mark.parametrize("criterion", ["thesis", "ranked"])
def test_route1_guards_fire_near_the_demonstrated_turns_on_held_out_trials(
    criterion, route1, route1_ranked, route1_held
):
    learned = route1 if criterion == "thesis" else route1_ranked
    ev = evaluate(learned, route1_held)
    for k, e in ev.items():
        assert e["replays"] == len(route1_held)
        assert e["hits"] == e["replays"], (k, e)
    places = demo_places(learned)
    assert np.hypot(*(places[1] - (0.6, 25.0))) < 0.5  # the turn onset near corner 300


def test_route1_ranked_selection_is_small_and_turns_on_the_environment(route1_ranked):
    sel = route1_ranked.selection
    assert all(0 < len(sel.salient[k]) <= 8 for k in (1, 2))
    feats = [u.feature for u in sel.triggers(1)]
    assert feats and all(f.startswith(ENVIRONMENT) for f in feats), feats
    assert route1_ranked.chain.end_guards  # the stop is announced, not only measured


def test_route3_under_changing_light_selects_no_hue_band():
    res = _learn("fgh3", "route3", ("day", "sunny", "evening"))
    hue = [n for names in res.selection.salient.values() for n in names if n.startswith("hue.")]
    assert hue == []
    assert res.alignment.labels == ("straight", "right", "straight")
