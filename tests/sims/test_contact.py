import numpy as np
import pytest

from ima.robot import load_robot
from sims.simulation import Simulation

SCOOTER = load_robot("scooter")
LENGTH = SCOOTER.base.footprint.length
MOUNT_X = SCOOTER.sensors.laser.mount.x


def test_driven_into_a_wall_the_robot_is_stopped_and_the_collision_recorded(box):
    sim = Simulation(box, seed=1, start=(7.0, 3.0, 0.0))
    contact_seen = False
    for _ in range(300):  # 10 s at full speed: far more than the 2.5 m to the wall
        readings = sim.step(0.5, 0.0)
        contact_seen |= bool(readings.get("contact", False))
    front = sim.pose[0] + LENGTH / 2
    assert front == pytest.approx(10.0, abs=0.03)
    assert abs(sim.twist[0]) < 0.05
    assert contact_seen
    assert len(sim.collisions) >= 1
    first = sim.collisions[0]
    assert first.other == "wall"
    assert first.x == pytest.approx(10.0, abs=0.05)
    assert first.time == pytest.approx((10.0 - 0.5 - 7.0) / 0.5, abs=0.2)


def test_commands_are_clamped_to_scooters_limits(box):
    sim = Simulation(box, seed=1, start=(2.0, 3.0, 0.0))
    sim.step(3.0, 0.0)
    assert sim.twist[0] == pytest.approx(SCOOTER.base.max_v, rel=1e-6)
    sim.step(0.0, -9.0)
    assert sim.twist[1] == pytest.approx(-SCOOTER.base.max_omega, rel=1e-3)


def test_a_box_stops_the_robot(box):
    sim = Simulation(box, seed=1, start=(2.0, 3.0, 0.0))
    sim.add_box(5.0, 3.0, 0.6, 1.5)
    for _ in range(200):
        sim.step(0.5, 0.0)
    assert sim.pose[0] + LENGTH / 2 == pytest.approx(4.7, abs=0.03)
    assert sim.collisions[0].other == "box:0"
    assert sim.laser_scan()[90] == pytest.approx(LENGTH / 2 - MOUNT_X, abs=0.02)  # seen too


def test_a_person_walking_into_the_robot_is_a_collision(box):
    sim = Simulation(box, seed=1, start=(5.0, 3.0, 0.0))
    sim.add_person(np.array([[5.0, 0.8], [5.0, 5.2]]), speed=1.0)
    for _ in range(90):
        sim.step(0.0, 0.0)
    assert [c.other for c in sim.collisions][:1] == ["person:0"]


def test_people_walk_there_and_back(box):
    sim = Simulation(box, seed=1, start=(8.0, 5.0, 0.0))
    sim.add_person(np.array([[1.0, 1.0], [4.0, 1.0]]), speed=1.0)
    for _ in range(60):  # 2 s
        sim.step(0.0, 0.0)
    assert sim.walkers[0].circle[0] == pytest.approx(3.0, abs=0.05)
    for _ in range(60):  # 2 more: to the end (1 s) and 1 m back
        sim.step(0.0, 0.0)
    assert sim.walkers[0].circle[0] == pytest.approx(3.0, abs=0.05)
    assert sim.walkers[0].direction < 0
