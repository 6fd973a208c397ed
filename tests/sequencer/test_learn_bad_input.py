"""Bad input: each gives a clear error, or a warning naming what was left out."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from synthetic import make_trial, make_trials

from ima.errors import ImaError, ImaWarning
from sequencer.learn.align import align, edit_distance
from sequencer.learn.pipeline import LearnConfig, learn
from sequencer.learn.segment import absorb_short, segment
from sequencer.learn.trial import Trial


def test_fewer_than_two_trials():
    with pytest.raises(ImaError, match="at least two"):
        learn(make_trials(1, frames=False))


def test_trials_of_different_routes():
    a, b = make_trials(2, frames=False, spurious=None)
    b.metadata["route"] = "route3"
    with pytest.raises(ImaError, match="different routes"):
        learn([a, b])


def test_missing_signal_a_requested_feature_needs():
    trials = make_trials(3, frames=False, spurious=None)
    del trials[1].signals["laser"]
    with pytest.raises(ImaError, match=r"trial2.*laser"):
        learn(trials, LearnConfig(features=("laser.longest_segment", "compass")))


def test_signal_missing_in_one_trial_is_left_out_with_a_warning():
    trials = make_trials(3, frames=False, spurious=None)
    del trials[2].signals["sonar"]
    with pytest.warns(ImaWarning, match=r"'sonar' missing in trial\(s\) trial3: sonar\.0, "):
        res = learn(trials)
    assert "sonar.0" not in res.names and "laser.longest_segment" in res.names


def test_nan_in_a_signal_is_left_out_with_a_warning():
    trials = make_trials(3, frames=False, spurious=None)
    trials[0].signals["compass"][10] = np.nan
    with pytest.warns(ImaWarning, match=r"'compass' left out: NaN .* trial1"):
        res = learn(trials)
    assert "compass" not in res.names


def test_nan_in_the_drive_commands_is_an_error():
    trials = make_trials(2, frames=False, spurious=None)
    trials[0].signals["cmd"][5, 1] = np.nan
    with pytest.raises(ImaError, match=r"trial1.*drive commands"):
        learn(trials)


def test_a_trial_missing_an_episode_is_excluded_by_name():
    rng = np.random.default_rng(1)
    trials = [make_trial(rng, f"t{i}", frames=False) for i in range(3)]
    cmd = trials[2].signals["cmd"]
    cmd[:, 1] = 0.0  # this operator never turned
    with pytest.warns(ImaWarning, match="trial 't2' excluded: its episodes \\[straight\\]"):
        res = learn(trials)
    assert res.alignment.included == ["t0", "t1"]


def test_fewer_than_two_alignable_trials_is_an_error():
    rng = np.random.default_rng(2)
    trials = [make_trial(rng, f"t{i}", frames=False) for i in range(3)]
    trials[1].signals["cmd"][:, 1] = 0.0  # never turned
    trials[2].signals["cmd"][:, 1] *= -1.0  # turned right
    segs = {t.name: segment(t) for t in trials}
    with pytest.raises(ImaError, match="only 1 trial"):
        align(segs)


def test_an_unknown_segmentation_method():
    with pytest.raises(ImaError, match="unknown segmentation method 'magic'"):
        segment(make_trials(1, frames=False)[0], "magic")


def test_segment_min_duration_absorbs_short_runs():
    labels = np.array(["straight"] * 10 + ["left"] * 2 + ["straight"] * 10, dtype=object)
    assert set(absorb_short(labels, 3)) == {"straight"}
    tau = 1 / 3
    cmd = np.zeros((60, 2))
    cmd[:, 0] = 0.4
    cmd[20:40, 1] = -0.4
    seg = segment(Trial("r", tau, {"cmd": cmd}), smooth=1)
    assert seg.episode_labels == ("straight", "right", "straight")
    assert seg.boundaries == (20, 40)


def test_edit_distance():
    assert edit_distance("abc", "abc") == 0
    assert edit_distance(("s", "l", "s", "l", "s"), ("s", "l", "s")) == 2


def test_warnings_do_not_stop_the_pipeline():
    trials = make_trials(3, frames=False, spurious=None)
    del trials[0].signals["dmu"]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = learn(trials)
    assert any("dmu.yaw" in str(w.message) for w in caught)
    assert res.chain.links
