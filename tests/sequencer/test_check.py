"""``ima check``: a model replayed open loop over recordings, against the operator's changes."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from ima.errors import ImaError
from sequencer.fsm.spec import parse_fsm
from sequencer.fsm.writer import fsm_text
from sequencer.learn.check import check_trial, check_trials, cross_validate, make_runtime
from sequencer.learn.compile import compile_chain
from sequencer.learn.pipeline import learn
from sequencer.learn.trial import Trial
from tests.sequencer.synthetic import make_trials


@pytest.fixture(scope="module")
def taught():
    trials = make_trials(5, seed=3)
    result = learn(trials)
    spec = parse_fsm(fsm_text(compile_chain(result.chain)))
    return trials, spec


def test_a_model_on_its_own_recordings_fires_where_the_operator_turned(taught):
    trials, spec = taught
    summary = check_trials(spec, trials).to_dict()
    assert summary["missed"] == 0 and summary["early"] == 0
    for tc in summary["trials"]:
        assert [b["boundary"] for b in tc["boundaries"]] == [1, 2]
        for b in tc["boundaries"]:
            assert b["kind"] == "guards"
            # the side corridor opens 2-4 samples before the turn: within a metre and a half
            assert abs(b["error_m"]) < 1.5 and abs(b["error_s"]) < 4.0, b
        # open loop the drive stops where the operator stopped: the end fires there or later
        assert tc["end_m"] is None or abs(tc["end_error_m"]) < 1.5
    assert summary["not_ended"] == sum(tc["end_m"] is None for tc in summary["trials"])
    assert summary["median_abs_error_m"] < 1.0
    assert len(summary["boundaries"]) == 2
    assert all(len(b["errors_m"]) == len(trials) for b in summary["boundaries"])


def frozen(trial: Trial) -> Trial:
    """The same drive with every sensor stuck at its first reading: no cue anywhere."""
    sig = {
        k: (v if k in ("cmd", "teleop", "odom", "pose") else np.repeat(v[:1], len(v), axis=0))
        for k, v in trial.signals.items()
    }
    frames = None if trial.frames is None else np.repeat(trial.frames[:1], len(trial.frames), 0)
    return replace(trial, signals=sig, frames=frames)


def test_driving_past_a_boundary_without_its_cue_counts_as_missed(taught):
    trials, spec = taught
    tc = check_trial(spec, frozen(trials[0]))
    first = tc.boundaries[0]
    assert first.missed
    assert first.kind in (None, "distance", "time")
    assert not check_trial(spec, trials[0]).boundaries[0].missed


def test_a_recording_without_odometry_or_of_another_robot_is_refused(taught):
    trials, spec = taught
    t = trials[0]
    no_odom = replace(t, signals={k: v for k, v in t.signals.items() if k != "odom"})
    with pytest.raises(ImaError, match="no odometry"):
        check_trial(spec, no_odom)
    blind = replace(t, signals={k: v for k, v in t.signals.items() if k != "laser"}, frames=None)
    with pytest.raises(ImaError, match="cannot give the feature"):
        check_trial(spec, blind)
    with pytest.raises(ImaError, match="sampled every"):
        check_trial(spec, replace(t, tau=0.1))


def test_the_filter_sequencer_is_named_when_absent_and_others_refused(taught):
    _, spec = taught
    try:
        import sequencer.fsm.filter  # noqa: F401
    except ModuleNotFoundError:
        with pytest.raises(ImaError, match="filter sequencer"):
            make_runtime(spec, "filter")
    with pytest.raises(ImaError, match="unknown sequencer"):
        make_runtime(spec, "vote")


def test_cross_validation_leaves_each_trial_out():
    trials = make_trials(4, seed=5)
    cv = cross_validate(trials)
    keys = {"trials", "boundaries", "median_abs_error_m", "max_abs_error_m", "missed", "early"}
    assert keys | {"end_error_m"} <= set(cv)
    assert [tc["trial"] for tc in cv["trials"]] == [t.name for t in trials]
    assert math.isfinite(cv["median_abs_error_m"]) and cv["median_abs_error_m"] < 1.5
    assert cv["max_abs_error_m"] >= cv["median_abs_error_m"]
    from sequencer.learn.report_html import _cross_validation

    section = _cross_validation(cv)
    assert "<h2>Cross-validation</h2>" in section
    assert f"{cv['median_abs_error_m']:.4g}" in section and section.count("<tr>") == 3
    with pytest.raises(ImaError, match="needs three"):
        cross_validate(trials[:2])


def test_the_whole_trial_at_once_gives_the_live_agents_per_sample_features(taught):
    """What check computes over a trial is what the environment agent computes sample by
    sample (the candidates hold no state)."""
    from sequencer.features.candidates import FeatureParams, compute_features
    from sequencer.learn.pipeline import trial_layout

    t = taught[0][0]
    layout = trial_layout(t)
    whole = compute_features(t.signals, t.frames, None, FeatureParams(), layout)
    for i in (0, 37, len(t.signals["cmd"]) - 1):
        rows = {k: v[i : i + 1] for k, v in t.signals.items()}
        frame = None if t.frames is None else t.frames[i : i + 1]
        one = compute_features(rows, frame, None, FeatureParams(), layout)
        for n in whole.names:
            assert one[n][0] == pytest.approx(whole[n][i], rel=1e-12, abs=1e-12), n


def test_the_command_names_a_missing_model_or_recording(tmp_path):
    from commands.check import model_fsm, recording_paths

    with pytest.raises(ImaError, match="no learned model"):
        model_fsm(tmp_path)
    with pytest.raises(ImaError, match="no such recording"):
        recording_paths([str(tmp_path / "trial_000.mcap")])
    with pytest.raises(ImaError, match="no trial_"):
        recording_paths([str(tmp_path)])
    (tmp_path / "trial_001.mcap").write_bytes(b"")
    assert recording_paths([str(tmp_path)]) == [tmp_path / "trial_001.mcap"]
