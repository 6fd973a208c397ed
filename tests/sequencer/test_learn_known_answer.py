"""The whole pipeline on synthetic trials whose salient features are known by construction."""

from __future__ import annotations

from copy import copy

import numpy as np
import pytest
from synthetic import make_trials

from sequencer.fsm.spec import read_fsm
from sequencer.learn.chain import build_chain
from sequencer.learn.compile import write_fsm
from sequencer.learn.pipeline import LearnConfig, learn
from sequencer.learn.scores_table import to_csv
from sequencer.learn.select import SELF_MOTION, SelectionConfig

NEVER = {f"sonar.{i}" for i in range(17)} | {"dmu.az", "dmu.roll", "dmu.pitch", "hue.3"}
THESIS = LearnConfig(selection=SelectionConfig(criterion="thesis"))


@pytest.fixture(scope="module")
def result():
    """The thesis's criterion, as the reproduction runs it."""
    return learn(make_trials(5, seed=3), THESIS)


@pytest.fixture(scope="module")
def ranked():
    """The default criterion: few features, ranked."""
    return learn(make_trials(5, seed=3))


def test_boundaries_are_where_the_operator_changed_the_motion(result):
    for name, eps in result.alignment.episodes.items():
        truth = result.trials[name].metadata["truth"]
        starts = [a for a, _ in eps[1:]]
        assert np.abs(np.array(starts) - truth["boundaries"]).max() <= 1
        assert abs(eps[0][0] - truth["span"][0]) <= 1  # the standing start is not an episode
        assert abs(eps[-1][1] - truth["span"][1]) <= 1
    assert result.alignment.labels == ("straight", "left", "straight")


def test_the_spurious_wiggle_is_merged_not_excluded(result):
    assert result.alignment.excluded == {}
    assert list(result.alignment.merged) == ["trial2"]
    assert len(result.segmentations["trial2"].episodes) == 5
    assert len(result.alignment.episodes["trial2"]) == 3


def test_normalised_lengths_are_the_rounded_mean_lengths(result):
    counts = np.array([[b - a for a, b in eps] for eps in result.alignment.episodes.values()])
    assert result.normalised.lengths == tuple(int(np.floor(m + 0.5)) for m in counts.mean(0))
    assert result.normalised.data.shape[:2] == (5, sum(result.normalised.lengths))


def test_salient_set(result):
    s1, s2 = (set(result.selection.salient[k]) for k in (1, 2))
    assert {"laser.longest_segment", "hue.0", "brightness", "dmu.yaw", "compass"} <= s1
    assert {"laser.longest_segment", "dmu.yaw", "compass"} <= s2
    assert not (s1 | s2) & NEVER


def test_triggers_are_unique_precursors_and_the_flickering_lamp_is_not_one(result):
    sel = result.selection
    t1 = {u.feature for u in sel.triggers(1)}
    t2 = {u.feature for u in sel.triggers(2)}
    assert {"laser.longest_segment", "hue.0"} <= t1
    assert "laser.longest_segment" in t2
    lamp = sel.uniqueness[(1, "brightness")]
    assert sel.roles[(1, "brightness")] == "precursor"
    assert not lamp.unique and len(lamp.false_fires) == 5
    assert "brightness" not in t1
    laser = sel.uniqueness[(1, "laser.longest_segment")]
    assert laser.spec.direction == "rising" and 30 < laser.spec.level < 50
    assert laser.hit_rate == 1.0
    assert sel.uniqueness[(2, "laser.longest_segment")].spec.direction == "falling"


def test_compass_wraps_through_north_without_averaging_to_south(result):
    compass = result.exemplar.feature("compass")
    off, n = result.normalised.offsets, result.normalised.lengths
    first = compass[: n[0]]
    last = compass[off[2] :]
    assert np.all(np.abs(first - 40) < 5)
    assert np.all(np.abs(last - 310) < 8)
    assert not np.any((compass > 60) & (compass < 290))  # never through 180
    assert result.scores.boundaries[1].ci_per_width[result.names.index("compass")] < 0.05


def test_constant_zero_features_are_not_scored(result):
    assert result.scores.reasons["hue.1"] == "its mean is constantly zero"
    j = result.names.index("hue.1")
    assert np.isnan(result.scores.boundaries[0].ci[j])


def test_chain_and_fsm_file(result, tmp_path):
    chain = result.chain
    assert [n.behavior for n in chain.nodes] == ["move_forward", "turn", "move_forward"]
    assert chain.nodes[0].params["v"] == pytest.approx(0.4, abs=0.02)
    assert chain.nodes[1].params["omega"] > 0.1
    assert chain.nodes[1].distance.mean > 0 and chain.nodes[0].duration.max > 13
    for link in chain.links:
        assert link.guards and sum(g.weight for g in link.guards) == pytest.approx(1, abs=1e-3)
    spec = read_fsm(write_fsm(tmp_path / "fsm.yaml", chain))
    assert [s.name for s in spec.states] == ["e1", "e2", "e3"]
    assert spec.initial == "e1" and spec.accepting == ("e3",)
    assert spec.transitions[0].guards[0].feature == chain.links[0].guards[0].feature
    assert spec.end.distance_mean == pytest.approx(chain.nodes[2].distance.mean, rel=1e-4)


def test_a_boundary_without_guards_fires_at_its_mean_distance(result):
    sel = copy(result.selection)
    sel.uniqueness = {key: u for key, u in sel.uniqueness.items() if key[0] != 1}
    kept = result.alignment.episodes
    trials = {t: result.trials[t] for t in kept}
    chain = build_chain(trials, kept, result.exemplar, sel)
    first, second = chain.links
    assert first.guards == [] and first.arm_distance == 0.0
    assert first.max_distance == pytest.approx(chain.nodes[0].distance.mean)
    assert second.guards and second.max_distance > chain.nodes[1].distance.max  # the window


def test_scores_table_has_every_feature_at_every_boundary(result):
    lines = to_csv(result).splitlines()
    assert len(lines) == 1 + 2 * len(result.names)
    assert lines[0].startswith("boundary,feature,scored")


def test_vi_and_ci_agree_on_this_route():
    res = learn(make_trials(5, seed=3), LearnConfig(selection=_vi()))
    assert {"laser.longest_segment", "dmu.yaw"} <= set(res.selection.salient[1])


def _vi():
    return SelectionConfig(index="vi", criterion="thesis")


def test_ruptures_segmentation_finds_the_same_episodes():
    res = learn(make_trials(4, seed=5, spurious=None), LearnConfig(segment="ruptures"))
    assert res.alignment.labels == ("straight", "left", "straight")
    for name, eps in res.alignment.episodes.items():
        truth = res.trials[name].metadata["truth"]["boundaries"]
        assert np.abs(np.array([a for a, _ in eps[1:]]) - truth).max() <= 2


def test_other_seeds_select_no_false_feature():
    for seed in (11, 12):
        res = learn(make_trials(5, seed=seed), THESIS)
        chosen = set(res.selection.salient[1]) | set(res.selection.salient[2])
        assert not chosen & NEVER
        assert "laser.longest_segment" in {u.feature for u in res.selection.triggers(1)}


def test_the_ranked_selection_is_small_ranked_and_holds_the_triggers(ranked, result):
    sel = ranked.selection
    for k in (1, 2):
        names = sel.salient[k]
        assert 0 < len(names) <= 8
        assert not set(names) & NEVER
        # every trigger is salient, and none is the robot's own motion
        trig = {u.feature for u in sel.triggers(k)}
        assert trig <= set(names) and not trig & SELF_MOTION
        assert len(trig) <= 8
        # the triggers first, then the rest, each best first
        first = [n for n in names if n in trig]
        assert names[: len(first)] == first
        for part in (first, names[len(first) :]):
            ranks = [sel.rank[(k, n)] for n in part]
            assert ranks == sorted(ranks, reverse=True)
    assert "hue.0" in {u.feature for u in sel.triggers(1)}
    assert "laser.longest_segment" in {u.feature for u in sel.triggers(2)}
    assert "brightness" not in {u.feature for u in sel.triggers(1)}  # the flickering lamp
    thesis = sum(len(v) for v in result.selection.salient.values())
    assert sum(len(v) for v in sel.salient.values()) < thesis


def test_the_ranked_guards_move_by_a_quarter_of_their_range(ranked):
    from sequencer.learn.select import change_share, feature_ranges

    raw = {t: m for t, m in ranked.features.items() if t in ranked.alignment.episodes}
    ranges = feature_ranges(raw, ranked.scores.periods)
    for k in (1, 2):
        for u in ranked.selection.triggers(k):
            assert change_share(u, ranges[ranked.names.index(u.feature)]) >= 0.25


def test_the_end_is_learned_from_what_announces_the_stop(ranked):
    end = ranked.chain.end_guards
    assert all(g.feature not in SELF_MOTION for g in end)
    assert len(end) <= 8
    if end:
        assert sum(g.weight for g in end) == pytest.approx(1.0, abs=1e-3)
