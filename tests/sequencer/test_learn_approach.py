"""The approach to a boundary spans a stretch of path, not only ten samples (a slow robot)."""

from __future__ import annotations

import numpy as np
import pytest

from sequencer.learn.trial import Trial, odometer
from sequencer.learn.uniqueness import approach_spans, check

OFFSETS = (-0.1, -0.05, 0.0, 0.05, 0.1)  # each trial's own reading of the same place
TURN = 200  # sample of the boundary in every trial


def crawl(step: float) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], dict]:
    """Five trials driving ``step`` m per sample up to a turn at sample 200, with a feature that
    rises linearly with the distance covered (minus the distance to go, offset per trial), each
    trial entering the episode at a reading of its own."""
    rng = np.random.default_rng(3)
    series, odo, episodes = {}, {}, {}
    for i, off in enumerate(OFFSETS):
        d = step * np.arange(300, dtype=float)
        togo = d[TURN] - d
        x = np.where(togo > 0, -togo, 0.0) + off + rng.normal(0.0, 0.003, 300)
        x[0] = -10.0 + 2.0 * i
        series[f"t{i}"], odo[f"t{i}"] = x, d
        episodes[f"t{i}"] = [(0, TURN), (TURN, 210), (210, 300)]
    return series, odo, episodes


def test_the_odometer_is_the_path_length_to_each_sample():
    xy = np.zeros((5, 3))
    xy[:, 0] = [0.0, 0.3, 0.3, 0.0, 0.0]
    xy[:, 1] = [0.0, 0.0, 0.4, 0.4, 0.4]
    cmd = np.zeros((5, 2))
    trial = Trial("t", 0.5, {"cmd": cmd, "odom": xy})
    assert odometer(trial) == pytest.approx([0.0, 0.3, 0.7, 1.0, 1.0])
    cmd[:, 0] = 0.2  # no odometry: the integral of |v|
    assert odometer(Trial("t", 0.5, {"cmd": cmd})) == pytest.approx([0, 0.1, 0.2, 0.3, 0.4])


@pytest.mark.parametrize(("step", "samples"), [(0.05, 10), (0.02, 25), (0.01, 50)])
def test_an_approach_span_is_the_samples_half_a_metre_takes(step, samples):
    _, odo, episodes = crawl(step)
    spans = approach_spans(odo, episodes, 1, 0.5)
    assert set(spans.values()) == {samples}
    # the end: the last sample of the final episode, 0.5 m back
    assert set(approach_spans(odo, episodes, 3, 0.5).values()) == {samples}
    # farther than the episode before it went (here: a turn of 10 samples on the spot, or
    # 50 m): no span in place, the window in time stays
    assert set(approach_spans(odo, episodes, 1, 50.0).values()) == {0}
    odo = {t: np.where(np.arange(300) > TURN, d[TURN], d) for t, d in odo.items()}
    assert set(approach_spans(odo, episodes, 2, 0.5).values()) == {0}


def test_a_slow_approach_is_fitted_over_half_a_metre_not_ten_samples():
    series, odo, episodes = crawl(0.02)  # 0.2 m in ten samples
    short = check("f", 1, series, episodes, approach=True)
    # over ten samples the rise (0.2 m of path) is about the trials' own scatter: the level
    # fitted there is crossed more than ten samples short of the turn, a "false" fire
    assert not short.unique and short.false_fires
    spans = approach_spans(odo, episodes, 1, 0.5)
    long = check("f", 1, series, episodes, approach=True, spans=spans)
    assert long.unique and long.robust_separation > 3.0
    assert long.spec.direction == "rising"
    # fitted on [1.0, 0.5) m to go against the place of the turn: the level sits in between
    assert -0.5 < long.spec.level < 0.0
    # and fires where the robot is within half a metre of the turn, never before
    assert all(d is not None and -25 <= d <= 0 for d in long.delays)
    # a span shorter than the window changes nothing
    same = check("f", 1, series, episodes, approach=True, spans=dict.fromkeys(series, 4))
    assert same.spec == short.spec
