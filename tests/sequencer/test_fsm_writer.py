"""The FSM file written from the reader's types: read(write(spec)) == spec, and ``ima learn``'s
file the same, byte for byte, as before the writer was one."""

from __future__ import annotations

from itertools import pairwise
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ima.errors import ImaError
from sequencer.features.candidates import period_of
from sequencer.features.detectors import DetectorSpec
from sequencer.features.heading import LearnedHeading
from sequencer.fsm.spec import (
    BehaviorRef,
    EndSpec,
    FsmSpec,
    ProfileSpec,
    StateSpec,
    TransitionSpec,
    parse_fsm,
    read_fsm,
)
from sequencer.fsm.writer import fsm_text, fsm_to_dict, write_fsm_spec
from sequencer.learn.chain import Chain, EpisodeNode, Link, Profile, Stats
from sequencer.learn.compile import compile_chain, write_fsm

GOLDEN = Path(__file__).parent / "data" / "learned_fsm.yaml"
FEATURES = ("compass", "dmu.vx", "laser.longest_segment", "dmu.yaw_rate")


def _detector(feature: str, level: float, direction: str = "rising", **kw: float) -> DetectorSpec:
    return DetectorSpec(
        feature=feature,
        form=str(kw.pop("form", "level")),
        level=level,
        direction=direction,
        before=level - 1.23456789,
        after=level + 2.000000449,
        tolerance=0.3333333333,
        period=period_of(feature),
        **kw,  # type: ignore[arg-type]
    )


def hand_built_chain() -> Chain:
    """A chain with every optional part of the file in it somewhere, and figures that round."""
    straight = EpisodeNode(
        0,
        "e1",
        "straight",
        "move_forward",
        {"v": 0.39041234567},
        Stats(17.00000001, 1.5456034, 18.6666667, 15.2),
        Stats(6.5517043, 0.6224971, 7.2215069, 5.8),
        {"compass": 40.1075361, "laser.longest_segment": 22.4463731},
        heading=LearnedHeading(40.0560001, 1.6320004),
        profile=Profile(
            (0.0, 0.3333333333, 1.0),
            {"compass": (40.26517, 40.1879123, 40.33836111), "dmu.vx": (0.1, 0.2, 0.3)},
            {"compass": (1.6600941, 1.66009412, 1.9833521)},
            (0.0026151, -0.0003881, 0.0003331),
        ),
        rotation=Stats(-0.0015381, 0.0079651, 0.01),
    )
    turn = EpisodeNode(
        1,
        "e2",
        "left",
        "turn",
        {"v": 0.1499, "omega": 0.2269},
        Stats(7.0, 1.027402, 8.333333),
        Stats(1.01392, 0.159195, 1.218092),
        {"dmu.yaw_rate": 0.2186481},
        profile=Profile((0.0, 1.0), {"dmu.yaw_rate": (0.01, 0.2)}),
    )
    pause = EpisodeNode(2, "e3", "stop", "stop", {}, Stats(3.0, 0.5, 3.5), Stats(0.0, 0.0, 0.0), {})
    last = EpisodeNode(
        3,
        "e4",
        "straight",
        "move_forward",
        {"v": 0.4},
        Stats(9.0, 0.7, 10.1),
        Stats(3.5, 0.25, 3.9, 3.1),
        {"laser.longest_segment": 12.5},
    )
    return Chain(
        world="synthetic",
        route="route1",
        tau=1 / 3,
        nodes=[straight, turn, pause, last],
        links=[
            Link(
                1,
                "e1",
                "e2",
                [
                    _detector("laser.longest_segment", 30.1234567, weight=0.6666667),
                    _detector("compass", 359.9999999, "falling", form="change", weight=0.3333333),
                ],
                vote=0.55555555,
                arm_distance=4.81234567,
                max_distance=9.7777777,
                agree=2,
            ),
            Link(2, "e2", "e3", [], vote=0.5, arm_distance=0.0, max_distance=1.01392),
            Link(3, "e3", "e4", [], vote=0.5, max_duration=3.0000001),
        ],
        end_distance=Stats(3.5, 0.25, 3.9, 3.1),
        end_guards=[_detector("laser.longest_segment", 8.0, "falling", smoothing=5, confirm=3)],
        end_vote=0.7500001,
        end_lead=1.4999999,
        end_agree=1,
    )


def test_the_file_ima_learn_writes_is_unchanged(tmp_path):
    # the golden file was written by the hand-built writer this one replaces
    written = write_fsm(tmp_path / "fsm.yaml", hand_built_chain())
    assert written.read_text() == GOLDEN.read_text()
    assert read_fsm(written) == compile_chain(hand_built_chain())


def test_an_end_without_guards_has_no_window_and_no_lead():
    chain = hand_built_chain()
    chain.end_guards = []
    data = fsm_to_dict(compile_chain(chain))
    assert data["end"] == {
        "state": "e4",
        "guards": [],
        "vote": 0.75,
        "distance": {"mean": 3.5, "tolerance": 0.5},
    }
    assert parse_fsm(fsm_text(compile_chain(chain))).end.lead == 0.0


def test_a_machine_the_reader_refuses_is_not_written(tmp_path):
    spec = compile_chain(hand_built_chain())
    bad = FsmSpec(**{**spec.__dict__, "initial": "nowhere"})
    path = tmp_path / "out" / "fsm.yaml"
    with pytest.raises(ImaError, match=r"not writing .* unknown state 'nowhere'") as err:
        write_fsm_spec(path, bad)
    assert err.value.key == "initial" and err.value.file == str(path)
    assert not path.exists()


# --- the round trip, for any machine the reader accepts ---------------------------------------

_float = st.floats(-1e4, 1e4, allow_nan=False, allow_infinity=False)
_nonneg = st.floats(0.0, 1e4, allow_nan=False, allow_infinity=False)
_positive = st.floats(1e-3, 1e4, allow_nan=False, allow_infinity=False)
_vote = st.floats(1e-3, 1.0, allow_nan=False, allow_infinity=False)
_count = st.integers(1, 20)


@st.composite
def _guards(draw: st.DrawFn) -> tuple[DetectorSpec, ...]:
    out = []
    for _ in range(draw(st.integers(0, 3))):
        feature = draw(st.sampled_from(FEATURES))
        out.append(
            DetectorSpec(
                feature=feature,
                form=draw(st.sampled_from(("level", "change"))),
                level=draw(_float),
                direction=draw(st.sampled_from(("rising", "falling"))),
                before=draw(_float),
                after=draw(_float),
                tolerance=draw(_nonneg),
                smoothing=draw(_count),
                confirm=draw(_count),
                weight=draw(_nonneg),
                period=period_of(feature),
            )
        )
    return tuple(out)


@st.composite
def _stats(draw: st.DrawFn) -> dict[str, float]:
    out = {"mean": draw(_nonneg), "max": draw(_nonneg)}
    if draw(st.booleans()):
        out["std"] = draw(_nonneg)
    return out


@st.composite
def _profile(draw: st.DrawFn) -> ProfileSpec:
    at = tuple(sorted(draw(st.sets(st.floats(0.0, 1.0), min_size=1, max_size=5))))
    n = len(at)
    values = st.lists(_float, min_size=n, max_size=n).map(tuple)
    features = draw(st.dictionaries(st.sampled_from(FEATURES), values, min_size=1))
    spread = {
        f: tuple(draw(st.lists(_nonneg, min_size=n, max_size=n)))
        for f in features
        if draw(st.booleans())
    }
    heading = draw(st.none() | values)
    return ProfileSpec(at, features, spread, heading)


_behaviors = st.one_of(
    st.just(BehaviorRef("stop", {})),
    st.builds(lambda v: BehaviorRef("move_forward", {"v": v}), _positive),
    st.builds(lambda v, w: BehaviorRef("turn", {"v": v, "omega": w}), _nonneg, _float),
)


@st.composite
def fsm_specs(draw: st.DrawFn) -> FsmSpec:
    """A route of one to four states, each leading to the next, with every optional key drawn."""
    n = draw(st.integers(1, 4))
    names = [f"s{i}" for i in range(n)]
    states = tuple(
        StateSpec(
            name=name,
            behavior=draw(_behaviors),
            duration=draw(_stats()),
            distance=draw(_stats()),
            signature=draw(st.dictionaries(st.sampled_from(FEATURES), _float)),
            heading=draw(
                st.none()
                | st.fixed_dictionaries({"compass": st.floats(0.0, 360.0), "spread": _nonneg})
            ),
            profile=draw(st.none() | _profile()),
            rotation=draw(st.none() | st.fixed_dictionaries({"mean": _float, "std": _nonneg})),
        )
        for name in names
    )
    transitions = []
    for i, (a, b) in enumerate(pairwise(names)):
        guards = draw(_guards())
        arm = draw(_nonneg)
        transitions.append(
            TransitionSpec(
                source=a,
                dest=b,
                boundary=i + 1,
                vote=draw(_vote),
                guards=guards,
                arm_distance=arm,
                max_distance=draw(st.none() | st.floats(arm + 0.5, arm + 100.0)),
                max_duration=draw(st.none() | _positive),
                agree=draw(st.integers(1, max(1, len(guards)))),
            )
        )
    end_guards = draw(_guards())
    arm = draw(st.none() | _nonneg)
    return FsmSpec(
        world=draw(st.sampled_from(("synthetic", "fgh2", "a world"))),
        route=draw(st.sampled_from(("route1", "r: two"))),
        tau=draw(_positive),
        initial=names[0],
        accepting=(names[-1],),
        states=states,
        transitions=tuple(transitions),
        end=EndSpec(
            state=names[-1],
            guards=end_guards,
            distance_mean=draw(_nonneg),
            distance_tolerance=draw(_nonneg),
            vote=draw(_vote),
            arm_distance=arm,
            max_distance=draw(st.none() | st.floats((arm or 0.0) + 0.5, (arm or 0.0) + 100.0)),
            lead=draw(_nonneg) if end_guards else draw(st.just(0.0) | _nonneg),
            agree=draw(st.integers(1, 20)),
        ),
    )


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(fsm_specs())
def test_what_is_written_reads_back_the_same(spec):
    assert parse_fsm(fsm_text(spec)) == spec
    assert parse_fsm(fsm_text(spec, comment=None)) == spec
