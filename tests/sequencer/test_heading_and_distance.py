"""The held compass heading of a straight and the distance bounds of a transition."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ima.errors import ImaError
from sequencer.features.detectors import DetectorSpec
from sequencer.features.heading import heading_setpoint, learned_heading
from sequencer.fsm.runtime import FsmRuntime
from sequencer.fsm.spec import BehaviorRef, EndSpec, FsmSpec, StateSpec, TransitionSpec, parse_fsm
from sequencer.learn.chain import Stats, distance_bounds

FRONT = DetectorSpec("laser.front", "level", 4.0, "falling", 8.0, 2.0, 0.2, 1, 1, 1.0)


def _noisy(mean: float, sd: float, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.mod(mean + rng.normal(0.0, sd, n), 360.0)


# --- learned heading -------------------------------------------------------------------------


def test_steady_agreeing_trials_give_their_heading_across_the_wrap():
    trials = [_noisy(359.5, 0.5, 60, s) for s in range(3)] + [_noisy(0.5, 0.5, 60, 9)]
    h = learned_heading(trials)
    assert h is not None
    assert min(h.compass, 360 - h.compass) == pytest.approx(0.25, abs=0.3)  # not 180
    assert h.spread < 1.5


def test_a_bent_compass_is_a_landmark_not_a_heading():
    bend = 90.0 + 20.0 * np.sin(np.linspace(0, 2 * np.pi, 60))  # steel along a corridor
    assert learned_heading([bend, bend + 0.2, bend - 0.2]) is None


def test_trials_that_disagree_give_no_heading():
    assert learned_heading([_noisy(90, 0.3, 40, 1), _noisy(100, 0.3, 40, 2)]) is None


def test_setpoint_turns_towards_the_target_in_the_yaw_frame():
    # compass 100 (10 degrees clockwise of 90): the robot must turn left, yaw up by 10 degrees
    assert heading_setpoint(0.3, 100.0, 90.0) == pytest.approx(0.3 + math.radians(10.0))
    assert heading_setpoint(0.0, 355.0, 5.0) == pytest.approx(math.radians(-10.0))


@given(st.floats(-math.pi, math.pi), st.floats(0, 359.99), st.floats(0, 359.99))
def test_setpoint_is_a_wrapped_yaw_and_the_current_yaw_on_target(yaw, compass, target):
    a = heading_setpoint(yaw, compass, target)
    assert -math.pi <= a < math.pi
    on = heading_setpoint(yaw, target, target)
    assert math.isclose(math.remainder(on - yaw, 2 * math.pi), 0.0, abs_tol=1e-9)


# --- distance bounds -------------------------------------------------------------------------


def test_distance_bounds_known_answer():
    # below: max(3 * 0.2, 0.3 * 13, 0.5) = 3.9; beyond: max(3 * 0.2, 0.4 * 13, 0.5) = 5.2
    assert distance_bounds(Stats(13.0, 0.2, 13.3, 12.7)) == pytest.approx((8.8, 18.5))
    # a short turn: margin 0.5 m, the arm clipped at zero
    assert distance_bounds(Stats(0.4, 0.05, 0.45, 0.35)) == pytest.approx((0.0, 0.95))


SIDE = DetectorSpec("laser.left", "level", 3.0, "rising", 1.0, 5.0, 0.2, 1, 1, 1.0)


def _spec(
    arm: float, most: float | None, heading: dict | None = None, second: bool = False
) -> FsmSpec:
    sig = {"laser.front": 8.0}
    states = tuple(
        StateSpec(
            n,
            BehaviorRef("move_forward", {"v": 0.3}),
            {"mean": 8.0, "max": 10.0},
            {"mean": 4.0, "max": 5.0},
            sig,
            heading,
        )
        for n in ("e1", "e2", "e3")
    )
    guards = (FRONT, SIDE) if second else (FRONT,)
    trans = (
        TransitionSpec("e1", "e2", 1, 0.5, (FRONT,)),
        TransitionSpec("e2", "e3", 2, 0.5 if not second else 1.0, guards, arm, most),
    )
    return FsmSpec("w", "r", 1 / 3, "e1", ("e3",), states, trans, EndSpec("e3", (), 3.0, 0.3))


def _drive(rt: FsmRuntime, fronts: list[float], step: float = 0.1, left: list[float] | None = None):
    out = []
    for i, f in enumerate(fronts):
        seen = {"laser.front": f, "laser.left": 1.0 if left is None else left[i]}
        t = rt.update(seen, distance=step * i, time=i / 3)
        if t is not None:
            out.append((i, t.source, t.kind))
    return out


def test_short_of_the_window_a_weak_guard_waits_for_it():
    rt = FsmRuntime(_spec(arm=2.0, most=None))
    # e1 -> e2 at sample 2; in e2 the range dips to 3.6 m (across the 4 m level, a fifth of the
    # way to the 2 m learned after it) 0.3 m in (sample 5), and again at 4 m (sample 42)
    fronts = [8.0, 8.0, 2.0] + [8.0, 8.0, 3.6] + [8.0] * 36 + [3.6, 3.6]
    fired = _drive(rt, fronts)
    assert fired == [(2, "e1", "guards"), (42, "e2", "guards")]


def test_what_fired_on_the_way_and_passed_does_not_carry_into_the_window():
    rt = FsmRuntime(_spec(arm=2.0, most=None))
    fired = _drive(rt, [8.0, 8.0, 2.0] + [8.0, 8.0, 3.6] + [8.0] * 40)
    assert fired == [(2, "e1", "guards")]  # the dip at 0.3 m is not counted at 2 m


def test_short_of_the_window_guards_met_outright_fire_and_one_alone_does_not():
    # a corridor shorter than taught: the range ahead reaches its learned 2 m 0.3 m into e2 and
    # the side opens to its learned 5 m: both guards, in full, fire it short of the window
    fronts = [8.0, 8.0, 2.0, 8.0, 8.0, 2.0, 2.0]
    both = [1.0, 1.0, 1.0, 1.0, 1.0, 5.0, 5.0]
    fired = _drive(FsmRuntime(_spec(arm=2.0, most=None, second=True)), fronts, left=both)
    assert fired == [(2, "e1", "guards"), (5, "e2", "guards")]
    # the range ahead alone (a box), in full: not short of the window
    assert _drive(FsmRuntime(_spec(arm=2.0, most=None, second=True)), fronts) == [
        (2, "e1", "guards")
    ]
    # without a window a weak dip is the learned vote
    assert _drive(FsmRuntime(_spec(arm=0.0, most=None)), [8.0, 8.0, 2.0, 8.0, 8.0, 3.6]) == [
        (2, "e1", "guards"),
        (5, "e2", "guards"),
    ]


def test_silent_guards_give_way_to_the_distance_at_max_distance():
    rt = FsmRuntime(_spec(arm=1.0, most=3.0))
    fired = _drive(rt, [8.0, 8.0, 2.0] + [8.0] * 60)
    # e2 entered at 0.2 m, max_distance 3.0 m reached at 3.2 m: sample 32
    assert fired[:2] == [(2, "e1", "guards"), (32, "e2", "distance")]


def test_the_state_a_run_starts_in_ends_on_distance_only_well_beyond_its_window():
    rt = FsmRuntime(_spec(arm=5.0, most=6.0, second=True))
    rt.start("e2")  # put down somewhere along e2: its distance since entry is an estimate
    left = [1.0, 1.0, 5.0] + [1.0] * 80
    fired = _drive(rt, [8.0, 8.0, 2.0] + [8.0] * 80, left=left)
    assert fired[0] == (2, "e2", "guards")  # met outright: at once, not after 5 m
    rt = FsmRuntime(_spec(arm=5.0, most=6.0))
    rt.start("e2")
    # max_distance 6 m plus a quarter of e2's 4 m mean for where it was put down: 7 m
    assert _drive(rt, [8.0] * 80) == [(70, "e2", "distance")]


def test_a_started_state_without_guards_leaves_on_its_distance_without_the_slack():
    spec = _spec(arm=0.0, most=4.0)
    spec = replace(spec, transitions=(spec.transitions[0], replace(spec.transitions[1], guards=())))
    rt = FsmRuntime(spec)
    rt.start("e2", progress=0.5)  # half of e2's 4 m behind: 2 m to go, nothing to wait for
    assert _drive(rt, [8.0] * 40) == [(20, "e2", "distance")]


def test_runtime_heading_setpoint_only_where_learned():
    rt = FsmRuntime(_spec(0.0, None, heading={"compass": 90.0, "spread": 1.0}))
    assert rt.heading_setpoint(0.0, 80.0) == pytest.approx(math.radians(-10.0))
    assert rt.heading_setpoint(None, 80.0) is None
    assert FsmRuntime(_spec(0.0, None)).heading_setpoint(0.0, 80.0) is None


# --- the file --------------------------------------------------------------------------------

FILE = """\
ima_fsm: 1
world: w
route: r
tau: 0.333
initial: e1
accepting: [e2]
states:
  - name: e1
    behavior: {name: move_forward, params: {v: 0.3}}
    duration: {mean: 8.0, max: 10.0}
    distance: {mean: 4.0, max: 5.0}
    signature: {}
    heading: {compass: 90.0, spread: 1.5}
  - name: e2
    behavior: {name: move_forward, params: {v: 0.3}}
    duration: {mean: 8.0, max: 10.0}
    distance: {mean: 4.0, max: 5.0}
    signature: {}
transitions:
  - source: e1
    dest: e2
    boundary: 1
    vote: 0.5
    guards: []
    arm_distance: 2.0
    max_distance: MAX
end: {state: e2, guards: [], distance: {mean: 4.0, tolerance: 0.2}}
"""


def test_file_keeps_heading_and_distance_bounds():
    spec = parse_fsm(FILE.replace("MAX", "6.5"))
    assert spec.states[0].heading == {"compass": 90.0, "spread": 1.5}
    assert spec.states[1].heading is None
    t = spec.transitions[0]
    assert (t.arm_distance, t.max_distance) == (2.0, 6.5)


def test_file_rejects_a_max_distance_short_of_the_arm_distance():
    with pytest.raises(ImaError) as err:
        parse_fsm(FILE.replace("MAX", "1.0"), "m.yaml")
    assert err.value.key == "transitions[0].max_distance"
    assert err.value.line == 26


def test_file_rejects_a_heading_off_the_compass():
    with pytest.raises(ImaError) as err:
        parse_fsm(FILE.replace("MAX", "6.5").replace("compass: 90.0", "compass: 400"), "m.yaml")
    assert err.value.key == "states[0].heading.compass"


def test_spec_defaults_keep_old_files_unbounded():
    t = TransitionSpec("a", "b", 1, 0.5, ())
    assert (t.arm_distance, t.max_distance) == (0.0, None)
    assert replace(t, arm_distance=1.0).arm_distance == 1.0
