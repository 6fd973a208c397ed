"""The guard detector: smoothing, hysteresis, confirmation, change since entry, circular."""

from __future__ import annotations

import numpy as np
import pytest

from sequencer.features.detectors import Detector, DetectorSpec, first_fire, fit_detector


def _spec(**kw):
    base = dict(
        feature="laser.longest_segment",
        form="level",
        level=40.0,
        direction="rising",
        before=20.0,
        after=60.0,
        tolerance=4.0,
        smoothing=1,
        confirm=2,
    )
    base.update(kw)
    return DetectorSpec(**base)


def test_level_needs_confirmation():
    assert first_fire(_spec(), [20, 20, 45, 20, 45, 45, 45]) == 5
    assert first_fire(_spec(confirm=1), [20, 45]) == 1
    assert first_fire(_spec(), [20, 30, 39]) is None


def test_hysteresis_keeps_a_noisy_crossing_counting():
    # 39 is below the level but inside the band (min(4, 40/4) = 4): the count goes on
    assert first_fire(_spec(confirm=3), [20, 41, 39, 41]) == 3
    assert first_fire(_spec(confirm=3), [20, 41, 35, 41]) is None


def test_smoothing_delays_and_filters_a_spike():
    assert first_fire(_spec(smoothing=3, confirm=1), [20, 20, 80, 20, 20]) == 2
    assert first_fire(_spec(smoothing=3, confirm=1), [20, 20, 50, 20, 20]) is None


def test_falling_direction():
    spec = _spec(direction="falling", before=60.0, after=20.0)
    assert first_fire(spec, [60, 60, 30, 30]) == 3


def test_change_since_entry_on_a_circle():
    spec = _spec(
        feature="compass",
        form="change",
        level=-45.0,
        direction="falling",
        before=0.0,
        after=-90.0,
        tolerance=3.0,
        period=360.0,
    )
    det = Detector(spec)
    det.reset(20.0)
    fired = [det.update(x) for x in (20, 5, 350, 330, 300)]
    assert fired == [False, False, False, False, True]  # across at 330, confirmed at 300
    det.reset(20.0)
    assert not det.update(20.0)  # reset clears the fired state


def test_level_on_a_circle_crosses_north():
    spec = _spec(feature="compass", level=5.0, before=350.0, after=20.0, period=360.0)
    assert first_fire(spec, [340, 350, 358, 10, 15]) == 4


def test_fit_prefers_level_and_places_it_between_the_trials():
    pre = [np.array([20.0, 21, 19]), np.array([24.0, 23, 22])]
    post = [np.array([60.0, 61]), np.array([56.0, 57])]
    spec, sep = fit_detector("laser.longest_segment", pre, post, [20.0, 22.0])
    assert spec.form == "level" and spec.direction == "rising"
    assert spec.level == pytest.approx((23 + 56.5) / 2)
    assert sep > 5


def test_fit_chooses_change_for_a_relative_signal():
    # the heading turns by 90 from wherever each trial started
    entries = [0.0, 30.0, -40.0]
    pre = [np.array([e + 1.0, e - 1.0]) for e in entries]
    post = [np.array([e + 89.0, e + 91.0]) for e in entries]
    spec, _ = fit_detector("dmu.yaw", pre, post, entries)
    assert spec.form == "change" and spec.level == pytest.approx(45.0, abs=2)
