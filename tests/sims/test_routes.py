"""Every route of every built-in world can be driven: straight legs, turns on the spot."""

import pytest
from drive import follow

from sims.simulation import Simulation
from sims.world_file import builtin_worlds, load_world

ROUTES = [(w, r) for w in builtin_worlds() for r in load_world(w).routes]


@pytest.mark.parametrize(("world_name", "route_name"), ROUTES)
def test_route_is_drivable(world_name, route_name):
    world = load_world(world_name)
    route = world.routes[route_name]
    streams = ("laser", "sonar", "odom", "dmu", "compass", "camera", "pose", "contact")
    off = dict.fromkeys(streams, 0.0)
    sim = Simulation(world, seed=1, start=route.start, rates=off, camera=False, people=True)
    error = follow(sim, route)
    assert sim.collisions == []
    assert error < 0.5
