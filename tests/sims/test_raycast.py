import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from ima.robot import load_robot
from sims.sensors.raycast import Scene
from sims.world_file import load_world

HFOV = math.radians(load_robot("scooter").sensors.camera.hfov_deg)

FGH3 = Scene(load_world("fgh3").segment_array(), np.array([[20.0, 0.0, 0.25]]))


@settings(max_examples=40, deadline=None)
@given(x=st.floats(-6, 47), y=st.floats(-1, 26), theta=st.floats(-math.pi, math.pi))
def test_culling_never_changes_what_a_ray_hits(x, y, theta):
    ang = theta + np.linspace(-HFOV / 2, HFOV / 2, 160)
    dx, dy = np.cos(ang), np.sin(ang)
    forward = (math.cos(theta), math.sin(theta))
    all_d, all_i = FGH3.cast(x, y, dx, dy, 60.0, reach=math.inf)
    wedge_d, wedge_i = FGH3.cast(x, y, dx, dy, 60.0, reach=math.inf, forward=forward, fov=HFOV)
    grid_d, _ = FGH3.cast(x, y, dx, dy, 8.0)
    assert np.array_equal(all_d, wedge_d) and np.array_equal(all_i, wedge_i)
    assert np.array_equal(np.minimum(all_d, 8.0), grid_d)


def test_a_ray_meets_a_segment_and_a_circle_where_it_should():
    scene = Scene(np.array([[5.0, -1.0, 5.0, 1.0]]), np.array([[2.0, 3.0, 0.5]]))
    d, i = scene.cast(0.0, 0.0, np.array([1.0, 0.0, -1.0]), np.array([0.0, 1.0, 0.0]), 8.0)
    assert d[0] == 5.0 and i[0] == 0
    assert d[1] == 8.0 and i[1] == -1  # the circle at (2, 3) is off this ray
    d, i = scene.cast(2.0, 0.0, np.array([0.0]), np.array([1.0]), 8.0)
    assert d[0] == 2.5 and i[0] == 1  # the circle is index n_segments + 0
    n = scene.normals(i, np.array([2.0]), np.array([2.5]))
    assert np.allclose(n, [[0.0, -1.0]])
