import itertools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ima.errors import ImaError
from sims.world_file import ROUTE_CLEARANCE, WORLDS_DIR, builtin_worlds, load_world, parse_world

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
        assert 5.0 <= route.length <= 70.0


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


def _clearance(world, points: np.ndarray) -> np.ndarray:
    """Distance from each point (N, 2) to the nearest wall, box side or post surface."""
    seg = np.array([[w.x0, w.y0, w.x1, w.y1] for w in world.walls])
    a, d = seg[:, :2], seg[:, 2:] - seg[:, :2]
    rel = points[:, None, :] - a[None]
    t = np.clip((rel * d).sum(-1) / (d * d).sum(-1), 0.0, 1.0)
    gaps = np.linalg.norm(rel - t[..., None] * d, axis=-1).min(axis=1)
    for p in world.posts:
        gaps = np.minimum(gaps, np.hypot(*(points - [p.x, p.y]).T) - p.radius)
    return gaps


def _dense(waypoints: np.ndarray, step: float = 0.05) -> np.ndarray:
    out = [
        np.linspace(p, q, max(2, int(np.hypot(*(q - p)) / step) + 1))
        for p, q in itertools.pairwise(waypoints)
    ]
    return np.concatenate(out)


@pytest.mark.parametrize("name", builtin_worlds())
def test_every_route_names_places_that_exist_and_keeps_clear_of_walls(name):
    import yaml

    doc = yaml.safe_load((WORLDS_DIR / f"{name}.yaml").read_text())
    world = load_world(name)
    places = doc.get("places") or {}
    for rname, route in doc["routes"].items():
        for w in route["waypoints"]:
            if isinstance(w, str):
                assert w in places, f"{name}/{rname}: no place {w}"
        loaded = world.routes[rname].waypoints
        named = [places[w] if isinstance(w, str) else w for w in route["waypoints"]]
        assert np.allclose(loaded, named)
        gaps = _clearance(world, _dense(loaded))
        assert gaps.min() >= ROUTE_CLEARANCE, f"{name}/{rname}: {gaps.min():.2f} m from a wall"


def test_the_routes_unlike_the_corridor_corners_have_their_shapes():
    def route(world, name):
        return load_world(world).routes[name]

    three = route("threeturn", "three_turns")
    assert three.turns == ["right", "left", "right"]
    widths = 2 * _clearance(load_world("threeturn"), _dense(three.waypoints))
    assert widths.min() >= 1.75 and widths.max() <= 3.25  # corridors 1.8-3.2 m
    doors = [w for w in load_world("threeturn").walls if w.label == "door"]
    assert len(doors) >= 6

    u = route("deadend", "u_turn")
    legs = np.diff(u.waypoints, axis=0)
    assert u.turns == ["left", "left"]
    assert np.dot(legs[0], legs[-1]) / np.linalg.norm(legs[0]) / np.linalg.norm(legs[-1]) < -0.99
    assert np.linalg.norm(legs[1]) == pytest.approx(2.0)  # the two halves of a 4 m corridor
    assert u.checkpoint == pytest.approx((14.0, -1.0))  # driving out is part of arriving

    panel = load_world("panel")
    hall = panel.routes["into_hall"]
    assert hall.turns == ["left"]
    blue = [w for w in panel.walls if w.material == "blue_panel"]
    assert blue and all(abs((w.x0 + w.x1) / 2 - hall.waypoints[1][0]) < 1.0 for w in blue)
    side = panel.places["side_corridor"]
    assert 0 < side[0] < hall.waypoints[1][0] - 4.0  # the side corridor comes first, on the left

    park = load_world("park")
    path = park.routes["hedge_path"]
    assert not park.indoor and path.turns == ["right", "left"]
    assert any(w.label.startswith("hedge") for w in park.walls) and park.light_zones

    def cross(u, w):
        return u[0] * w[1] - u[1] * w[0]

    crossing = 0
    for person in park.people:  # every walker's footpath crosses the route
        p, q = person.path[0], person.path[-1]
        crossing += any(
            np.sign(cross(q - p, a - p)) != np.sign(cross(q - p, b - p))
            and np.sign(cross(b - a, p - a)) != np.sign(cross(b - a, q - a))
            for a, b in zip(path.waypoints[:-1], path.waypoints[1:], strict=True)
        )
    assert crossing == len(park.people) == 3

    maze = route("maze", "left_right")
    assert maze.turns == ["left", "right"] and maze.length == pytest.approx(7.5)
    assert _clearance(load_world("maze"), _dense(maze.waypoints)).min() == pytest.approx(0.5)

    loop = route("loop", "round_the_block")
    assert loop.turns == ["left"] * 4
    assert loop.target == pytest.approx(loop.start[:2])  # ends where it started
    assert loop.checkpoint is not None
    assert np.hypot(*(np.array(loop.checkpoint) - loop.target)) > 8.0
    assert route("fgh3", "route1").checkpoint is None  # a route that goes somewhere has none
