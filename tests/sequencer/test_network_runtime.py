"""Going anywhere on a network with a known answer (``network_fixture``): the robot is located
on the right route, the plan is the cheapest, the legs hand over without a stop, the goal is
reached where it is, a patrol goes round, and a robot carried elsewhere is found and replanned."""

from __future__ import annotations

import numpy as np
import pytest

from ima.errors import ImaError
from sequencer.network.join import split_name
from sequencer.network.locate import Locator
from sequencer.network.runtime import NetworkRuntime
from tests.sequencer import network_fixture as nf

STEP = 0.1  # m a sample


class World:
    """The robot's true place: a route and how far along it; it drives on along whichever
    route the runtime is on, at the true lengths (``stretch`` x the demonstrated)."""

    def __init__(self, route: str, d: float, stretch: float = 1.0, seed: int = 0) -> None:
        self.route, self.d, self.stretch = route, d, stretch
        self.rng = np.random.default_rng(seed)
        self.travelled = 0.0

    def length(self, route: str) -> float:
        return nf.network().route(route).length * self.stretch

    def look(self) -> dict[str, float]:
        f = nf.seen(self.route, self.d / self.stretch)
        return {k: v + float(self.rng.normal(0, nf.NOISE / 2)) for k, v in f.items()}

    def move(self, rt: NetworkRuntime) -> None:
        self.d += STEP
        self.travelled += STEP
        if self.d >= self.length(self.route):
            nxt = next_route(rt, self.route)
            if nxt is not None:
                self.d -= self.length(self.route)
                self.route = nxt


def next_route(rt: NetworkRuntime, route: str) -> str | None:
    """The route after ``route`` in the runtime's chain (None: it ends there); the chain's
    first when the runtime has planned on from the end of ``route`` already."""
    names = [split_name(s.name)[0] for s in rt.spec.states]
    order = list(dict.fromkeys(names))
    if route not in order:
        return order[0]
    if order.index(route) + 1 < len(order):
        return order[order.index(route) + 1]
    return None


def drive(rt: NetworkRuntime, world: World, limit: float = 120.0, kidnap=None):
    """Run until the end; ``kidnap(world, travelled)`` may move the robot. Returns the
    transitions with the true place at each."""
    rt.begin(world.look())
    seen = []
    while not rt.finished and world.travelled < limit:
        world.move(rt)
        if kidnap is not None:
            kidnap(world)
        t = rt.update(world.look(), world.travelled, world.travelled / 0.3)
        if t is not None:
            seen.append((t, world.route, world.d))
    return seen


def test_one_look_finds_the_route_and_the_place():
    loc = Locator(nf.network())
    for route, d in [("B_to_C", 3.0), ("C_to_A", 2.5), ("A_to_C", 8.0), ("A_to_B", 4.0)]:
        where = loc.locate(nf.seen(route, d))
        assert where.route == route
        state = nf.network().route(route).spec.state(where.state)
        part = state.distance["mean"]
        k = int(where.state[1:]) - 1
        assert abs(k * part + where.metres - d) < 0.6


def test_the_errand_takes_the_cheapest_way_and_hands_over_without_stopping():
    rt = NetworkRuntime(nf.network(), ["C"])
    world = World("A_to_B", 0.5, stretch=1.1)
    changes = drive(rt, world)
    legs = [leg.route for leg in rt.errands[0].legs]
    assert legs == ["A_to_B", "B_to_C"]  # 14 m round, against 16 m across
    handovers = [c for c in changes if "handover" in c[0].evidence]
    assert len(handovers) == 1
    _t, route, d = handovers[0]
    # handed over where A -> B really ends (10 % longer than taught): features, not distance
    true_end = world.length("A_to_B")
    at = d if route == "A_to_B" else true_end + d
    assert abs(at - true_end) < 0.8
    assert rt.done is not None and rt.failure is None
    assert world.route == "B_to_C"
    assert abs(world.d - world.length("B_to_C")) < 0.8
    assert rt.replans == 0
    assert [leg.outcome for leg in rt.errands[0].legs] == ["done", "done"]


def test_a_robot_mid_route_finishes_it_first():
    rt = NetworkRuntime(nf.network(), ["B"])
    world = World("C_to_A", 2.0)
    drive(rt, world)
    assert [leg.route for leg in rt.errands[0].legs] == ["C_to_A", "A_to_B"]
    assert rt.done is not None and world.route == "A_to_B"
    assert abs(world.d - world.length("A_to_B")) < 0.8


def test_a_patrol_goes_round_and_counts_its_laps():
    rt = NetworkRuntime(nf.network(), ["B", "C", "A"], loops=2)
    world = World("A_to_B", 0.3)
    drive(rt, world, limit=200.0)
    assert rt.done is not None
    assert rt.laps == 2
    assert rt.replans == 0
    assert world.route == "C_to_A" and abs(world.d - world.length("C_to_A")) < 0.8


def test_a_robot_carried_elsewhere_is_found_and_replanned():
    rt = NetworkRuntime(nf.network(), ["A"])
    world = World("A_to_B", 3.0)  # past the place A: on the way to B, then round to A
    moved = []

    def kidnap(w: World) -> None:
        if not moved and w.travelled >= 2.0:
            moved.append(True)
            w.route, w.d = "A_to_C", 7.0  # picked up and put down on the way across

    drive(rt, world, limit=80.0, kidnap=kidnap)
    assert rt.replans == 1
    assert [leg.route for leg in rt.errands[-1].legs] == ["A_to_C", "C_to_A"]
    assert "replanned" in [leg.outcome for leg in rt.errands[0].legs]
    assert rt.done is not None
    assert world.route == "C_to_A" and abs(world.d - world.length("C_to_A")) < 0.8


def test_a_robot_standing_at_its_goal_has_arrived():
    rt = NetworkRuntime(nf.network(), ["A"])
    rt.begin(nf.seen("A_to_B", 0.5))
    assert rt.done is not None and rt.done.evidence["at"] == "A"
    assert rt.errands[0].legs == []


def test_no_way_there_is_said_before_moving_with_what_to_teach():
    net = nf.network()
    only_forward = type(net)(
        net.name,
        {**net.places, "D": ""},
        net.routes,
        net.file,
    )
    rt = NetworkRuntime(only_forward, ["D"])
    with pytest.raises(ImaError, match="no taught way") as err:
        rt.begin(nf.seen("A_to_B", 0.2))
    assert "ima teach --from A --to D" in str(err.value)
    assert rt.runtime is None  # nothing to drive
