import math

import numpy as np
import pytest

from sims.sensors.compass import Compass, deflection, true_heading_deg
from sims.sensors.dmu import Dmu
from sims.sensors.odometry import Odometry
from sims.simulation import Simulation
from sims.world import Anomaly

DT = 1 / 30


def odometry_error(seed: int, metres: float, slip: float = 0.0) -> float:
    """Position error after driving ``metres`` straight at 0.5 m/s."""
    odo = Odometry(np.random.default_rng(seed), slip=slip)
    ds = 0.5 * DT
    for _ in range(round(metres / ds)):
        odo.advance(ds, 0.0, DT)
    return math.hypot(odo.x - metres, odo.y)


def test_odometry_drift_grows_with_distance():
    short = np.mean([odometry_error(s, 5.0) for s in range(30)])
    long = np.mean([odometry_error(s, 40.0) for s in range(30)])
    assert short < 0.2  # accurate over short distances
    assert long > 4 * short


def test_slip_makes_odometry_over_read():
    clean = np.mean([odometry_error(s, 20.0) for s in range(20)])
    slipping = np.mean([odometry_error(s, 20.0, slip=0.2) for s in range(20)])
    assert slipping > 3 * clean
    odo = Odometry(np.random.default_rng(0), slip=0.2, scale_sd=0.0, walk=0.0, turn_walk=0.0)
    for _ in range(600):
        odo.advance(0.5 * DT, 0.0, DT)
    assert odo.x == pytest.approx(10.0 / 0.8, rel=1e-9)


def test_odometry_follows_the_robot_in_the_simulator(box):
    sim = Simulation(box, seed=4, start=(2.0, 3.0, 0.0))
    for _ in range(150):
        sim.step(0.4, 0.0)
    x, y, _, v, _ = sim.odometry.reading()
    assert x == pytest.approx(2.0, abs=0.08) and abs(y) < 0.05
    assert v == pytest.approx(0.4, rel=0.05)


def test_dmu_heading_tracks_true_heading_unwrapped(box):
    sim = Simulation(box, seed=6, start=(5.0, 3.0, 0.0))
    for _ in range(int(8 / DT)):  # 8 s at 1 rad/s: more than a full turn
        sim.step(0.0, 1.0)
    dmu = sim.dmu.reading()
    assert dmu.shape == (15,)
    turned = 8.0
    assert dmu[11] == pytest.approx(turned, abs=0.02)  # yaw, radians, not wrapped
    assert dmu[14] == pytest.approx(1.0, abs=0.02)  # yaw rate
    assert abs(sim.pose[2] - (turned - 2 * math.pi * round(turned / (2 * math.pi)))) < 0.01


def test_dmu_gyro_bias_drifts_without_bound():
    drifts = []
    for seed in range(10):
        dmu = Dmu(np.random.default_rng(seed))
        for _ in range(int(600 / DT)):
            dmu.advance(0.0, 0.0, DT)
        drifts.append(abs(dmu.yaw))
    assert 0.01 < np.median(drifts) < 1.0  # stationary for ten minutes, yet it turned


def test_dmu_displacement_follows_straight_motion(box):
    sim = Simulation(box, seed=7, start=(2.0, 3.0, 0.0))
    for _ in range(180):
        sim.step(0.5, 0.0)
    d = sim.dmu.reading()
    assert d[0] == pytest.approx(3.0, abs=0.05) and abs(d[1]) < 0.05
    assert d[3] == pytest.approx(0.5, abs=0.01)


@pytest.mark.parametrize(
    ("theta", "heading"),
    [
        (0.0, 90.0),
        (math.pi / 2, 0.0),
        (math.pi, 270.0),
        (-math.pi / 2, 180.0),
        (math.radians(100), 350.0),
    ],
)
def test_compass_reads_clockwise_from_north(theta, heading):
    assert true_heading_deg(theta) == pytest.approx(heading)
    compass = Compass(np.random.default_rng(0), [])
    readings = [compass.reading(0.0, 0.0, theta) for _ in range(50)]
    assert all(0.0 <= r < 360.0 for r in readings)
    err = [(r - heading + 180) % 360 - 180 for r in readings]
    assert max(abs(e) for e in err) < 1.5


def test_magnetic_anomaly_bends_the_compass_repeatably():
    anomaly = Anomaly(3.0, 0.0, 2.0, math.radians(40.0))
    assert math.degrees(deflection([anomaly], 3.0, 0.0)) == pytest.approx(40.0)
    assert deflection([anomaly], 5.5, 0.0) == 0.0
    runs = [Compass(np.random.default_rng(s), [anomaly]).reading(3.0, 0.0, 0.0) for s in range(5)]
    assert np.ptp(runs) < 3.0
    assert np.mean(runs) == pytest.approx(130.0, abs=1.5)


def test_compass_in_the_simulator_sees_the_elevator_anomaly():
    from sims.world_file import load_world

    world = load_world("fgh3")
    sim = Simulation(world, seed=1, start=(0.0, 18.0, math.pi / 2))
    near = sim.compass.reading(*sim.base.pose)
    sim.teleport(20.0, 0.0, math.pi / 2)
    far = sim.compass.reading(*sim.base.pose)
    assert abs((far + 180) % 360 - 180) < 1.5  # facing north, undisturbed
    assert near == pytest.approx(55.0 * (1 - (2.6 / 5.0) ** 2) ** 2, abs=1.5)
