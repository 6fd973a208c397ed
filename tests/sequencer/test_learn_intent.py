"""Learning follows the operator's intent: episodes cut at ``teleop``, brief stops merged."""

from __future__ import annotations

import dataclasses
import itertools
import warnings

import numpy as np
import pytest
from synthetic import make_trials

from ima.errors import ImaError
from sequencer.learn.align import align
from sequencer.learn.pipeline import LearnConfig, learn
from sequencer.learn.segment import Segmentation, segment
from sequencer.learn.trial import Trial


def with_reflex_hold(t: Trial, after_turn: int = 3, hold: int = 5) -> Trial:
    """The trial with its operator's command as ``teleop`` and a ``cmd`` the drive's reflex
    zeroed for ``hold`` samples (1.7 s at 3 Hz) soon after the turn."""
    cmd = np.array(t.signals["cmd"], copy=True)
    turning = np.nonzero(np.abs(cmd[:, 1]) > 0.2)[0]
    end = int(turning.max()) + after_turn
    cmd[end : end + hold] = 0.0
    return dataclasses.replace(t, signals={**t.signals, "teleop": t.signals["cmd"], "cmd": cmd})


@pytest.fixture(scope="module")
def held():
    return [with_reflex_hold(t) for t in make_trials(5, seed=3, spurious=None)]


def test_the_base_command_holds_a_stop_the_operator_never_made(held):
    base = segment(held[0], signal="cmd", min_duration=0.5)
    intent = segment(held[0], signal="teleop", min_duration=0.5)
    assert "stop" in base.episode_labels
    assert intent.episode_labels == ("straight", "left", "straight")


def test_learning_cuts_at_the_operator_command_and_keeps_every_trial(held):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        cfg = LearnConfig(segment_params={"min_duration": 0.5})
        intent = learn(held, cfg)
        base = learn(held, dataclasses.replace(cfg, motor="cmd", min_stop=0.0))
    assert intent.alignment.labels == ("straight", "left", "straight")
    assert not intent.alignment.excluded
    assert "stop" in base.alignment.labels  # every trial has the hold: it is kept, and learned
    # the behaviours' set points are the operator's: 0.4 m/s on the straights
    assert intent.chain.nodes[0].params["v"] == pytest.approx(0.4, abs=0.02)


def test_a_stop_in_the_base_command_becomes_a_timed_state():
    # when the stop is what was learned (cut at cmd), the stop state ends on its duration
    trials = [with_reflex_hold(t, hold=6) for t in make_trials(5, seed=3, spurious=None)]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = learn(trials, LearnConfig(motor="cmd", min_stop=0.0))
    stops = [n for n in res.chain.nodes if n.behavior == "stop"]
    assert stops
    for link in res.chain.links:
        if link.source == stops[0].name:
            assert link.max_duration == pytest.approx(stops[0].duration.mean)
            assert link.max_distance is None


def _seg(labels: list[str], lengths: list[int]) -> Segmentation:
    edges = np.concatenate([[0], np.cumsum(lengths)])
    eps = tuple((int(a), int(b)) for a, b in itertools.pairwise(edges))
    per = np.concatenate([[lab] * n for lab, n in zip(labels, lengths, strict=True)])
    return Segmentation(per, eps, tuple(labels))


def test_a_brief_stop_only_some_operators_made_is_merged_one_most_made_is_kept():
    plain = _seg(["straight", "left", "straight"], [40, 18, 40])
    paused = _seg(["straight", "left", "stop", "straight"], [40, 18, 3, 37])
    # two of five paused for a second: merged into its neighbours, nobody excluded
    few = align({"a": plain, "b": plain, "c": plain, "d": paused, "e": paused}, 0.05, {
        k: 6 for k in "abcde"
    })  # fmt: skip
    assert few.labels == ("straight", "left", "straight") and not few.excluded
    assert set(few.merged) == {"d", "e"}
    # without the stop rule (spurious fraction tiny) the paused trials cannot be repaired
    strict = align({"a": plain, "b": plain, "c": plain, "d": paused, "e": paused}, 0.05)
    assert set(strict.excluded) == {"d", "e"}
    # three of five paused there: an episode of the route
    most = align({"a": plain, "b": plain, "c": paused, "d": paused, "e": paused}, 0.05, {
        k: 6 for k in "abcde"
    })  # fmt: skip
    assert most.labels == ("straight", "left", "stop", "straight")
    assert set(most.excluded) == {"a", "b"}


def test_learning_from_teleop_without_it_falls_back_to_the_base_command():
    trials = make_trials(3, seed=3, spurious=None)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = learn(trials)
    assert res.alignment.labels == ("straight", "left", "straight")
    with pytest.raises(ImaError, match="teleop"):
        segment(trials[0], signal="teleop")
    with pytest.raises(ImaError, match="motor"):
        learn(trials, LearnConfig(motor="brakes"))
