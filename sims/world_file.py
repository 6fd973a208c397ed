"""Reading a world file, checked key by key against what a world may hold.

Any mistake (an unknown key or material, a malformed number, a route through a wall or too
close to one, turns that do not match the waypoints) is reported as ``file:line, key
'routes.route1.waypoints'`` with what to do (see :mod:`ima.config.marked`).
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path
from typing import Any

import numpy as np

from ima.config.marked import MarkedDict, Reader, load_marked
from ima.errors import ImaError
from sims.lighting import Lighting, LightZone
from sims.world import MATERIALS, Anomaly, GroundArea, PersonSpec, Post, Route, Wall, World

WORLDS_DIR = Path(__file__).with_name("worlds")

ROUTE_CLEARANCE = 0.45  # m from a route's centre line to anything solid (half the robot + margin)
TURN_ANGLE = math.radians(20.0)  # a bend sharper than this is a turn


_TOP = {
    "name",
    "description",
    "indoor",
    "wall_height",
    "floor_colour",
    "ceiling_colour",
    "start",
    "lighting",
    "walls",
    "windows",
    "posts",
    "boxes",
    "anomalies",
    "lightings",
    "light_zones",
    "people",
    "places",
    "routes",
    "ground",
}


def parse_world(text: str, file: Path) -> World:
    """Build a :class:`World` from the text of a world file."""
    doc = load_marked(text, file)
    r = Reader(file)
    doc = r.mapping(doc, "", 1, _TOP)
    height = r.number(doc, "wall_height", "wall_height", 2.7, lo=0.1)
    places = {}
    for name, (v, ln) in _entries(r, doc, "places").items():
        x, y = r.vector(v, ln, f"places.{name}", 2)
        places[name] = (x, y)
    walls = _walls(r, doc, "walls", "painted", height) + _walls(r, doc, "windows", "glass", height)
    posts = [_post(r, v, ln, k) for v, ln, k in r.items(doc.get("posts"), "posts", doc.line)]
    for v, ln, k in r.items(doc.get("boxes"), "boxes", doc.line):
        walls += _box(r, v, ln, k)
    lightings = {
        name: _lighting(r, name, v, ln) for name, (v, ln) in _entries(r, doc, "lightings").items()
    }
    if not lightings:
        raise r.fail("a world needs at least one lighting condition", doc.line, "lightings")
    default_lighting = r.text(doc, "lighting", "lighting", next(iter(lightings)))
    if default_lighting not in lightings:
        raise r.fail(f"unknown lighting '{default_lighting}'", doc.lines["lighting"], "lighting")
    world = World(
        name=r.text(doc, "name", "name"),
        file=str(file),
        indoor=r.flag(doc, "indoor", "indoor", True),
        walls=walls,
        posts=posts,
        anomalies=[
            _anomaly(r, v, ln, k)
            for v, ln, k in r.items(doc.get("anomalies"), "anomalies", doc.line)
        ],
        lightings=lightings,
        light_zones=[
            _zone(r, v, ln, k)
            for v, ln, k in r.items(doc.get("light_zones"), "light_zones", doc.line)
        ],
        people=[
            _person(r, v, ln, k) for v, ln, k in r.items(doc.get("people"), "people", doc.line)
        ],
        places=places,
        routes={},
        default_start=(0.0, 0.0, 0.0),
        default_lighting=default_lighting,
        floor_colour=r.colour(doc, "floor_colour", "floor_colour", (120, 112, 104)),
        ceiling_colour=r.colour(doc, "ceiling_colour", "ceiling_colour", (226, 226, 220)),
        description=r.text(doc, "description", "description", ""),
    )
    if "ground" in doc:
        world.ground_areas = _ground(r, doc["ground"], doc.lines["ground"])
    for name, (v, ln) in _entries(r, doc, "routes").items():
        world.routes[name] = _route(r, world, name, v, ln)
    world.default_start = _start(r, doc, world)
    return world


def _entries(r: Reader, doc: MarkedDict, key: str) -> dict[str, tuple[Any, int]]:
    value = doc.get(key)
    if value is None:
        return {}
    if not isinstance(value, MarkedDict):
        raise r.fail("expected a mapping of names", doc.lines[key], key)
    return {str(k): (v, value.lines[k]) for k, v in value.items()}


def _walls(r: Reader, doc: MarkedDict, key: str, material: str, height: float) -> list[Wall]:
    out: list[Wall] = []
    for v, ln, k in r.items(doc.get(key), key, doc.line):
        d = r.mapping(v, k, ln, {"points", "material", "colour", "height", "openings", "label"})
        mat = _material(r, d, "material", k, material)
        colour = r.colour(d, "colour", k, MATERIALS[mat].colour)
        h = r.number(d, "height", k, height, lo=0.05)
        label = r.text(d, "label", k, "window" if mat == "glass" else "wall")
        pts = r.points(d.get("points"), d.lines.get("points", d.line), f"{k}.points")
        for p, q, closed in _cut(r, pts, d, k):
            m = closed or mat
            c = colour if closed is None else MATERIALS[m].colour
            out.append(
                Wall(
                    p[0],
                    p[1],
                    q[0],
                    q[1],
                    m,
                    c,
                    h,
                    label if closed is None else "door",
                    d.lines.get("points", ln),
                )
            )
    return out


def _cut(r: Reader, pts: np.ndarray, d: MarkedDict, key: str) -> list[tuple[Any, Any, str | None]]:
    """Pieces of a polyline with its openings removed (or filled by a closed door)."""
    legs = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    if np.any(legs <= 0):
        raise r.fail("two consecutive points coincide", d.lines.get("points"), f"{key}.points")
    cum = np.concatenate([[0.0], np.cumsum(legs)])
    total = float(cum[-1])
    spans: list[tuple[float, float, str | None, bool]] = []
    for v, ln, k in r.items(d.get("openings"), f"{key}.openings", d.line):
        o = r.mapping(v, k, ln, {"at", "width", "closed", "material"})
        at = r.number(o, "at", k, lo=0.0, hi=total)
        w = r.number(o, "width", k, 1.0, lo=0.1)
        closed = r.flag(o, "closed", k, False)
        mat = _material(r, o, "material", k, "door") if closed else None
        a, b = at - w / 2, at + w / 2
        if a < 0 or b > total:
            raise r.fail(
                f"opening [{a:.2f}, {b:.2f}] m runs off the wall (length {total:.2f})", ln, k
            )
        if spans and a < spans[-1][1]:
            raise r.fail("openings overlap or are not in order along the wall", ln, k)
        spans.append((a, b, mat, closed))
    ranges: list[tuple[float, float, str | None]] = []
    s = 0.0
    for a, b, mat, closed in spans:
        ranges.append((s, a, None))
        if closed:
            ranges.append((a, b, mat))
        s = b
    ranges.append((s, total, None))

    def at(t: float) -> np.ndarray:
        i = min(int(np.searchsorted(cum, t, side="right")) - 1, len(legs) - 1)
        return pts[i] + (pts[i + 1] - pts[i]) * ((t - cum[i]) / legs[i])

    pieces = []
    for a, b, mat in ranges:
        if b - a < 1e-6:
            continue
        cuts = [a, *[c for c in cum if a < c < b], b]
        for t0, t1 in itertools.pairwise(cuts):
            pieces.append((at(t0), at(t1), mat))
    return pieces


def _post(r: Reader, v: Any, ln: int, k: str) -> Post:
    d = r.mapping(v, k, ln, {"at", "radius", "material", "colour", "height", "label"})
    x, y = r.vector(d.get("at"), d.lines.get("at", ln), f"{k}.at", 2)
    mat = _material(r, d, "material", k, "bark")
    return Post(
        x,
        y,
        r.number(d, "radius", k, 0.2, lo=0.02),
        mat,
        r.colour(d, "colour", k, MATERIALS[mat].colour),
        r.number(d, "height", k, 4.0, lo=0.05),
        r.text(d, "label", k, "post"),
    )


def _box(r: Reader, v: Any, ln: int, k: str) -> list[Wall]:
    d = r.mapping(v, k, ln, {"at", "size", "angle_deg", "material", "colour", "height", "label"})
    x, y = r.vector(d.get("at"), d.lines.get("at", ln), f"{k}.at", 2)
    w, h = r.vector(d.get("size"), d.lines.get("size", ln), f"{k}.size", 2)
    mat = _material(r, d, "material", k, "wood")
    colour = r.colour(d, "colour", k, MATERIALS[mat].colour)
    corners = box_corners(x, y, w, h, math.radians(r.number(d, "angle_deg", k, 0.0)))
    height = r.number(d, "height", k, 0.8, lo=0.05)
    label = r.text(d, "label", k, "box")
    return [
        Wall(*corners[i], *corners[(i + 1) % 4], mat, colour, height, label, ln) for i in range(4)
    ]


def box_corners(x: float, y: float, width: float, height: float, angle: float) -> np.ndarray:
    """Corners (4, 2) of a ``width`` (along its x) by ``height`` box centred at (x, y)."""
    c, s = math.cos(angle), math.sin(angle)
    half = np.array([[-width, -height], [width, -height], [width, height], [-width, height]]) / 2
    return half @ np.array([[c, s], [-s, c]]) + np.array([x, y])


def _anomaly(r: Reader, v: Any, ln: int, k: str) -> Anomaly:
    d = r.mapping(v, k, ln, {"at", "radius", "deflection_deg"})
    x, y = r.vector(d.get("at"), d.lines.get("at", ln), f"{k}.at", 2)
    return Anomaly(
        x,
        y,
        r.number(d, "radius", k, lo=0.1),
        math.radians(r.number(d, "deflection_deg", k, lo=-180, hi=180)),
    )


def _lighting(r: Reader, name: str, v: Any, ln: int) -> Lighting:
    k = f"lightings.{name}"
    d = r.mapping(
        v,
        k,
        ln,
        {"tint", "brightness", "glare", "sunlight", "sun_azimuth_deg", "sun_elevation_deg", "sky"},
    )
    tint = tuple(r.vector(d["tint"], d.lines["tint"], f"{k}.tint", 3)) if "tint" in d else (1, 1, 1)
    sky = r.colour(d, "sky", k, (140, 180, 230))
    return Lighting(
        name=name,
        tint=(float(tint[0]), float(tint[1]), float(tint[2])),
        brightness=r.number(d, "brightness", k, 1.0, lo=0.0, hi=4.0),
        glare=r.number(d, "glare", k, 0.0, lo=0.0, hi=1.0),
        sunlight=r.number(d, "sunlight", k, 0.3, lo=0.0, hi=1.0),
        sun_azimuth=math.radians(r.number(d, "sun_azimuth_deg", k, 0.0)),
        sun_elevation=math.radians(r.number(d, "sun_elevation_deg", k, 30.0, lo=0.0, hi=90.0)),
        sky=(float(sky[0]), float(sky[1]), float(sky[2])),
    )


def _zone(r: Reader, v: Any, ln: int, k: str) -> LightZone:
    d = r.mapping(v, k, ln, {"rect", "brightness"})
    x0, y0, x1, y1 = r.vector(d.get("rect"), d.lines.get("rect", ln), f"{k}.rect", 4)
    if x1 <= x0 or y1 <= y0:
        raise r.fail("rect must be [x0, y0, x1, y1] with x1 > x0 and y1 > y0", ln, f"{k}.rect")
    return LightZone(x0, y0, x1, y1, r.number(d, "brightness", k, lo=0.0, hi=4.0))


def _person(r: Reader, v: Any, ln: int, k: str) -> PersonSpec:
    d = r.mapping(v, k, ln, {"path", "speed", "loop", "radius", "colour"})
    path = r.points(d.get("path"), d.lines.get("path", ln), f"{k}.path")
    return PersonSpec(
        path,
        r.number(d, "speed", k, 1.0, lo=0.0, hi=3.0),
        r.flag(d, "loop", k, True),
        r.number(d, "radius", k, 0.25, lo=0.1),
        r.colour(d, "colour", k, (60, 80, 120)),
    )


def _ground(r: Reader, v: Any, ln: int) -> list[GroundArea]:
    d = r.mapping(v, "ground", ln, {"areas"})
    out = []
    for a, aln, k in r.items(d.get("areas"), "ground.areas", ln):
        ad = r.mapping(a, k, aln, {"polygon", "colour"})
        poly = r.points(ad.get("polygon"), ad.lines.get("polygon", aln), f"{k}.polygon", 3)
        out.append(GroundArea(poly, r.colour(ad, "colour", k, (90, 140, 60))))
    return out


def _route(r: Reader, world: World, name: str, v: Any, ln: int) -> Route:
    k = f"routes.{name}"
    d = r.mapping(v, k, ln, {"waypoints", "turns", "lighting", "heading_deg", "description"})
    wline = d.lines.get("waypoints", ln)
    pts = r.points(d.get("waypoints"), wline, f"{k}.waypoints", places=world.places)
    declared = [t for t, _, _ in r.items(d.get("turns"), f"{k}.turns", ln)]
    for t, tl, tk in r.items(d.get("turns"), f"{k}.turns", ln):
        if t not in ("left", "right"):
            raise r.fail(f"a turn is 'left' or 'right', not {t!r}", tl, tk)
    found = route_turns(pts)
    if declared != found:
        raise r.fail(
            f"route '{name}' declares turns {declared} but its waypoints turn {found}",
            d.lines.get("turns", ln),
            f"{k}.turns",
        )
    lighting = r.text(d, "lighting", k, world.default_lighting)
    if lighting not in world.lightings:
        raise r.fail(
            f"unknown lighting '{lighting}'",
            d.lines["lighting"],
            f"{k}.lighting",
            hint=f"known lightings: {', '.join(world.lightings)}",
        )
    dx, dy = pts[1] - pts[0]
    heading = (
        math.radians(r.number(d, "heading_deg", k)) if "heading_deg" in d else math.atan2(dy, dx)
    )
    _check_clear(r, world, name, pts, wline, f"{k}.waypoints")
    return Route(
        name,
        (float(pts[0, 0]), float(pts[0, 1]), heading),
        pts,
        (float(pts[-1, 0]), float(pts[-1, 1])),
        found,
        lighting,
        r.text(d, "description", k, ""),
        ln,
    )


def route_turns(pts: np.ndarray) -> list[str]:
    """'left' / 'right' for every bend of the polyline sharper than :data:`TURN_ANGLE`."""
    legs = np.diff(pts, axis=0)
    turns = []
    for a, b in itertools.pairwise(legs):
        angle = math.atan2(a[0] * b[1] - a[1] * b[0], a[0] * b[0] + a[1] * b[1])
        if abs(angle) > TURN_ANGLE:
            turns.append("left" if angle > 0 else "right")
    return turns


def _check_clear(r: Reader, world: World, name: str, pts: np.ndarray, line: int, key: str) -> None:
    seg = world.segment_array()
    for i, (p, q) in enumerate(itertools.pairwise(pts)):
        gaps = segment_distances(p, q, seg)
        j = int(np.argmin(gaps)) if len(gaps) else -1
        if j >= 0 and gaps[j] < ROUTE_CLEARANCE:
            w = world.walls[j]
            what = "passes through" if gaps[j] == 0 else f"passes {gaps[j]:.2f} m from"
            raise r.fail(
                f"route '{name}' leg {i} {what} a {w.material} {w.label} "
                f"(line {w.line}), needs {ROUTE_CLEARANCE} m clearance",
                line,
                key,
            )
        for post in world.posts:
            gap = (
                float(
                    segment_distances(
                        np.array([post.x, post.y]), np.array([post.x, post.y]), np.array([[*p, *q]])
                    )[0]
                )
                - post.radius
            )
            if gap < ROUTE_CLEARANCE:
                raise r.fail(
                    f"route '{name}' leg {i} passes {max(gap, 0):.2f} m from the "
                    f"{post.label} at ({post.x}, {post.y})",
                    line,
                    key,
                )


def segment_distances(p: np.ndarray, q: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """Distance from segment ``p``-``q`` to each of ``seg`` (N, 4); 0 where they cross."""
    a, b = seg[:, :2], seg[:, 2:]

    def point_to(pt: np.ndarray, s0: np.ndarray, s1: np.ndarray) -> np.ndarray:
        d = s1 - s0
        dd = np.maximum(np.einsum("ij,ij->i", d, d), 1e-18)
        t = np.clip(np.einsum("ij,ij->i", pt - s0, d) / dd, 0.0, 1.0)
        return np.linalg.norm(s0 + d * t[:, None] - pt, axis=1)

    pp, qq = np.broadcast_to(p, a.shape), np.broadcast_to(q, a.shape)
    dist = np.minimum.reduce(
        [point_to(p, a, b), point_to(q, a, b), point_to(a, pp, qq), point_to(b, pp, qq)]
    )
    d1, d2 = _cross(b - a, pp - a), _cross(b - a, qq - a)
    d3, d4 = _cross(qq - pp, a - pp), _cross(qq - pp, b - pp)
    crosses = (d1 * d2 < 0) & (d3 * d4 < 0)
    return np.where(crosses, 0.0, dist)


def _cross(u: np.ndarray, w: np.ndarray) -> np.ndarray:
    return u[..., 0] * w[..., 1] - u[..., 1] * w[..., 0]


def _start(r: Reader, doc: MarkedDict, world: World) -> tuple[float, float, float]:
    if "start" not in doc:
        if world.routes:
            return next(iter(world.routes.values())).start
        return (0.0, 0.0, 0.0)
    v, ln = doc["start"], doc.lines["start"]
    if isinstance(v, str):
        if v not in world.routes:
            raise r.fail(
                f"unknown route '{v}'", ln, "start", hint="name a route, or give {at, heading_deg}"
            )
        return world.routes[v].start
    d = r.mapping(v, "start", ln, {"at", "heading_deg"})
    x, y = r.vector(d.get("at"), d.lines.get("at", ln), "start.at", 2)
    return (x, y, math.radians(r.number(d, "heading_deg", "start", 0.0)))


def _material(r: Reader, d: MarkedDict, name: str, key: str, default: str) -> str:
    m = r.text(d, name, key, default)
    if m not in MATERIALS:
        raise r.fail(
            f"unknown material '{m}'",
            d.lines.get(name, d.line),
            f"{key}.{name}",
            hint=f"known materials: {', '.join(MATERIALS)}",
        )
    return m


def load_world(name_or_path: str | Path) -> World:
    """A built-in world by name (``"fgh3"``) or any world file by path."""
    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        builtin = WORLDS_DIR / f"{name_or_path}.yaml"
        if not builtin.exists():
            known = ", ".join(sorted(p.stem for p in WORLDS_DIR.glob("*.yaml")))
            raise ImaError(
                f"no built-in world '{name_or_path}'",
                hint=f"built-in worlds: {known}; or pass a path to a .yaml file",
            )
        path = builtin
    if not path.exists():
        raise ImaError(f"world file '{path}' does not exist", file=path)
    return parse_world(path.read_text(encoding="utf-8"), path)


def builtin_worlds() -> list[str]:
    return sorted(p.stem for p in WORLDS_DIR.glob("*.yaml"))
