"""Planning over a network, against brute force: the cheapest way by demonstrated distance, one
way only, and an error naming what to teach where there is no way."""

from __future__ import annotations

import itertools
import math
from dataclasses import replace
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ima.errors import ImaError
from sequencer.network.network_file import Network, NetworkRoute
from sequencer.network.plan import distances, plan
from tests.sequencer import network_fixture as nf


def _net(edges: list[tuple[str, str, float]]) -> Network:
    places = sorted({p for a, b, _ in edges for p in (a, b)} | {"P0"})
    routes = tuple(
        NetworkRoute(f"r{i}_{a}_to_{b}", a, b, Path(f"r{i}.yaml"), nf.route_fsm("A_to_B", length))
        for i, (a, b, length) in enumerate(edges)
    )
    return Network("n", dict.fromkeys(places, ""), routes, Path("n.yaml"))


def _brute(net: Network, a: str, b: str) -> float:
    """The cheapest simple path by enumeration."""
    best = math.inf
    routes = list(net.routes)
    for k in range(1, len(routes) + 1):
        for combo in itertools.permutations(routes, k):
            if combo[0].origin != a or combo[-1].destination != b:
                continue
            if any(x.destination != y.origin for x, y in itertools.pairwise(combo)):
                continue
            best = min(best, sum(r.length for r in combo))
    return best


edge = st.tuples(
    st.sampled_from(["P0", "P1", "P2", "P3"]),
    st.sampled_from(["P0", "P1", "P2", "P3"]),
    st.floats(0.5, 20.0),
).filter(lambda e: e[0] != e[1])


@settings(max_examples=40, deadline=None)
@given(st.lists(edge, min_size=1, max_size=6), st.sampled_from(["P1", "P2", "P3"]))
def test_the_plan_is_the_cheapest_way(edges, goal):
    net = _net(edges)
    if goal not in net.places:
        return
    best = _brute(net, "P0", goal)
    if math.isinf(best):
        with pytest.raises(ImaError, match="no taught way"):
            plan(net, "P0", goal)
        assert math.isinf(distances(net, "P0")[goal])
        return
    legs = plan(net, "P0", goal)
    assert legs[0].origin == "P0" and legs[-1].destination == goal
    assert all(x.destination == y.origin for x, y in itertools.pairwise(legs))
    assert sum(r.length for r in legs) == pytest.approx(best)


def test_a_route_is_driven_only_the_way_it_was_taught():
    net = nf.network()
    assert [r.name for r in plan(net, "A", "B")] == ["A_to_B"]
    assert [r.name for r in plan(net, "B", "A")] == ["B_to_C", "C_to_A"]
    oneway = replace(net, routes=tuple(r for r in net.routes if r.name == "A_to_B"))
    with pytest.raises(ImaError) as err:
        plan(oneway, "B", "A")
    text = str(err.value)
    assert "goes the other way" in text and "A_to_B" in text
    assert "ima teach --from B --to A" in text


def test_already_there_is_no_legs_and_unknown_places_are_named():
    net = nf.network()
    assert plan(net, "C", "C") == []
    with pytest.raises(ImaError, match="no place 'kitchen'") as err:
        plan(net, "A", "kitchen")
    assert "A, B, C" in str(err.value)
