"""Routes joined into one chain: the states in order under their routes' names, the
transitions renumbered, and each route's yaw profile turned into the first route's frame."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from ima.errors import ImaError
from sequencer.fsm.filter import FilterRuntime
from sequencer.network.join import join, split_name
from tests.sequencer import network_fixture as nf
from tests.sequencer.test_filter import AT, chain, straight, turn


def _left_route(name: str) -> tuple[str, object]:
    """Straight east, a left turn, straight north: ends heading +pi/2 in its own frame."""
    return name, chain(
        straight("e1", 3.0, (4.0,) * 5, 0.0),
        turn("e2", math.pi / 2, 0.0, (3.0,) * 5),
        straight("e3", 2.0, (5.0,) * 5, math.pi / 2),
    )


def test_states_and_transitions_in_driving_order():
    a, b = ("A_to_B", nf.route_fsm("A_to_B", 6.0)), ("B_to_C", nf.route_fsm("B_to_C", 8.0))
    spec = join([a, b])
    assert [s.name for s in spec.states] == ["A_to_B__e1", "A_to_B__e2", "B_to_C__e1", "B_to_C__e2"]
    assert [(t.source, t.dest, t.boundary) for t in spec.transitions] == [
        ("A_to_B__e1", "A_to_B__e2", 1),
        ("A_to_B__e2", "B_to_C__e1", 2),
        ("B_to_C__e1", "B_to_C__e2", 3),
    ]
    assert spec.initial == "A_to_B__e1" and spec.accepting == ("B_to_C__e2",)
    assert spec.end.state == "B_to_C__e2"
    assert split_name("B_to_C__e2") == ("B_to_C", "e2")
    FilterRuntime(spec)  # a chain the filter runs


def test_each_route_turned_into_the_first_ones_frame():
    spec = join([_left_route("r1"), _left_route("r2"), _left_route("r3")])
    starts = [s.profile.heading[0] for s in spec.states if s.name.endswith("e1")]
    # r2 begins heading where r1 ended (+pi/2), r3 where r2 ended (pi)
    assert starts[0] == pytest.approx(0.0)
    assert starts[1] == pytest.approx(math.pi / 2)
    assert abs(abs(starts[2]) - math.pi) < 1e-9
    last = spec.states[-1].profile.heading[-1]
    assert last == pytest.approx(-math.pi / 2)  # three left turns: facing south


def test_a_route_without_yaw_breaks_the_chain_of_frames():
    name, r = _left_route("r2")
    bare = replace(
        r, states=tuple(replace(s, profile=replace(s.profile, heading=None)) for s in r.states)
    )
    spec = join([_left_route("r1"), (name, bare), _left_route("r3")])
    headings = [s.profile.heading for s in spec.states]
    assert headings[0] is not None
    assert all(h is None for h in headings[3:])


def test_starting_part_way_leaves_the_states_behind_out():
    spec = join([_left_route("r1"), _left_route("r2")], first_state="e3")
    assert [s.name for s in spec.states] == ["r1__e3", "r2__e1", "r2__e2", "r2__e3"]
    with pytest.raises(ImaError, match="no state 'e9'"):
        join([_left_route("r1")], first_state="e9")


def test_routes_sampled_at_different_periods_are_refused():
    a = nf.route_fsm("A_to_B", 6.0)
    with pytest.raises(ImaError, match="samples every"):
        join([("a", a), ("b", replace(a, tau=0.5))])
    with pytest.raises(ImaError, match="at least one route"):
        join([])
    assert AT  # the shared profile fractions
