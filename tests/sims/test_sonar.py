import math

import numpy as np
import pytest

from ima.robot import load_robot
from sims.sensors.raycast import Scene
from sims.sensors.sonar import Sonar
from sims.simulation import Simulation

SPEC = load_robot("scooter").sensors.sonar
SONAR_ANGLES, MAX_RANGE = SPEC.angles, SPEC.range_max
SONAR_X, SONAR_Y = SPEC.origins[:, 0], SPEC.origins[:, 1]


def test_layout_is_scooters():
    assert SONAR_ANGLES.shape == (17,)
    front = np.degrees(SONAR_ANGLES[:13])
    assert np.all(np.diff(front) > 0) and front[0] < -60 and front[-1] > 60
    assert np.degrees(SONAR_ANGLES[13]) == 90 and np.degrees(SONAR_ANGLES[16]) == -90
    assert np.all(np.abs(np.degrees(SONAR_ANGLES[14:16])) > 150)  # the two at the back


def test_ranges_in_the_box(box):
    sim = Simulation(box, seed=2, start=(5.0, 3.0, 0.0))
    sim.sonar.crosstalk = 0.0
    sweep = sim.sonar_sweep()
    assert sweep.shape == (17,) and sweep.dtype == np.float32
    assert sweep[6] == pytest.approx(10 - 5 - SONAR_X[6], rel=0.015)  # straight ahead
    assert sweep[13] == pytest.approx(6 - 3 - SONAR_Y[13], rel=0.015)  # left side
    assert sweep[16] == pytest.approx(3 + SONAR_Y[16], rel=0.015)  # right side
    assert sweep[14] == pytest.approx(5 - 0.5, rel=0.03)  # back, 15 deg off the normal


def wall_below(y: float) -> tuple[Scene, float]:
    """One long wall along y = 0, the robot at height y facing +x (parallel to it)."""
    return Scene(np.array([[-50.0, 0.0, 50.0, 0.0]])), y


def test_grazing_incidence_misses():
    scene, y = wall_below(0.8)
    # Transducer 5 looks 12 deg right of the wall's direction: every ray of its cone meets the
    # wall at more than 60 deg from its normal, so no echo comes back.
    centre = (y + SONAR_Y[5]) / math.sin(-SONAR_ANGLES[5])
    assert centre < MAX_RANGE
    quiet = Sonar(np.random.default_rng(1), SPEC, crosstalk=0.0, multipath=0.0)
    assert quiet.sweep(scene, 0.0, y, 0.0)[5] == MAX_RANGE
    bouncy = Sonar(np.random.default_rng(1), SPEC, crosstalk=0.0, multipath=1.0)
    reading = bouncy.sweep(scene, 0.0, y, 0.0)[5]
    assert 1.5 * centre * 0.99 <= reading <= MAX_RANGE
    # Transducer 1 (-60 deg) meets the same wall near its normal and reads it.
    near = (y + SONAR_Y[1]) / math.sin(-SONAR_ANGLES[1])
    assert quiet.sweep(scene, 0.0, y, 0.0)[1] <= near * 1.02


def test_crosstalk_reads_short_at_its_rate(box):
    scene = Scene(np.array([[0, 0, 10, 0], [10, 0, 10, 6], [10, 6, 0, 6], [0, 6, 0, 0]], float))
    clean = Sonar(np.random.default_rng(3), SPEC, crosstalk=0.0).sweep(scene, 5.0, 3.0, 0.0)
    noisy = Sonar(np.random.default_rng(4), SPEC, crosstalk=0.2)
    sweeps = np.array([noisy.sweep(scene, 5.0, 3.0, 0.0) for _ in range(300)])
    short = sweeps < clean[None, :] * 0.97
    assert 0.15 < short.mean() < 0.25
    quiet = Sonar(np.random.default_rng(4), SPEC, crosstalk=0.0)
    assert not np.any(
        np.array([quiet.sweep(scene, 5.0, 3.0, 0.0) for _ in range(50)]) < clean * 0.97
    )
