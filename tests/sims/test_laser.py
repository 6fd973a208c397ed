import dataclasses
import math

import numpy as np
import pytest

from ima.robot import load_robot
from sims.sensors.laser import Laser
from sims.simulation import Simulation
from sims.world_file import load_world

SPEC = load_robot("scooter").sensors.laser
LASER_ANGLES, MAX_RANGE, MOUNT_X = SPEC.angles, SPEC.range_max, SPEC.mount.x


def box_ranges(x: float, y: float, theta: float) -> np.ndarray:
    """Exact ranges from the laser's mount to the walls of the 10 x 6 box."""
    ox, oy = x + MOUNT_X * math.cos(theta), y + MOUNT_X * math.sin(theta)
    out = []
    for a in theta + LASER_ANGLES:
        dx, dy = math.cos(a), math.sin(a)
        ts = [
            t
            for t in (
                (10 - ox) / dx if dx > 1e-12 else math.inf,
                (0 - ox) / dx if dx < -1e-12 else math.inf,
                (6 - oy) / dy if dy > 1e-12 else math.inf,
                (0 - oy) / dy if dy < -1e-12 else math.inf,
            )
            if t > 0
        ]
        out.append(min(min(ts), MAX_RANGE))
    return np.array(out)


@pytest.mark.parametrize("pose", [(5.0, 3.0, 0.0), (2.0, 1.5, 0.7), (8.0, 4.0, -2.5)])
def test_ranges_match_the_box_within_noise(box, pose):
    sim = Simulation(box, seed=3, start=pose, people=False)
    scan = sim.laser_scan()
    exact = box_ranges(*pose)
    assert scan.shape == (181,) and scan.dtype == np.float32
    hit = exact < MAX_RANGE
    assert np.max(np.abs(scan[hit] - exact[hit])) < 0.03
    assert np.all(scan[~hit] == MAX_RANGE)


def test_known_beams_at_the_centre(box):
    sim = Simulation(box, seed=1, start=(5.0, 3.0, 0.0))
    scan = sim.laser_scan()
    assert scan[90] == pytest.approx(10 - 5 - MOUNT_X, abs=0.03)  # straight ahead
    assert scan[0] == pytest.approx(3.0, abs=0.03)  # right
    assert scan[180] == pytest.approx(3.0, abs=0.03)  # left


def test_noise_is_about_five_millimetres_and_quantised(box):
    sim = Simulation(box, seed=5, start=(5.0, 3.0, 0.0))
    exact = box_ranges(5.0, 3.0, 0.0)
    errors = np.concatenate([sim.laser_scan() - exact for _ in range(40)])
    assert abs(errors.mean()) < 0.002
    assert 0.003 < errors.std() < 0.008
    scan = sim.laser_scan().astype(float)
    assert np.allclose(np.round(scan / 0.01) * 0.01, scan, atol=1e-5)


def test_vectorised_caster_agrees_with_pymunk_segment_queries():
    world = load_world("fgh3")
    sim = Simulation(world, seed=1, people=True)
    quiet = Laser(np.random.default_rng(0), dataclasses.replace(SPEC, noise=0.0))
    for route in world.routes.values():
        for x, y in route.waypoints:
            for theta in (0.0, 1.0, 2.5, -2.0):
                sim.teleport(x, y, theta)
                fast = quiet.scan(sim.scene, x, y, theta)
                ref = sim.reference_laser_scan()
                assert np.max(np.abs(fast - ref)) <= 0.0051
