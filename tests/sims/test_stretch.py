"""Changed geometry: a world's corridors stretched or shrunk, everything in it moved along."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ima.errors import ImaError
from sims.stretch import Stretch, map_points, parse_stretch, route_stretches, stretched_world
from sims.world_file import load_world


def test_the_map_is_piecewise_affine_with_known_answers():
    s = Stretch("x", 2.0, 6.0, 1.5)
    pts = np.array([[0.0, 1.0], [2.0, 1.0], [4.0, 5.0], [6.0, -1.0], [10.0, 3.0]])
    assert np.allclose(s.map(pts), [[0, 1], [2, 1], [5, 5], [8, -1], [12, 3]])
    shrink = Stretch("y", 0.0, 10.0, 0.5)
    assert np.allclose(
        shrink.map(np.array([[3.0, 4.0, 1.2], [3.0, 12.0, 0.0]])),
        [
            [3.0, 2.0, 1.2],  # a pose keeps its heading
            [3.0, 7.0, 0.0],
        ],
    )


@given(st.floats(0.3, 3.0), st.lists(st.floats(-50, 50), min_size=2, max_size=20))
def test_the_map_keeps_the_order_of_points_along_its_axis(factor, xs):
    s = Stretch("x", -5.0, 5.0, factor)
    u = np.sort(np.asarray(xs))
    moved = s.coordinate(u)
    assert np.all(np.diff(moved) >= -1e-9)
    inside = (u > -5) & (u < 5)
    assert np.allclose(moved[inside], -5 + factor * (u[inside] + 5))


def test_bad_stretches_are_user_errors():
    for text in ("z:0:1:1.2", "x:3:1:1.2", "x:0:1:9", "x:0:1", "x:a:1:1.1"):
        with pytest.raises(ImaError):
            parse_stretch(text)
    assert parse_stretch("y:1.5:8:1.3") == Stretch("y", 1.5, 8.0, 1.3)


@pytest.mark.parametrize("factor", [1.3, 0.75])
def test_route1_legs_change_by_the_factor_and_the_corner_keeps_its_shape(factor, tmp_path):
    base = load_world("fgh3")
    stretches = route_stretches("fgh3", "route1", factor)
    assert [s.axis for s in stretches] == ["x", "y"]
    path = stretched_world("fgh3", stretches, tmp_path)
    w = load_world(path)
    r0, r = base.route("route1"), w.route("route1")
    legs0 = np.linalg.norm(np.diff(r0.waypoints, axis=0), axis=1)
    legs = np.linalg.norm(np.diff(r.waypoints, axis=0), axis=1)
    # each leg less the 1.5 m kept at the corner is scaled by the factor
    assert np.allclose(legs - 1.5, factor * (legs0 - 1.5), atol=1e-6)
    assert r.target == r0.target  # the last leg's end is where the interval starts
    assert r.turns == r0.turns
    # the corridor keeps its width: the north wall and the inner north wall stay 2.4 m apart
    seg = w.segment_array()
    horizontal = seg[np.isclose(seg[:, 1], seg[:, 3])]
    ys = sorted({round(y, 6) for y in horizontal[:, 1]})
    north = max(y for y in ys if y < r.waypoints[0][1] + 2.0)
    inner = max(y for y in ys if y < r.waypoints[0][1])
    assert north - inner == pytest.approx(2.4, abs=1e-6)
    # a door outside the interval keeps its width; everything built loads again
    assert stretched_world("fgh3", stretches, tmp_path) == path  # named by its content


def test_doors_keep_their_place_relative_to_the_walls(tmp_path):
    s = [Stretch("x", 10.0, 20.0, 2.0)]
    w0, w = load_world("fgh3"), load_world(stretched_world("fgh3", s, tmp_path))
    doors0 = sorted(
        (round(x.x0, 3), round(x.x1, 3)) for x in w0.walls if x.label == "door" and x.y0 == -1.2
    )
    doors = sorted(
        (round(x.x0, 3), round(x.x1, 3)) for x in w.walls if x.label == "door" and x.y0 == -1.2
    )
    # the south wall's closed doors at x 8 (before), 20 (at the end) and 32 (beyond)
    expect = map_points(np.array([[a, 0.0] for d in doors0 for a in d]), s)[:, 0]
    assert np.allclose(np.array(doors).ravel(), np.sort(expect).reshape(-1, 2).ravel(), atol=1e-6)
    widths0 = [b - a for a, b in doors0]
    widths = [b - a for a, b in doors]
    assert widths[0] == pytest.approx(widths0[0]) and widths[-1] == pytest.approx(widths0[-1])


def test_every_built_in_route_can_be_stretched_and_shrunk(tmp_path):
    for world, route in [("fgh3", "route3"), ("fgh2", "route1"), ("campus", "sidewalk")]:
        for factor in (1.3, 0.75):
            w = load_world(stretched_world(world, route_stretches(world, route, factor), tmp_path))
            r0 = load_world(world).route(route)
            assert w.route(route).length != pytest.approx(r0.length)
            assert (w.route(route).length > r0.length) == (factor > 1)
