"""The Itti-Koch attention operator on synthetic pop-out scenes with a known answer."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from ima.errors import ImaError
from sequencer.features.attention import (
    Focus,
    attend,
    draw_foci,
    foci,
    foci_consistency,
    normalise,
    saliency_map,
    scales_for,
)

GRID = [(x, y) for x in range(12, 160, 24) for y in range(12, 120, 24)]


def red_among_green(target: tuple[int, int]) -> np.ndarray:
    img = np.full((120, 160, 3), 40, np.uint8)
    for p in GRID:
        cv2.circle(img, p, 6, (255, 0, 0) if p == target else (0, 200, 0), -1)
    return img


def vertical_among_horizontal(target: tuple[int, int]) -> np.ndarray:
    img = np.zeros((120, 160, 3), np.uint8)
    for x, y in GRID:
        half = (2, 7) if (x, y) == target else (7, 2)
        cv2.rectangle(img, (x - half[0], y - half[1]), (x + half[0], y + half[1]), (255,) * 3, -1)
    return img


def test_scale_plan_follows_the_paper_at_640x480_and_shifts_for_160x120() -> None:
    paper = scales_for(480, 640)
    assert paper.levels == 9
    assert paper.pairs == ((2, 5), (2, 6), (3, 6), (3, 7), (4, 7), (4, 8))
    assert paper.combine == 4
    small = scales_for(120, 160)
    assert small.pairs == ((0, 3), (0, 4), (1, 4), (1, 5), (2, 5), (2, 6))
    assert small.combine == 2


@pytest.mark.parametrize("scene", [red_among_green, vertical_among_horizontal])
@pytest.mark.parametrize("target", [GRID[0], GRID[17], GRID[-1], (84, 60)])
def test_first_focus_lands_on_the_pop_out_target(scene, target) -> None:
    assert target in GRID
    first = attend(scene(target), n=1)[0]
    assert np.hypot(first.x - target[0], first.y - target[1]) <= 3.0


def test_pop_out_target_clearly_beats_the_distractors() -> None:
    target = GRID[9]
    found = attend(red_among_green(target), n=3)
    assert found[0].value > 1.5 * found[1].value


def test_uniform_frame_has_no_saliency_and_no_foci() -> None:
    s = saliency_map(np.full((120, 160, 3), 128, np.uint8))
    assert s.shape == (120, 160)
    assert np.all(s == 0.0)
    assert foci(s, 5) == []


@settings(max_examples=15, deadline=None)
@given(arrays(np.uint8, st.tuples(st.integers(17, 90), st.integers(17, 90), st.just(3))))
def test_map_is_finite_non_negative_and_frame_sized(frame: np.ndarray) -> None:
    s = saliency_map(frame)
    assert s.shape == frame.shape[:2]
    assert s.dtype == np.float64
    assert np.all(np.isfinite(s))
    assert np.all(s >= 0.0)


def test_inhibition_of_return_keeps_successive_foci_apart() -> None:
    rng = np.random.default_rng(3)
    s = cv2.GaussianBlur(rng.random((120, 160)), (0, 0), 3)
    radius = 15.0
    found = foci(s, n=8, ior_radius=radius)
    assert len(found) == 8
    for a, b in [(a, b) for i, a in enumerate(found) for b in found[i + 1 :]]:
        assert np.hypot(a.x - b.x, a.y - b.y) > radius
    values = [f.value for f in found]
    assert values == sorted(values, reverse=True)


def test_foci_of_two_known_peaks_come_in_order_then_stop() -> None:
    s = np.zeros((50, 60))
    s[10, 20] = 2.0
    s[40, 50] = 1.0
    assert foci(s, n=5, ior_radius=5) == [Focus(20, 10, 2.0), Focus(50, 40, 1.0)]


def test_normalise_promotes_one_peak_and_suppresses_two_equal_ones() -> None:
    one = np.zeros((20, 20), np.float32)
    one[5, 5] = 4.0
    one[15, 15] = 1.0
    # scaled to [0, 1]: other local maxima mean 0.25 -> factor (1 - 0.25)^2
    assert normalise(one)[5, 5] == pytest.approx(0.5625)
    two = np.zeros((20, 20), np.float32)
    two[5, 5] = two[15, 15] = 3.0
    assert np.all(normalise(two) == 0.0)
    assert np.all(normalise(np.ones((8, 8))) == 0.0)


def test_consistency_is_one_for_identical_foci_and_zero_for_random_ones() -> None:
    same = [(10, 20), (80, 40), (150, 100)]
    assert foci_consistency([same] * 5, radius=3) == 1.0
    rng = np.random.default_rng(7)
    random_trials = [
        [(x, y) for x, y in zip(rng.uniform(0, 160, 8), rng.uniform(0, 120, 8), strict=True)]
        for _ in range(5)
    ]
    assert foci_consistency(random_trials, radius=5) == 0.0


def test_consistency_counts_the_first_trial_foci_present_in_every_other_trial() -> None:
    first = [(0, 0, 0.9), (50, 50, 0.5), (100, 0, 0.2), (0, 100, 0.1)]
    second = [(1, 1), (52, 50), (100, 9)]
    third = [(0, 2), (49, 49), (0, 100)]
    # (0,0) in both; (50,50) in both; (100,0) missing in third; (0,100) missing in second
    assert foci_consistency([first, second, third], radius=3) == 0.5
    assert foci_consistency([first, []], radius=3) == 0.0
    assert foci_consistency([[], second], radius=3) == 0.0


def test_identical_frames_give_consistent_foci_and_a_shifted_scene_moves_them() -> None:
    frame = red_among_green(GRID[5])
    assert foci_consistency([attend(frame, 5)] * 3, radius=2) == 1.0
    shifted = np.roll(frame, 40, axis=1)
    assert foci_consistency([attend(frame, 1), attend(shifted, 1)], radius=5) == 0.0


@pytest.mark.parametrize(
    "bad",
    [
        np.zeros((120, 160), np.uint8),
        np.zeros((120, 160, 4), np.uint8),
        np.zeros((2, 120, 160, 3), np.uint8),
        np.zeros((120, 160, 3), np.float32),
        np.zeros((16, 160, 3), np.uint8),
        [[[0, 0, 0]]],
    ],
)
def test_bad_frames_raise_ima_error(bad) -> None:
    with pytest.raises(ImaError):
        saliency_map(bad)


def test_bad_foci_arguments_raise_ima_error() -> None:
    with pytest.raises(ImaError):
        foci(np.zeros((3, 4, 5)))
    with pytest.raises(ImaError):
        foci(np.full((4, 4), np.nan))
    with pytest.raises(ImaError):
        foci(np.ones((4, 4)), ior_radius=0)
    with pytest.raises(ImaError):
        foci_consistency([[(1, 2)]], radius=3)
    with pytest.raises(ImaError):
        foci_consistency([[(1, 2)], [(1, 2)]], radius=0)


def test_draw_foci_marks_a_copy() -> None:
    frame = red_among_green(GRID[5])
    marked = draw_foci(frame, attend(frame, 2))
    assert marked.shape == frame.shape
    assert np.any(marked != frame)
    assert np.array_equal(frame, red_among_green(GRID[5]))
