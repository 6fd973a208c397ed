import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ima.errors import ImaError
from sims.world_file import builtin_worlds, load_world, parse_world

GOOD = """\
name: t
walls:
  - points: [[0, 0], [10, 0], [10, 6], [0, 6], [0, 0]]
    material: {material}
  - points: [[5, 0], [5, 2]]
lightings:
  day: {{}}
posts:
  - {{at: [8, 5], radius: {radius}}}
routes:
  r:
    waypoints: {waypoints}
    turns: {turns}
"""


def text(material="painted", radius="0.2", waypoints="[[1, 3], [9, 3]]", turns="[]") -> str:
    return GOOD.format(material=material, radius=radius, waypoints=waypoints, turns=turns)


def error(write_world, body: str) -> ImaError:
    path = write_world(body)
    with pytest.raises(ImaError) as info:
        load_world(path)
    assert str(path) in str(info.value)
    return info.value


def test_a_good_file_loads(write_world):
    world = load_world(write_world(text()))
    route = world.routes["r"]
    assert route.start == (1.0, 3.0, 0.0) and route.target == (9.0, 3.0)
    assert route.length == pytest.approx(8.0) and route.lighting == "day"
    assert world.default_start == route.start


def test_unknown_material_names_line_and_key(write_world):
    err = error(write_world, text(material="marble"))
    assert err.line == 4 and err.key == "walls[0].material"
    assert "marble" in str(err) and "painted" in str(err)  # says what is known


def test_malformed_number_names_line_and_key(write_world):
    err = error(write_world, text(radius="0.2m"))
    assert err.line == 9 and err.key == "posts[0].radius"
    err = error(write_world, text(waypoints="[[1, 3], [9, three]]"))
    assert err.line == 12 and err.key == "routes.r.waypoints[1][1]"


def test_route_through_a_wall_is_named(write_world):
    err = error(write_world, text(waypoints="[[1, 1], [9, 1]]"))
    assert "route 'r'" in str(err) and "passes through" in str(err)
    assert err.line == 12 and err.key == "routes.r.waypoints"


def test_route_too_close_to_a_post(write_world):
    err = error(write_world, text(waypoints="[[1, 3], [8, 3], [8, 4.5]]", turns="[left]"))
    assert "post" in str(err) and "route 'r'" in str(err)


def test_declared_turns_must_match_the_polyline(write_world):
    err = error(write_world, text(waypoints="[[1, 3], [7, 3], [7, 5]]", turns="[right]"))
    assert "['left']" in str(err) and err.key == "routes.r.turns"


def test_unknown_key_and_bad_yaml(write_world):
    err = error(write_world, text().replace("lightings:", "lightning:\n  x: 1\nlightings:"))
    assert err.key == "lightning" and err.line == 6
    err = error(write_world, "name: t\nwalls: [[0, 0]\n")
    assert err.line is not None and "YAML" in str(err)


def test_openings_cut_walls_and_closed_doors_fill_them(write_world):
    body = text().replace(
        "    material: painted\n",
        "    material: painted\n    openings:\n      - {at: 3, width: 1}\n"
        "      - {at: 6, width: 1, closed: true}\n",
    )
    world = load_world(write_world(body))
    bottom = [w for w in world.walls if w.y0 == 0 and w.y1 == 0]
    spans = sorted((w.x0, w.x1, w.material) for w in bottom)
    assert spans == [
        (0.0, 2.5, "painted"),
        (3.5, 5.5, "painted"),
        (5.5, 6.5, "door"),
        (6.5, 10.0, "painted"),
    ]


def test_unknown_builtin_world_lists_the_known_ones():
    with pytest.raises(ImaError, match="fgh3"):
        load_world("fgh9")


@settings(max_examples=60, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    value=st.one_of(
        st.text(max_size=8),
        st.booleans(),
        st.lists(st.integers(), max_size=3),
        st.just(float("nan")),
        st.just(-1.0),
    )
)
def test_any_bad_radius_is_an_ima_error(tmp_path, value):
    body = text(radius=repr(value) if isinstance(value, str) else str(value).lower())
    try:
        parse_world(body, tmp_path / "w.yaml")
    except ImaError as err:
        assert err.file is not None
    else:  # the YAML happened to read as a good radius
        radius = float(load_like(value))
        assert math.isfinite(radius) and radius >= 0.02


def load_like(value):
    import yaml

    return yaml.safe_load(repr(value) if isinstance(value, str) else str(value).lower())


@pytest.mark.parametrize("name", builtin_worlds())
def test_builtin_worlds_load_with_their_lightings(name):
    world = load_world(name)
    assert world.routes and world.lightings
    expected = {
        "fgh3": {"day", "evening", "sunny"},
        "fgh2": {"day", "evening", "sunny"},
        "campus": {"sunny_morning", "sunny_afternoon", "cloudy"},
    }.get(name)
    if expected:
        assert set(world.lightings) == expected
    for route in world.routes.values():
        assert np.allclose(route.waypoints[0], route.start[:2])
        assert 10.0 <= route.length <= 70.0


def test_the_thesis_routes_are_there():
    fgh3 = load_world("fgh3")
    assert {n: r.turns for n, r in fgh3.routes.items()} == {
        "route1": ["left"],
        "route2": ["left"],
        "route3": ["right"],
        "route4": ["right"],
    }
    assert all(10.0 <= r.length <= 20.0 for r in fgh3.routes.values())
    assert load_world("fgh2").routes["route1"].turns == ["left"]
    assert load_world("campus").routes["sidewalk"].turns == ["left", "right", "right", "left"]
    assert load_world("uniqueness").routes["route1"].turns == ["left"]
