"""The filter sequencer on hand-built chains with known answers: the prior alone changes state
at the demonstrations' mean, evidence moves it to where the features say, the yaw tells two
lanes of a corridor apart, and a corner the behaviour turned early is recovered."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ima.errors import ImaError
from sequencer.fsm.belief import ChainBelief, Leg, Unit, leg_grid
from sequencer.fsm.events import Trigger
from sequencer.fsm.filter import FilterRuntime
from sequencer.fsm.spec import BehaviorRef, EndSpec, FsmSpec, ProfileSpec, StateSpec, TransitionSpec

AT = (0.0, 0.25, 0.5, 0.75, 1.0)


def straight(name: str, length: float, front: tuple[float, ...], heading: float = 0.0) -> StateSpec:
    return StateSpec(
        name,
        BehaviorRef("move_forward", {"v": 0.3}),
        {"mean": length / 0.3, "max": 1.2 * length / 0.3},
        {"mean": length, "max": 1.1 * length, "std": 0.05 * length},
        {"laser.front": float(np.mean(front))},
        profile=ProfileSpec(
            AT,
            {"laser.front": front},
            {"laser.front": (0.1,) * len(AT)},
            (heading,) * len(AT),
        ),
        rotation={"mean": 0.0, "std": 0.01},
    )


def turn(name: str, angle: float, start: float, front: tuple[float, ...]) -> StateSpec:
    return StateSpec(
        name,
        BehaviorRef("turn", {"v": 0.0, "omega": math.copysign(0.5, angle)}),
        {"mean": abs(angle) / 0.5, "max": 1.3 * abs(angle) / 0.5},
        {"mean": 0.05, "max": 0.1, "std": 0.01},
        {"laser.front": float(np.mean(front))},
        profile=ProfileSpec(
            AT,
            {"laser.front": front},
            {"laser.front": (0.1,) * len(AT)},
            tuple(start + angle * a for a in AT),
        ),
        rotation={"mean": angle, "std": 0.03},
    )


def chain(*states: StateSpec) -> FsmSpec:
    return FsmSpec(
        world="test",
        route="r",
        tau=1 / 3,
        initial=states[0].name,
        accepting=(states[-1].name,),
        states=states,
        transitions=tuple(
            TransitionSpec(a.name, b.name, i + 1, 0.5, ())
            for i, (a, b) in enumerate(itertools.pairwise(states))
        ),
        end=EndSpec(states[-1].name, (), states[-1].distance["mean"], 0.3),
    )


FLAT = (5.0,) * 5


def drive(rt: FilterRuntime, feature, yaw, step: float = 0.1, limit: float = 40.0):
    """Drive at ``step`` m a sample from the start of the first state; ``feature(d)`` and
    ``yaw(d, state)`` the live values at distance ``d``. Returns (distance, transition) of every
    change, and the last distance."""
    fired = []
    d = 0.0
    rt.start(rt.spec.initial, 0.0)
    while not rt.finished and d < limit:
        e = rt.update({"laser.front": feature(d)}, d, d / 0.3, yaw=yaw(d, rt.state))
        if e is not None:
            fired.append((d, e))
        d += step
    return fired, d


def test_without_evidence_each_state_changes_at_its_mean_distance():
    rt = FilterRuntime(chain(straight("a", 4.0, FLAT), straight("b", 3.0, FLAT)))
    fired, _ = drive(rt, lambda d: 5.0, lambda d, s: 0.0)
    assert [e.kind for _, e in fired] == [Trigger.DISTANCE, Trigger.END_DISTANCE]
    assert fired[0][0] == pytest.approx(4.0, abs=0.25)
    assert fired[1][0] == pytest.approx(7.0, abs=0.35)


def test_a_feature_moves_the_change_to_where_it_is_seen():
    # taught: the wall ahead closes in over the last metre of a 4 m leg; live, the corridor is
    # 1 m shorter, so the wall comes a metre early and the state changes there, on evidence
    front = (8.0, 8.0, 8.0, 6.0, 2.0)
    spec = chain(straight("a", 4.0, front), straight("b", 3.0, (2.0, 2.0, 8.0, 8.0, 8.0)))
    rt = FilterRuntime(spec)

    def seen(d: float) -> float:  # the taught profile, played 1 m shorter
        x = np.clip(d / 3.0, 0.0, 1.0)
        return float(np.interp(x, (0.0, 0.25, 0.5, 0.75, 1.0), front)) if d < 3.0 else 2.0

    fired, _ = drive(rt, seen, lambda d, s: 0.0)
    d, first = fired[0]
    assert first.dest == "b"
    assert first.kind == Trigger.GUARDS
    assert d == pytest.approx(3.0, abs=0.4)


def test_the_yaw_tells_the_lanes_of_an_out_and_back_corridor_apart():
    # out along a 4 m corridor, a U-turn on the spot, back along it: the same features both
    # ways, so only the yaw says which lane the robot is in
    spec = chain(
        straight("out", 4.0, FLAT, heading=0.0),
        turn("u", math.pi, 0.0, FLAT),
        straight("back", 4.0, FLAT, heading=math.pi),
    )
    rt = FilterRuntime(spec)
    state, _, _ = rt.begin({"laser.front": 5.0}, "auto", math.pi)
    assert state in ("out", "back")  # put down anywhere with no frame: features cannot say
    rt = FilterRuntime(spec)
    rt.start("out", 0.0)
    fired, d, yaw, t = [], 0.0, 0.0, 0.0
    while not rt.finished and t < 200:
        if rt.state == "u":
            yaw = min(math.pi, yaw + 0.15)  # turning on the spot
        else:
            d += 0.1
        e = rt.update({"laser.front": 5.0}, d, t, yaw=yaw)
        if e is not None:
            fired.append((rt.state, round(d, 1), round(yaw, 2)))
        t += 1 / 3
    assert [f[0] for f in fired] == ["u", "back", "back"]
    assert fired[0][1] == pytest.approx(4.0, abs=0.3)  # the U-turn at the dead end
    assert fired[1][2] == pytest.approx(math.pi, abs=0.3)  # turned round, then back
    assert fired[2][1] == pytest.approx(8.0, abs=0.6)  # the end, a lane's length later


def test_put_down_somewhere_along_the_first_state_the_features_place_it():
    front = (8.0, 7.0, 6.0, 5.0, 4.0)  # the wall ahead draws closer all along the leg
    rt = FilterRuntime(chain(straight("a", 4.0, front), straight("b", 3.0, FLAT)))
    state, progress, _ = rt.begin({"laser.front": 6.0}, "initial", 0.0)
    assert state == "a"
    assert progress == pytest.approx(0.5, abs=0.1)


def test_the_final_leg_ends_on_the_demonstrations_mean_and_reports_done():
    rt = FilterRuntime(chain(straight("a", 5.0, FLAT)))
    fired, _ = drive(rt, lambda d: 5.0, lambda d, s: 0.0)
    assert len(fired) == 1
    d, end = fired[0]
    assert end.ended and rt.done is end
    assert d == pytest.approx(5.0, abs=0.3)


def test_a_turn_is_measured_by_its_rotation_not_its_distance():
    spec = chain(turn("left", math.pi / 2, 0.0, FLAT), straight("b", 2.0, FLAT, math.pi / 2))
    rt = FilterRuntime(spec)
    assert rt.legs[0].unit == Unit.RADIANS
    rt.start("left", 0.0)
    rt.update({"laser.front": 5.0}, 0.0, 0.0, yaw=0.0)
    yaw, fired = 0.0, []
    for i in range(200):
        yaw = min(math.pi / 2 + 0.2, yaw + 0.05)  # turning on the spot: no distance
        e = rt.update({"laser.front": 5.0}, 0.0, i / 3, yaw=yaw)
        if e is not None:
            fired.append((yaw, e))
            break
    assert fired and fired[0][1].dest == "b"
    assert fired[0][0] == pytest.approx(math.pi / 2, abs=0.25)


def test_unknown_start_state_is_refused():
    rt = FilterRuntime(chain(straight("a", 5.0, FLAT)))
    with pytest.raises(ImaError, match="no state 'nowhere'"):
        rt.start("nowhere")


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.0, 2.0), min_size=1, max_size=40), st.floats(0.5, 20.0))
def test_predict_never_loses_or_makes_probability(steps, mean):
    cells = leg_grid(mean, Unit.METRES)
    legs = [
        Leg(n, Unit.METRES, mean, 0.1 * mean, cells, np.zeros((len(cells), 0)), np.zeros(0), None)
        for n in ("a", "b")
    ]
    b = ChainBelief(legs, [])
    b.spread_over([0])
    for s in steps:
        b.predict([s, s])
        total = float(b.marginals().sum())
        assert total == pytest.approx(1.0, abs=1e-9)
        assert all(float(m.min()) >= 0.0 for m in b.mass)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.one_of(st.floats(-1e6, 1e6), st.just(math.nan), st.just(math.inf))))
def test_any_live_value_leaves_a_proper_belief(values):
    rt = FilterRuntime(chain(straight("a", 4.0, FLAT), straight("b", 3.0, FLAT)))
    rt.begin({"laser.front": 5.0}, "initial", 0.0)
    for i, v in enumerate(values):
        rt.update({"laser.front": v}, 0.1 * i, i / 3, yaw=v if abs(v) < 10 else None)
        p = rt.belief.marginals()
        assert np.isfinite(p).all() and p.sum() == pytest.approx(1.0, abs=1e-9)
