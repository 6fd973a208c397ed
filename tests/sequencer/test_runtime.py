"""FsmRuntime on hand-built FSMs and synthetic feature streams with known answers."""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ima.errors import ImaError
from sequencer.features.detectors import DetectorSpec
from sequencer.fsm.runtime import FsmRuntime
from sequencer.fsm.spec import (
    BehaviorRef,
    EndSpec,
    FsmSpec,
    ProfileSpec,
    StateSpec,
    TransitionSpec,
    distance_chain,
)

FRONT = DetectorSpec("laser.front", "level", 4.0, "falling", 8.0, 2.0, 0.2, 3, 2, 1.0)


def state(name: str, behavior: str = "move_forward", params: dict | None = None, **sig: float):
    return StateSpec(
        name,
        BehaviorRef(behavior, params if params is not None else {"v": 0.3}),
        {"mean": 8.0, "max": 10.0},
        {"mean": 4.0, "max": 5.0},
        {k.replace("_", "."): v for k, v in sig.items()},
    )


def fsm(
    guards: tuple[DetectorSpec, ...] = (FRONT,),
    vote: float = 0.5,
    end_guards: tuple[DetectorSpec, ...] = (),
    states: tuple[StateSpec, ...] | None = None,
) -> FsmSpec:
    states = states or (
        state("e1", laser_front=8.0, compass=90.0),
        state("e2", "turn", {"v": 0.1, "omega": 0.5}, laser_front=3.0, compass=0.0),
    )
    return FsmSpec(
        world="test",
        route="r",
        tau=1 / 3,
        initial=states[0].name,
        accepting=(states[-1].name,),
        states=states,
        transitions=tuple(
            TransitionSpec(a.name, b.name, i + 1, vote, guards)
            for i, (a, b) in enumerate(itertools.pairwise(states))
        ),
        end=EndSpec(states[-1].name, end_guards, 3.0, 0.3),
    )


def run(rt: FsmRuntime, stream: list[dict[str, float]], speed: float = 0.3, tau: float = 1 / 3):
    """Feed samples; returns (index, transition) of each transition."""
    fired = []
    for i, f in enumerate(stream):
        t = rt.update(f, distance=speed * tau * i, time=tau * i)
        if t is not None:
            fired.append((i, t))
    return fired


def test_guard_fires_once_at_the_known_sample():
    rt = FsmRuntime(fsm())
    stream = [{"laser.front": 8.0}] * 5 + [{"laser.front": 2.0}] * 10
    fired = run(rt, stream)
    # sample 0 is the entry; smoothing 3 reaches the level at sample 6, confirmed at 7
    assert [(i, t.source, t.dest, t.kind) for i, t in fired] == [(7, "e1", "e2", "guards")]
    ev = fired[0][1].evidence
    assert ev["guards"]["laser.front"]["fired"] is True
    assert ev["guards"]["laser.front"]["value"] == pytest.approx(2.0)
    assert ev["score"] == 1.0
    assert rt.state == "e2"
    assert rt.behavior == ("turn", {"v": 0.1, "omega": 0.5})


def test_one_noisy_sample_does_not_fire():
    spec = fsm(guards=(replace(FRONT, smoothing=1, confirm=2),))
    rt = FsmRuntime(spec)
    stream = [{"laser.front": 8.0}] * 5 + [{"laser.front": 0.5}] + [{"laser.front": 8.0}] * 5
    assert run(rt, stream) == []
    assert rt.state == "e1"


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(5.0, 8.0), min_size=4, max_size=40),
    st.sets(st.integers(1, 39), max_size=6),
    st.floats(0.0, 3.9),
)
def test_isolated_spikes_never_fire(base, spikes, low):
    rt = FsmRuntime(fsm(guards=(replace(FRONT, smoothing=1, confirm=2),)))
    stream = [{"laser.front": x} for x in base]
    for k in spikes:
        if k < len(stream) and k - 1 not in spikes and k + 1 not in spikes:
            stream[k] = {"laser.front": low}
    assert run(rt, stream) == []


def _three_guards() -> tuple[DetectorSpec, ...]:
    return (
        replace(FRONT, weight=1 / 3),
        DetectorSpec("hue.9", "level", 1000.0, "rising", 500.0, 1500.0, 50.0, 3, 2, 1 / 3),
        DetectorSpec("sonar.6", "level", 2.0, "falling", 4.0, 1.0, 0.2, 3, 2, 1 / 3),
    )


def test_vote_survives_one_failing_feature():
    rt = FsmRuntime(fsm(guards=_three_guards()))
    before = {"laser.front": 8.0, "hue.9": 500.0, "sonar.6": 4.0}
    after = {"laser.front": 2.0, "hue.9": 1500.0}  # the sonar is occluded: no reading at all
    fired = run(rt, [before] * 5 + [after] * 5)
    assert [(i, t.dest) for i, t in fired] == [(7, "e2")]
    ev = fired[0][1].evidence
    assert ev["score"] == pytest.approx(2 / 3)
    assert ev["guards"]["sonar.6"]["fired"] is False


def test_one_guard_alone_does_not_carry_the_vote():
    rt = FsmRuntime(fsm(guards=_three_guards()))
    before = {"laser.front": 8.0, "hue.9": 500.0, "sonar.6": 4.0}
    after = {"laser.front": 2.0, "hue.9": 500.0, "sonar.6": 4.0}
    assert run(rt, [before] * 5 + [after] * 10) == []
    assert rt.state == "e1"


def test_a_heavy_guard_alone_fires_nothing_where_two_must_agree():
    """One sonar a passer-by fools must not end the route, however heavy its weight."""
    heavy = (replace(FRONT, weight=0.8), replace(_three_guards()[2], weight=0.2))
    before, alone = {"laser.front": 8.0, "sonar.6": 4.0}, {"laser.front": 2.0, "sonar.6": 4.0}

    def agreeing(n: int) -> FsmRuntime:
        spec = fsm(guards=heavy)
        return FsmRuntime(replace(spec, transitions=(replace(spec.transitions[0], agree=n),)))

    assert [(i, t.dest) for i, t in run(agreeing(1), [before] * 5 + [alone] * 10)] == [(7, "e2")]
    assert run(agreeing(2), [before] * 5 + [alone] * 10) == []
    both = {"laser.front": 2.0, "sonar.6": 1.0}
    fired = run(agreeing(2), [before] * 5 + [both] * 5)
    assert [(i, t.dest) for i, t in fired] == [(7, "e2")]
    assert fired[0][1].evidence["agree"] == 2


def test_past_the_demonstrations_two_light_guards_that_still_see_it_end_the_route():
    """A heavy end guard that a changed place never shows must not hold the robot to the
    window's end, when two others fired and still see the end; a passer-by's blip is no
    witness."""
    heavy = replace(FRONT, weight=0.8)
    light = [DetectorSpec(f"sonar.{k}", "level", 2.0, "falling", 4.0, 1.0, 0.2, 3, 2, 0.1)
             for k in (6, 7)]  # fmt: skip
    spec = fsm(states=(state("e1", laser_front=8.0),), end_guards=(heavy, *light))
    spec = replace(spec, end=replace(spec.end, arm_distance=1.0, max_distance=6.0, agree=2))

    def ends(sonar: list[float]) -> tuple[int, str]:
        stream = [{"laser.front": 8.0, "sonar.6": x, "sonar.7": x} for x in sonar]
        [(i, t)] = run(FsmRuntime(spec), stream)  # 0.1 m a sample
        return i, str(t.kind)

    assert ends([4.0] * 20 + [1.0] * 60) == (33, "end-distance")  # the mean 3.0 m + 0.3
    assert ends([4.0] * 80) == (61, "end-distance")  # silent: the first sample past 6.0 m
    assert ends([4.0] * 20 + [1.0] * 6 + [4.0] * 54) == (61, "end-distance")  # a blip


def test_a_guard_that_never_sees_its_before_side_leaves_it_to_the_longest_demonstration():
    """Started past where its guard reads the far side, a state cannot be ended by it: at the
    longest demonstrated distance (5 m) the distance decides, not the window's end."""
    stream = [{"laser.front": 2.0}] * 80  # already below its level: never armed
    [(i, t)] = run(FsmRuntime(fsm()), stream)
    assert (i, t.dest, str(t.kind)) == (50, "e2", "distance")
    seen = [{"laser.front": 8.0}] * 3 + [{"laser.front": 5.0}] * 77  # armed, and waiting
    assert run(FsmRuntime(fsm()), seen) == []


def test_change_guard_measures_from_the_entry_value_across_the_wrap():
    yaw = DetectorSpec("dmu.yaw", "change", 1.4, "rising", 0.0, 1.57, 0.05, 1, 2, 1.0, 2 * math.pi)
    rt = FsmRuntime(fsm(guards=(yaw,)))
    start = 2.9  # the left turn takes the yaw across +pi
    stream = [{"dmu.yaw": math.remainder(start + 0.1 * k, 2 * math.pi)} for k in range(20)]
    fired = run(rt, stream)
    # the change since entry reaches 1.4 rad at sample 14, confirmed at 15
    assert [(i, t.dest) for i, t in fired] == [(15, "e2")]


def test_watchdog_reports_the_state_the_guard_and_what_it_saw():
    rt = FsmRuntime(fsm())
    stream = [{"laser.front": 7.0}] * 100  # 33 s of a corridor end that never comes
    assert run(rt, stream, speed=0.0) == []
    f = rt.failure
    assert f is not None and f.state == "e1"
    # 2 x 10 s (the longest demonstration) + 5 s of slack: the first sample beyond 25 s
    assert f.time == pytest.approx(76 / 3)
    assert f.guards["laser.front"]["value"] == pytest.approx(7.0)
    assert f.guards["laser.front"]["fired"] is False
    assert "laser.front" in f.text()
    assert rt.update({"laser.front": 2.0}, 0.0, 40.0) is None  # nothing runs after a failure


def test_watchdog_on_distance():
    rt = FsmRuntime(fsm())
    run(rt, [{"laser.front": 7.0}] * 40, speed=3.0)  # 1 m per sample, guard silent
    f = rt.failure
    assert f is not None and "m in the state" in f.reason
    assert f.distance == pytest.approx(12.0)  # beyond 2 x 5 m + 1 m


def test_final_state_ends_on_the_demonstrated_distance():
    rt = FsmRuntime(fsm())
    stream = [{"laser.front": 8.0}] * 5 + [{"laser.front": 2.0}] * 40
    fired = run(rt, stream, speed=0.75)  # 0.25 m per sample
    (_, t1), (i2, t2) = fired
    assert (t1.dest, t2.kind, t2.ended) == ("e2", "end-distance", True)
    # e2 entered at sample 7 (1.75 m); 3.0 m more at sample 19
    assert i2 == 19
    assert rt.done is t2 and rt.finished


def test_final_state_ends_on_its_guards():
    end = DetectorSpec("sonar.6", "level", 1.0, "falling", 3.0, 0.5, 0.1, 1, 2, 1.0)
    rt = FsmRuntime(fsm(end_guards=(end,)))
    stream = [{"laser.front": 8.0, "sonar.6": 3.0}] * 5 + [{"laser.front": 2.0, "sonar.6": 3.0}] * 5
    stream += [{"laser.front": 2.0, "sonar.6": 0.5}] * 3
    fired = run(rt, stream, speed=0.0)
    assert [(i, t.kind) for i, t in fired] == [(7, "guards"), (11, "end-guards")]


def test_start_anywhere_picks_the_state_whose_signature_matches():
    states = (
        state("e1", laser_front=8.0, compass=90.0),
        state("e2", "turn", {"v": 0.1, "omega": 0.5}, laser_front=3.0, compass=0.0),
        state("e3", laser_front=8.0, compass=180.0),
    )
    rt = FsmRuntime(fsm(states=states))
    assert rt.start_anywhere({"laser.front": 7.5, "compass": 175.0}) == "e3"
    assert rt.start_anywhere({"laser.front": 7.9, "compass": 95.0}) == "e1"
    assert rt.start_anywhere({"laser.front": 3.2, "compass": 359.0}) == "e2"  # across north
    assert rt.start_anywhere({}) == "e1"  # nothing live: the initial state
    rt.start("e3")
    assert rt.state == "e3"
    with pytest.raises(ImaError, match="no state 'e9'"):
        rt.start("e9")


def test_start_anywhere_places_the_robot_along_a_state_by_its_profile():
    """The end of a turn looks like the start of the straight after it, so the signatures (means)
    would pick the turn; the straight's profile holds the same view at its start and says how
    far along it the robot is."""
    turn = replace(
        state("e1", "turn", {"v": 0.1, "omega": 0.5}, laser_front=4.0),
        profile=ProfileSpec((0.25, 0.75), {"laser.front": (1.0, 7.0)}),
    )
    straight = replace(
        state("e2", laser_front=3.0),
        profile=ProfileSpec((0.125, 0.375, 0.625, 0.875), {"laser.front": (7.0, 4.0, 2.0, 0.0)}),
    )
    rt = FsmRuntime(fsm(states=(turn, straight)))
    assert rt.locate({"laser.front": 3.9}) == ("e2", 0.375)
    assert rt.locate({"laser.front": 1.2}) == ("e1", 0.25)
    assert rt.locate({}) == ("e1", 0.0)
    plain = FsmRuntime(fsm(states=(replace(turn, profile=None), replace(straight, profile=None))))
    assert plain.locate({"laser.front": 3.9}) == ("e1", 0.0)  # the means alone say the turn
    # a profile of features that cannot be compared (no spread across signatures) falls back
    blind = replace(straight, profile=ProfileSpec((0.5,), {"sonar.3": (1.0,)}))
    assert FsmRuntime(fsm(states=(turn, blind))).locate({"laser.front": 3.1}) == ("e2", 0.0)


def test_a_profile_that_does_not_fit_its_places_is_refused():
    bad = replace(state("e1"), profile=ProfileSpec((0.25, 0.75), {"laser.front": (1.0,)}))
    with pytest.raises(ImaError, match="1 values for 2 places"):
        FsmRuntime(fsm(states=(bad,)))


def test_a_final_state_started_part_way_along_ends_after_the_rest_of_its_distance():
    final = replace(state("e1"), distance={"mean": 3.0, "max": 3.5})
    rt = FsmRuntime(fsm(guards=(), states=(final,)))
    rt.start("e1", progress=0.75)
    fired = run(rt, [{}] * 40, speed=0.3)  # 0.1 m per sample; 3 m demonstrated
    assert [(i, t.kind) for i, t in fired] == [(8, "end-distance")]  # 0.75 m, not 3 m
    with pytest.raises(ImaError, match="progress"):
        rt.start("e1", progress=1.5)


def test_relative_features_are_left_out_of_the_signature():
    states = (
        state("e1", laser_front=8.0, odom_x=0.0),
        state("e2", "turn", {"v": 0.1, "omega": 0.5}, laser_front=3.0, odom_x=100.0),
    )
    rt = FsmRuntime(fsm(states=states))
    # odometry says e2 by a mile, but its zero is wherever the robot was switched on
    assert rt.start_anywhere({"laser.front": 7.8, "odom.x": 100.0}) == "e1"


def test_the_machine_holds_only_callables():
    rt = FsmRuntime(fsm(guards=_three_guards()))
    for event in rt.machine.events.values():
        for ts in event.transitions.values():
            for t in ts:
                assert all(callable(c.func) for c in t.conditions)
    assert all(callable(c) for c in rt.machine.after_state_change)


def test_the_distance_chain_switches_each_boundary_at_its_mean_distance():
    spec = distance_chain(fsm(end_guards=(FRONT,)))
    assert all(t.guards == () for t in spec.transitions) and spec.end.guards == ()
    assert spec.transitions[0].max_distance == 4.0  # e1's mean distance
    rt = FsmRuntime(spec, bound_started=True)
    rt.start("e1", progress=0.5)  # put down half way along e1: 2 m of it behind
    stream = [{"laser.front": 2.0}] * 60  # what the learned guard would fire on, ignored
    fired = run(rt, stream, speed=0.3)  # 0.1 m per sample
    assert [(i, t.kind) for i, t in fired] == [(20, "distance"), (50, "end-distance")]


def test_a_stop_state_ends_on_its_demonstrated_duration():
    stop = replace(state("e2", "stop", {}), duration={"mean": 2.0, "max": 2.5})
    states = (state("e1", laser_front=8.0), stop, state("e3", laser_front=3.0))
    spec = distance_chain(fsm(states=states))
    assert spec.transitions[1].max_duration == 2.0 and spec.transitions[1].max_distance is None
    rt = FsmRuntime(spec, bound_started=True)
    fired = run(rt, [{}] * 90, speed=0.3)
    kinds = [(t.source, t.kind) for _, t in fired]
    assert kinds == [("e1", "distance"), ("e2", "time"), ("e3", "end-distance")]
    (i1, _), (i2, _), _ = fired
    assert (i2 - i1) / 3 == pytest.approx(2.0, abs=0.34)  # two seconds standing


def test_locate_among_given_states():
    straight = replace(
        state("e1", laser_front=8.0),
        profile=ProfileSpec((0.25, 0.75), {"laser.front": (7.0, 3.0)}),
    )
    other = replace(
        state("e2", "turn", {"v": 0.1, "omega": 0.5}, laser_front=2.0),
        profile=ProfileSpec((0.5,), {"laser.front": (2.0,)}),
    )
    rt = FsmRuntime(fsm(states=(straight, other)))
    assert rt.locate({"laser.front": 2.1}) == ("e2", 0.5)
    assert rt.locate({"laser.front": 2.1}, among=("e1",)) == ("e1", 0.75)
    with pytest.raises(ImaError):
        rt.locate({"laser.front": 2.1}, among=("e9",))


def test_the_end_comes_a_learned_lead_after_its_guards_and_distance_is_the_fallback():
    end = DetectorSpec("sonar.6", "level", 1.0, "falling", 3.0, 0.5, 0.1, 1, 1, 1.0)
    base = fsm(end_guards=(end,))
    spec = replace(base, end=replace(base.end, lead=0.5, arm_distance=1.0, max_distance=5.95))
    rt = FsmRuntime(spec)
    # e2 entered at sample 7 (guards fire at 5, confirm 2); 0.1 m per sample from then on
    stream = [{"laser.front": 8.0, "sonar.6": 3.0}] * 5 + [
        {"laser.front": 2.0, "sonar.6": 3.0}
    ] * 20
    stream += [{"laser.front": 2.0, "sonar.6": 0.5}] * 20
    fired = run(rt, stream, speed=0.3)
    # the wall closes in at sample 25 (1.8 m into e2): 0.5 m more, at sample 30
    assert [(i, t.kind) for i, t in fired] == [(7, "guards"), (30, "end-guards")]
    assert fired[1][1].evidence["announced_at"] == pytest.approx(1.8, abs=0.01)
    # short of the window (before 1 m), the wall alone does not end the route
    rt = FsmRuntime(spec)
    stream = [{"laser.front": 8.0, "sonar.6": 3.0}] * 5 + [{"laser.front": 2.0, "sonar.6": 3.0}]
    stream += [{"laser.front": 2.0, "sonar.6": 0.5}] * 3 + [
        {"laser.front": 2.0, "sonar.6": 3.0}
    ] * 80
    fired = run(rt, stream, speed=0.3)
    # never announced in the window: the route ends at max_distance, 5.95 m into e2
    assert [(i, t.kind) for i, t in fired] == [(7, "guards"), (67, "end-distance")]
