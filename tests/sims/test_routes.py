"""Every route of every built-in world can be driven: straight legs, turns on the spot."""

import pytest
from drive import follow

from ima.robot import load_robot
from sims.simulation import Simulation
from sims.world_file import builtin_worlds, load_world

ROUTES = [(w, r) for w in builtin_worlds() for r in load_world(w).routes]
ROBOT_OF = {"maze": "turtlebot3"}  # 1 m corridors: Scooter (0.7 x 1.0 m) does not fit
CROSSED = {"park"}  # people walk across the path: a driver that never stops meets them


@pytest.mark.parametrize(("world_name", "route_name"), ROUTES)
def test_route_is_drivable(world_name, route_name):
    world = load_world(world_name)
    route = world.routes[route_name]
    robot = load_robot(ROBOT_OF.get(world_name, "scooter"))
    off = dict.fromkeys([*robot.present, "pose", "contact"], 0.0)
    sim = Simulation(
        world, seed=1, start=route.start, rates=off, camera=False, people=True, robot=robot
    )
    error = follow(sim, route)
    people = [c for c in sim.collisions if c.other.startswith("person")]
    assert [c for c in sim.collisions if c not in people] == []  # no wall, post or box
    assert people == [] or world_name in CROSSED
    assert error < 0.5
