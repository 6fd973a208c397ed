"""CI, VI and the lagged correlation against values worked by hand, and their properties."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from sequencer.learn.exemplar import circular_mean, exemplar
from sequencer.learn.normalise import Normalised, mean_lengths, normalise, resample
from sequencer.learn.scoring import lagged_correlation, score


def _norm(data, periods=None, lengths=None, motor=None):
    data = np.asarray(data, dtype=float)
    if data.ndim == 2:
        data = data[..., None]
    m, length, f = data.shape
    lengths = lengths or (length // 2, length - length // 2)
    if motor is None:
        motor = np.zeros((m, length, 2))
        motor[:, lengths[0] :, 1] = 1.0
    per = np.full(f, np.nan) if periods is None else np.asarray(periods, dtype=float)
    return Normalised(
        [f"t{i}" for i in range(m)],
        [f"f{j}" for j in range(f)],
        per,
        data,
        motor,
        tuple(lengths),
        ("straight", "left"),
    )


def test_ci_and_vi_by_hand():
    # mean [2, 2, 2, 4]; deviations [-1,0,1,0], [1,0,1,0], [0,0,-2,0]; norm max|mean| = 4
    nz = _norm([[1, 2, 3, 4], [3, 2, 3, 4], [2, 2, 0, 4]])
    sc = score(exemplar(nz), width=4)
    b = sc.boundaries[0]
    assert b.window == (0, 4)
    assert b.ci[0] == pytest.approx((2 / 3 + 4 / 3) / 4)
    assert b.vi[0] == pytest.approx((np.sqrt(2 / 3) + np.sqrt(2)) / 4)
    assert b.ci_per_width[0] == pytest.approx(0.5 / 4)
    assert sc.norm[0] == 4


def test_range_norm_and_constant_features():
    nz = _norm(
        np.stack([np.tile([[1, 2, 3, 4]], (2, 1)), np.zeros((2, 4)), np.full((2, 4), 5.0)], axis=-1)
    )
    sc = score(exemplar(nz), width=4, norm="range")
    assert sc.norm[0] == 3 and not sc.scored[1] and not sc.scored[2]
    assert sc.boundaries[0].ci[0] == 0.0 and np.isnan(sc.boundaries[0].ci[2])


def test_circular_deviation_is_wrapped():
    nz = _norm([[359.0, 359, 359, 359], [1.0, 1, 1, 1]], periods=[360.0])
    ex = exemplar(nz)
    assert np.allclose(np.minimum(ex.mean[:, 0], 360 - ex.mean[:, 0]), 0, atol=1e-9)
    b = score(ex, width=4).boundaries[0]
    assert b.ci[0] == pytest.approx(4 * 1 / 180)  # deviation 1 degree of a 180 norm, 4 samples


def test_lagged_correlation_finds_a_precursor_two_samples_early():
    s = np.zeros((20, 1))
    s[8:] = 1.0
    m = np.zeros(20)
    m[10:] = 1.0
    nz = _norm(
        np.tile(s[None, :, 0], (2, 1)),
        lengths=(10, 10),
        motor=np.tile(np.stack([np.zeros(20), m], 1)[None], (2, 1, 1)),
    )
    b = score(exemplar(nz), width=10).boundaries[0]
    assert b.motor == "omega"
    assert b.rho[0] == pytest.approx(1.0) and b.lag[0] == -2
    assert np.all(b.lag_trials[:, 0] == -2)
    rho = lagged_correlation(s, m, 5, 15, 5)
    assert rho.shape == (11, 1) and rho[5 - 2, 0] == pytest.approx(1.0)


def test_mean_lengths_eq_6_6():
    eps = {"a": [(0, 10), (10, 15)], "b": [(0, 13), (13, 20)]}
    assert mean_lengths(eps) == (12, 6)  # 11.5 rounds up, 6
    x = np.arange(10.0)
    assert np.allclose(resample(x, 19), np.arange(19) / 2)
    assert len(resample(x, 7, "poly")) == 7


def test_circular_resampling_never_passes_through_the_far_side():
    x = np.array([350.0, 355, 0, 5, 10])
    y = resample(x[:, None], 9, periods=np.array([360.0]))[:, 0]
    assert np.all((y > 340) | (y < 20))
    assert y[4] == pytest.approx(0.0)


@settings(max_examples=40, deadline=None)
@given(arrays(np.float64, (12, 3), elements=st.floats(-100, 100)), st.integers(2, 6))
def test_ci_is_zero_for_identical_trials(x, m):
    nz = _norm(np.tile(x[None], (m, 1, 1)), periods=[np.nan, np.nan, 360.0])
    sc = score(exemplar(nz), width=6)
    b = sc.boundaries[0]
    ok = sc.scored
    assert np.allclose(b.ci[ok], 0.0, atol=1e-9) and np.allclose(b.vi[ok], 0.0, atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(arrays(np.float64, (4, 12, 2), elements=st.floats(-50, 50)), st.permutations(range(4)))
def test_scores_are_invariant_to_trial_order(x, order):
    per = [np.nan, 360.0]
    a = score(exemplar(_norm(x, periods=per)), width=6).boundaries[0]
    b = score(exemplar(_norm(x[list(order)], periods=per)), width=6).boundaries[0]
    np.testing.assert_allclose(a.ci, b.ci, atol=1e-9)
    np.testing.assert_allclose(a.vi, b.vi, atol=1e-9)
    np.testing.assert_allclose(a.rho, b.rho, atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(arrays(np.float64, (15, 2), elements=st.floats(0, 359.9)))
def test_the_exemplar_of_one_trial_is_the_trial(x):
    nz = normalise(
        {"t": x},
        {"t": np.zeros((15, 2))},
        {"t": [(0, 7), (7, 15)]},
        ["a", "c"],
        np.array([np.nan, 360.0]),
    )
    ex = exemplar(nz)
    np.testing.assert_allclose(ex.mean[:, 0], x[:, 0], atol=1e-9)
    d = (ex.mean[:, 1] - x[:, 1] + 180) % 360 - 180
    np.testing.assert_allclose(d, 0, atol=1e-6)


def test_circular_mean():
    assert circular_mean(np.array([359.0, 1.0]), 360.0) == pytest.approx(0.0, abs=1e-9)
    assert circular_mean(np.array([350.0, 20.0]), 360.0) == pytest.approx(5.0)
