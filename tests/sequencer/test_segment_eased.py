"""Smooth commands (a joystick's eased turns) cut into the episodes a key-press operator gives.

Known answer: synthetic commands whose changes are eased by a raised cosine over a known time;
the true boundary of an eased change is its half-way point, where a key step between the same
two levels would be. Then the simulator's joystick operator on fgh3 route 1 against its
careful key-press operator.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sequencer.learn.segment import segment
from sequencer.learn.trial import Trial

TAU = 1 / 3
SAMPLE_TOLERANCE = TAU + 0.1  # s: the sample grid, and the noise at the half-way level


def ease(t: np.ndarray, centre: float, duration: float) -> np.ndarray:
    """0 -> 1 by a raised cosine centred on ``centre``; a step when ``duration`` is 0."""
    if duration <= 0:
        return (t >= centre).astype(float)
    x = np.clip((t - (centre - duration / 2)) / duration, 0.0, 1.0)
    return 0.5 - 0.5 * np.cos(math.pi * x)


def turn_trial(
    b1: float,
    b2: float,
    ease_in: float,
    ease_out: float,
    sign: int = 1,
    offset: float = 0.015,
    seed: int = 0,
) -> Trial:
    """Straight, a turn from b1 to b2 (seconds; half-way points of its eases), straight, stop;
    speed slowing into the turn and wandering, the stick's offset while driving, noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, 60.0, TAU)
    turn = ease(t, b1, ease_in) - ease(t, b2, ease_out)
    driving = ease(t, 1.5, 1.5) * (1 - ease(t, 55.0, 1.5))
    v = 0.3 * driving * (1 - 0.4 * turn) * (1 + 0.03 * np.sin(t / 4))
    w = sign * 0.35 * turn + offset * driving + 0.005 * rng.normal(size=len(t))
    return Trial(f"eased_{seed}", TAU, {"cmd": np.stack([v, w], axis=1)})


@pytest.mark.parametrize("duration", [0.0, 0.5, 1.0, 1.5, 2.0])
@pytest.mark.parametrize("sign", [1, -1])
def test_an_eased_turn_cuts_at_its_half_way_points(duration, sign):
    for seed in range(5):
        b1, b2 = 20.0 + 1.3 * seed, 31.0 + 0.7 * seed
        seg = segment(turn_trial(b1, b2, duration, duration, sign, seed=seed))
        turn = "left" if sign > 0 else "right"
        assert seg.episode_labels == ("straight", turn, "straight")
        got = np.array(seg.boundaries) * TAU
        # the first sample past the half-way point: within about one sample period of it
        assert np.all(np.abs(got - [b1, b2]) <= SAMPLE_TOLERANCE), got


def test_the_ease_does_not_move_the_boundaries():
    """Key steps and the same changes eased over 2 s give the same boundaries to a sample."""
    b1, b2 = 21.1, 33.4
    steps = segment(turn_trial(b1, b2, 0.0, 0.0)).boundaries
    for duration in (0.7, 1.3, 2.0):
        eased = segment(turn_trial(b1, b2, duration, duration)).boundaries
        assert np.max(np.abs(np.subtract(eased, steps))) <= 1


def test_without_refinement_the_hysteresis_puts_the_turn_end_late():
    """The reason for the half-level crossing: the off level alone is late on an eased end."""
    b1, b2 = 20.0, 31.0
    plain = np.array(segment(turn_trial(b1, b2, 2.0, 2.0), refine=False).boundaries) * TAU
    refined = np.array(segment(turn_trial(b1, b2, 2.0, 2.0)).boundaries) * TAU
    assert plain[1] - b2 > 0.5
    assert abs(refined[1] - b2) < abs(plain[1] - b2)


@settings(max_examples=40, deadline=None)
@given(
    b1=st.floats(12.0, 25.0),
    length=st.floats(6.0, 20.0),
    ease_in=st.floats(0.0, 2.0),
    ease_out=st.floats(0.0, 2.0),
    sign=st.sampled_from([1, -1]),
    offset=st.floats(-0.03, 0.03),
)
def test_any_eased_turn_is_one_turn_cut_within_a_sample(
    b1, length, ease_in, ease_out, sign, offset
):
    b2 = b1 + length
    seg = segment(turn_trial(b1, b2, ease_in, ease_out, sign, offset))
    assert len(seg.episode_labels) == 3 and seg.episode_labels[0] == "straight"
    got = np.array(seg.boundaries) * TAU
    assert np.all(np.abs(got - [b1, b2]) <= SAMPLE_TOLERANCE), (got, b1, b2)


@pytest.mark.slow
def test_joystick_trials_of_fgh3_route1_give_the_careful_operators_episodes():
    from tests.sequencer.sim_trials import Drive, drive_all

    def where(style: str) -> tuple[list[tuple[str, ...]], np.ndarray]:
        trials = drive_all("fgh3", "route1", [Drive(300 + i, style) for i in range(3)])
        labels, places = [], []
        for t in trials:
            assert t.metadata["reached"]
            seg = segment(t)
            labels.append(seg.episode_labels)
            places.append([t.signals["pose"][b, :2] for b in seg.boundaries])
        return labels, np.array(places)

    joy_labels, joy_at = where("joystick")
    key_labels, key_at = where("careful")
    assert set(joy_labels) == set(key_labels) == {("straight", "left", "straight")}
    # the turn begins and ends at the same places of the corridor, a person's spread apart
    spread = np.linalg.norm(joy_at.mean(axis=0) - key_at.mean(axis=0), axis=1)
    assert np.all(spread < 0.6), spread
