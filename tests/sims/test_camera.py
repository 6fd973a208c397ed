import cv2
import numpy as np
import pytest
from sim_worlds import BOX

from sims.simulation import Simulation
from sims.world_file import load_world

FACING_WALL = (8.8, 3.0, 0.0)  # camera 1.0 m from the east wall: it fills the whole view


def hsv(frame: np.ndarray) -> np.ndarray:
    return cv2.cvtColor(frame, cv2.COLOR_RGB2HSV)


def test_frame_shape(box):
    frame = Simulation(box, seed=1).camera_frame()
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8


@pytest.mark.parametrize("colour", [(40, 160, 60), (200, 30, 30), (40, 60, 190)])
def test_hue_of_a_wall_that_fills_the_view(write_world, colour):
    world = load_world(write_world(BOX.format(colour=list(colour))))
    frame = Simulation(world, seed=1, start=FACING_WALL).camera_frame()
    expected = int(hsv(np.array([[colour]], dtype=np.uint8))[0, 0, 0])
    hue = hsv(frame)[10:100, 10:150, 0].astype(int)  # above the baseboard
    diff = (hue - expected + 90) % 180 - 90
    assert np.median(np.abs(diff)) <= 2


def test_lighting_changes_brightness_and_tint(box):
    sim = Simulation(box, seed=1, start=FACING_WALL)
    day = sim.camera_frame().astype(float)
    sim.set_lighting("dim")
    dim = sim.camera_frame().astype(float)
    assert dim.mean() / day.mean() == pytest.approx(0.5, abs=0.05)
    sim.set_lighting("warm")
    warm = sim.camera_frame().astype(float)
    r_over_b = warm[..., 0].mean() / warm[..., 2].mean()
    assert r_over_b > 1.5 * day[..., 0].mean() / day[..., 2].mean()


def test_walls_shrink_with_distance(box):
    sim = Simulation(box, seed=1, start=(8.0, 3.0, 0.0))
    near = (hsv(sim.camera_frame())[:, 80, 1] > 100).sum()  # saturated green wall pixels
    sim.teleport(2.0, 3.0, 0.0)
    far = (hsv(sim.camera_frame())[:, 80, 1] > 100).sum()
    assert near > 2.5 * far > 0


def test_sunlight_through_the_windows_of_341():
    world = load_world("fgh3")
    sim = Simulation(world, seed=1, lighting="day", start=(40.0, 25.0, 1.2), people=False)
    day = sim.camera_frame().astype(float).mean()
    sim.set_lighting("sunny")
    sunny = sim.camera_frame().astype(float).mean()
    sim.set_lighting("evening")
    evening = sim.camera_frame().astype(float).mean()
    assert sunny > 1.2 * day > 1.2 * evening


def test_light_zones_change_exposure():
    world = load_world("uniqueness")
    sim = Simulation(world, seed=1, start=(5.0, 0.0, 0.0), people=False)
    bright = sim.camera_frame().astype(float).mean()
    sim.teleport(9.0, 0.0, 0.0)
    dark = sim.camera_frame().astype(float).mean()
    sim.teleport(7.0, 0.0, 0.0)
    plain = sim.camera_frame().astype(float).mean()
    assert bright > 1.3 * plain > 1.3 * dark


def test_outdoors_has_sky_and_a_sidewalk():
    world = load_world("campus")
    frame = Simulation(world, seed=1, people=False).camera_frame()
    sky = frame[5, 60:100, :].astype(float)  # above Stevenson Center, 22 m ahead
    assert np.all(sky[:, 2] > sky[:, 0] + 30)  # blue above
    walk = hsv(frame[115:116, 70:90])[0, :, 1]
    lawn = hsv(frame[110:115, 0:5]).reshape(-1, 3)
    assert walk.mean() < 70  # grey pavement straight ahead (tinted by the morning sun)
    assert lawn[:, 1].mean() > 100 and 35 < lawn[:, 0].mean() < 60  # green lawn at the side
