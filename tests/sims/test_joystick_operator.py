"""The joystick operator: eased turns, a drifting uncentred stick, no step in the command."""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest

from ima.errors import ImaError
from sims.operator_styles import JOYSTICK, OPERATOR_STYLES, get_style
from sims.operators import ScriptedOperator
from sims.stick import Stick
from tests.sims.test_operators import DT, Run, distance_to_polyline, drive, l_route

SEEDS = range(5)


@pytest.fixture(scope="module")
def runs() -> dict[tuple[int, int], Run]:
    out = {}
    for sign in (1, -1):
        wp, target = l_route(sign)
        for seed in SEEDS:
            out[sign, seed] = drive(wp, target, "joystick", seed, slip=0.01)
    return out


def test_the_joystick_is_a_style_of_its_own():
    assert get_style("joystick") is JOYSTICK is OPERATOR_STYLES["joystick"]
    assert JOYSTICK.device == "joystick" and not JOYSTICK.keyboard
    assert all(s.keyboard for n, s in OPERATOR_STYLES.items() if n != "joystick")
    assert 10.0 <= JOYSTICK.stick_rate <= 20.0


@pytest.mark.parametrize("sign", [1, -1])
def test_reaches_the_target_and_lets_the_stick_go(runs, sign):
    wp, target = l_route(sign)
    for seed in SEEDS:
        run = runs[sign, seed]
        assert run.op.done
        assert run.op.events[-1].key == "stop"
        assert tuple(run.cmd[-1, 1:]) == (0.0, 0.0)
        assert np.hypot(*(run.path[-1, :2] - target)) < 0.5
        assert distance_to_polyline(run.path[:, :2], wp).max() < 0.6


def test_no_step_anywhere_in_the_command(runs):
    """A key press changes omega by 0.1 rad/s at once (careful); the stick never moves
    as much as half of that, nor v more than 0.035 m/s, in one 0.1 s control period."""
    for run in runs.values():
        d = np.abs(np.diff(run.cmd[:, 1:], axis=0))
        assert d[:, 0].max() < 0.035
        assert d[:, 1].max() < 0.04
        # and the stop too is eased: several periods from the approach speed to rest
        moving = np.flatnonzero(run.cmd[:, 1] > 0.05)
        assert len(run.cmd) - 1 - moving[-1] >= 5


def test_turns_are_eased_in_and_out_over_one_to_two_seconds(runs):
    for (sign, _), run in runs.items():
        w = sign * run.cmd[:, 2]
        peak_at = int(np.argmax(w))
        peak = w[peak_at]
        assert 0.25 < peak < 0.5
        low_before = np.flatnonzero(w[:peak_at] < 0.1 * peak)[-1]
        high = np.flatnonzero(w[: peak_at + 1] >= 0.9 * peak)[0]
        rise = (high - low_before) * DT
        high_after = peak_at + np.flatnonzero(w[peak_at:] < 0.9 * peak)[0]
        low_after = peak_at + np.flatnonzero(w[peak_at:] < 0.1 * peak)[0]
        fall = (low_after - high_after) * DT
        assert 1.0 <= rise <= 2.5, rise
        assert 1.0 <= fall <= 4.0, fall


def test_slows_into_the_turn_and_the_stick_is_never_centred(runs):
    for (sign, _), run in runs.items():
        v, w = run.cmd[:, 1], sign * run.cmd[:, 2]
        turning = w > 0.5 * w.max()
        straight = (v > 0.05) & (np.abs(w) < 0.1 * w.max())
        assert v[turning].mean() < 0.8 * v[straight].mean()
        moving = v > 0.05
        assert np.all(w[moving] != 0.0)  # never exactly centred while driving
        # the push drifts: the straight speed wanders, not held at one key level
        assert len(np.unique(np.round(v[straight], 6))) > 50
    offsets = {round(run.op.stick_offset, 9) for run in runs.values()}
    assert len(offsets) == len(SEEDS)  # each trial's own offset


def test_same_seed_repeats_to_the_bit():
    wp, target = l_route(1)
    a = drive(wp, target, "joystick", 7, lag=0.2, slip=0.01)
    b = drive(wp, target, "joystick", 7, lag=0.2, slip=0.01)
    assert np.array_equal(a.cmd, b.cmd)
    c = drive(wp, target, "joystick", 8, lag=0.2, slip=0.01)
    assert not (len(c.cmd) == len(a.cmd) and np.array_equal(c.cmd, a.cmd))


def test_robust_to_a_lagging_base():
    wp, target = l_route(-1)
    for seed in (0, 1):
        run = drive(wp, target, "joystick", seed, lag=0.2, slip=0.01)
        assert run.op.done
        assert np.hypot(*(run.path[-1, :2] - target)) < 0.5


def test_the_stick_settles_exactly_and_holds_between_readings():
    stick = Stick(np.random.default_rng(0), 15.0, 1.0, 0.0, 0.0, 4.0, 0.5, 1.0)
    out = [stick.read(k * 0.05, (0.3, 0.2)) for k in range(60)]
    assert out[0] != (0.3, 0.2) and out[-1] == pytest.approx((0.3, 0.2), abs=1e-12)
    ramp = [w for _, w in out]
    assert all(b >= a for a, b in itertools.pairwise(ramp))  # no overshoot, monotone
    t = 60 * 0.05
    rest = [stick.read(t + k * 0.05, (0.0, 0.0)) for k in range(60)]
    assert rest[-1] == (0.0, 0.0) and stick.at_rest


def test_a_bad_device_or_stick_is_refused():
    with pytest.raises(ImaError, match="unknown device 'wheel'"):
        replace(JOYSTICK, device="wheel")
    with pytest.raises(ImaError, match="stick_rate must be > 0"):
        replace(JOYSTICK, stick_rate=0.0)
    with pytest.raises(ImaError, match="stick_ease"):
        replace(JOYSTICK, stick_ease=-1.0)
    op = ScriptedOperator(*l_route(1), "joystick", seed=0)
    assert op.habits["device"] == "joystick"
    assert math.isfinite(float(op.habits["stick_offset"]))  # type: ignore[arg-type]
