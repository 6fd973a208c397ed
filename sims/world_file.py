"""Reading a world file: its shape declared once, then built into a :class:`~sims.world.World`.

The shape (:class:`WorldFile`) is checked by the config layer (:mod:`ima.config`); what needs
the whole world is checked here: materials and lightings that exist, openings that fit their
walls, routes clear of walls and posts whose declared turns match their waypoints. Any mistake
is reported as ``file:line, key 'routes.route1.waypoints'`` with what to do.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field

from ima.config import KeyPath, Located, read_yaml, validate
from ima.config.types import Distance, Fraction, NonNegative, Positive
from ima.errors import ImaError
from ima.geometry import to_world
from sims.lighting import Lighting, LightZone
from sims.world import MATERIALS, Anomaly, GroundArea, PersonSpec, Post, Route, Wall, World

WORLDS_DIR = Path(__file__).with_name("worlds")

ROUTE_CLEARANCE = 0.45  # m from a route's centre line to anything solid (half the robot + margin)
TURN_ANGLE = math.radians(20.0)  # a bend sharper than this is a turn


Point = tuple[float, float]
Channel = Annotated[float, Field(ge=0, le=255)]
Colour = tuple[Channel, Channel, Channel]
Height = Annotated[float, Field(ge=0.05, le=1000)]


@dataclass
class _Opening:
    at: Distance
    width: Annotated[float, Field(ge=0.1, le=1000)] = 1.0
    closed: bool = False
    material: str | None = None


@dataclass
class _Wall:
    points: Annotated[list[Point], Field(min_length=2)]
    material: str | None = None
    colour: Colour | None = None
    height: Height | None = None
    openings: list[_Opening] | None = None
    label: str | None = None


@dataclass
class _Post:
    at: Point
    radius: Annotated[float, Field(ge=0.02, le=100)] = 0.2
    material: str = "bark"
    colour: Colour | None = None
    height: Height = 4.0
    label: str = "post"


@dataclass
class _Box:
    at: Point
    size: tuple[Positive, Positive]
    angle_deg: float = 0.0
    material: str = "wood"
    colour: Colour | None = None
    height: Height = 0.8
    label: str = "box"


@dataclass
class _Anomaly:
    at: Point
    radius: Annotated[float, Field(ge=0.1)]
    deflection_deg: Annotated[float, Field(ge=-180, le=180)]


@dataclass
class _Lighting:
    tint: tuple[NonNegative, NonNegative, NonNegative] = (1.0, 1.0, 1.0)
    brightness: Annotated[float, Field(ge=0, le=4)] = 1.0
    glare: Fraction = 0.0
    sunlight: Fraction = 0.3
    sun_azimuth_deg: float = 0.0
    sun_elevation_deg: Annotated[float, Field(ge=0, le=90)] = 30.0
    sky: Colour = (140, 180, 230)


@dataclass
class _Zone:
    rect: tuple[float, float, float, float]
    brightness: Annotated[float, Field(ge=0, le=4)]


@dataclass
class _Person:
    path: Annotated[list[Point], Field(min_length=2)]
    speed: Annotated[float, Field(ge=0, le=3)] = 1.0
    loop: bool = True
    radius: Annotated[float, Field(ge=0.1, le=5)] = 0.25
    colour: Colour = (60, 80, 120)


@dataclass
class _Area:
    polygon: Annotated[list[Point], Field(min_length=3)]
    colour: Colour = (90, 140, 60)


@dataclass
class _Ground:
    areas: list[_Area] | None = None


@dataclass
class _Route:
    waypoints: Annotated[list[Point | str], Field(min_length=2)]
    turns: list[Literal["left", "right"]] | None = None
    lighting: str | None = None
    heading_deg: float | None = None
    description: str = ""


@dataclass
class _Start:
    at: Point
    heading_deg: float = 0.0


@dataclass
class WorldFile:
    """A world file as written; ``sims/worlds/*.yaml`` show every key in use."""

    name: str
    lightings: dict[str, _Lighting | None]
    description: str = ""
    indoor: bool = True
    wall_height: Annotated[float, Field(ge=0.1, le=1000)] = 2.7
    floor_colour: Colour = (120, 112, 104)
    ceiling_colour: Colour = (226, 226, 220)
    start: str | _Start | None = None
    lighting: str | None = None
    walls: list[_Wall] | None = None
    windows: list[_Wall] | None = None
    posts: list[_Post] | None = None
    boxes: list[_Box] | None = None
    anomalies: list[_Anomaly] | None = None
    light_zones: list[_Zone] | None = None
    people: list[_Person] | None = None
    places: dict[str, Point] | None = None
    routes: dict[str, _Route] | None = None
    ground: _Ground | None = None


def parse_world(text: str, file: Path) -> World:
    """Build a :class:`World` from the text of a world file."""
    return _build(read_yaml(text, file, what="world file"))


def _build(doc: Located) -> World:
    if not isinstance(doc.value, dict):
        raise doc.error("a world file is a mapping (name: ..., walls: ..., ...)", ())
    raw = validate(WorldFile, doc.value, doc)
    lightings = {n: _lighting(n, v or _Lighting()) for n, v in raw.lightings.items()}
    if not lightings:
        raise doc.error("a world needs at least one lighting condition", ("lightings",))
    default_lighting = raw.lighting or next(iter(lightings))
    if default_lighting not in lightings:
        raise doc.error(
            f"unknown lighting '{default_lighting}'",
            ("lighting",),
            hint=f"known lightings: {', '.join(lightings)}",
        )
    walls = _walls(doc, raw.walls, "walls", "painted", raw.wall_height)
    walls += _walls(doc, raw.windows, "windows", "glass", raw.wall_height)
    for i, box in enumerate(raw.boxes or []):
        walls += _box(doc, box, ("boxes", i))
    posts = [_post(doc, p, ("posts", i)) for i, p in enumerate(raw.posts or [])]
    zones = []
    for i, z in enumerate(raw.light_zones or []):
        x0, y0, x1, y1 = z.rect
        if x1 <= x0 or y1 <= y0:
            raise doc.error(
                "rect must be [x0, y0, x1, y1] with x1 > x0 and y1 > y0", ("light_zones", i, "rect")
            )
        zones.append(LightZone(x0, y0, x1, y1, z.brightness))
    world = World(
        name=raw.name,
        file=str(doc.file),
        indoor=raw.indoor,
        walls=walls,
        posts=posts,
        anomalies=[
            Anomaly(a.at[0], a.at[1], a.radius, math.radians(a.deflection_deg))
            for a in raw.anomalies or []
        ],
        lightings=lightings,
        light_zones=zones,
        people=[
            PersonSpec(np.array(p.path, dtype=float), p.speed, p.loop, p.radius, _rgb(p.colour))
            for p in raw.people or []
        ],
        places={name: (float(x), float(y)) for name, (x, y) in (raw.places or {}).items()},
        routes={},
        default_start=(0.0, 0.0, 0.0),
        default_lighting=default_lighting,
        floor_colour=_rgb(raw.floor_colour),
        ceiling_colour=_rgb(raw.ceiling_colour),
        description=raw.description,
    )
    if raw.ground is not None:
        world.ground_areas = [
            GroundArea(np.array(a.polygon, dtype=float), _rgb(a.colour))
            for a in raw.ground.areas or []
        ]
    for name, route in (raw.routes or {}).items():
        world.routes[name] = _route(doc, world, name, route)
    world.default_start = _start(doc, raw.start, world)
    return world


def _rgb(c: Colour) -> tuple[int, int, int]:
    return (int(c[0]), int(c[1]), int(c[2]))


def _material(doc: Located, name: str, path: KeyPath) -> str:
    if name not in MATERIALS:
        raise doc.error(
            f"unknown material '{name}'", path, hint=f"known materials: {', '.join(MATERIALS)}"
        )
    return name


def _walls(
    doc: Located, entries: list[_Wall] | None, key: str, material: str, height: float
) -> list[Wall]:
    out: list[Wall] = []
    for i, w in enumerate(entries or []):
        path: KeyPath = (key, i)
        mat = _material(doc, w.material or material, (*path, "material"))
        colour = _rgb(w.colour) if w.colour is not None else MATERIALS[mat].colour
        h = w.height if w.height is not None else height
        label = w.label if w.label is not None else ("window" if mat == "glass" else "wall")
        pts = np.array(w.points, dtype=float)
        line = doc.line((*path, "points"))
        for p, q, closed in _cut(doc, pts, w.openings or [], path):
            m = closed or mat
            c = colour if closed is None else MATERIALS[m].colour
            out.append(
                Wall(p[0], p[1], q[0], q[1], m, c, h, label if closed is None else "door", line)
            )
    return out


def _cut(
    doc: Located, pts: np.ndarray, openings: list[_Opening], path: KeyPath
) -> list[tuple[Any, Any, str | None]]:
    """Pieces of a polyline with its openings removed (or filled by a closed door)."""
    legs = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    if np.any(legs <= 0):
        raise doc.error("two consecutive points coincide", (*path, "points"))
    cum = np.concatenate([[0.0], np.cumsum(legs)])
    total = float(cum[-1])
    spans: list[tuple[float, float, str | None, bool]] = []
    for j, o in enumerate(openings):
        where: KeyPath = (*path, "openings", j)
        mat = _material(doc, o.material or "door", (*where, "material")) if o.closed else None
        a, b = o.at - o.width / 2, o.at + o.width / 2
        if a < 0 or b > total:
            raise doc.error(
                f"opening [{a:.2f}, {b:.2f}] m runs off the wall (length {total:.2f})", where
            )
        if spans and a < spans[-1][1]:
            raise doc.error("openings overlap or are not in order along the wall", where)
        spans.append((a, b, mat, o.closed))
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


def _post(doc: Located, p: _Post, path: KeyPath) -> Post:
    mat = _material(doc, p.material, (*path, "material"))
    colour = _rgb(p.colour) if p.colour is not None else MATERIALS[mat].colour
    return Post(p.at[0], p.at[1], p.radius, mat, colour, p.height, p.label)


def _box(doc: Located, b: _Box, path: KeyPath) -> list[Wall]:
    mat = _material(doc, b.material, (*path, "material"))
    colour = _rgb(b.colour) if b.colour is not None else MATERIALS[mat].colour
    corners = box_corners(b.at[0], b.at[1], b.size[0], b.size[1], math.radians(b.angle_deg))
    line = doc.line(path)
    out = []
    for i in range(4):
        (x0, y0), (x1, y1) = corners[i], corners[(i + 1) % 4]
        out.append(Wall(x0, y0, x1, y1, mat, colour, b.height, b.label, line))
    return out


def box_corners(x: float, y: float, width: float, height: float, angle: float) -> np.ndarray:
    """Corners (4, 2) of a ``width`` (along its x) by ``height`` box centred at (x, y)."""
    half = np.array([[-width, -height], [width, -height], [width, height], [-width, height]]) / 2
    return np.asarray(to_world((x, y, angle), half))


def _lighting(name: str, d: _Lighting) -> Lighting:
    return Lighting(
        name=name,
        tint=(float(d.tint[0]), float(d.tint[1]), float(d.tint[2])),
        brightness=d.brightness,
        glare=d.glare,
        sunlight=d.sunlight,
        sun_azimuth=math.radians(d.sun_azimuth_deg),
        sun_elevation=math.radians(d.sun_elevation_deg),
        sky=(float(d.sky[0]), float(d.sky[1]), float(d.sky[2])),
    )


def _route(doc: Located, world: World, name: str, d: _Route) -> Route:
    path: KeyPath = ("routes", name)
    points = []
    for i, w in enumerate(d.waypoints):
        if isinstance(w, str):
            if w not in world.places:
                raise doc.error(
                    f"unknown place '{w}'",
                    (*path, "waypoints", i),
                    hint=f"known places: {', '.join(world.places) or 'none'}",
                )
            points.append(world.places[w])
        else:
            points.append(w)
    pts = np.array(points, dtype=float)
    declared = list(d.turns or [])
    found = route_turns(pts)
    if declared != found:
        raise doc.error(
            f"route '{name}' declares turns {declared} but its waypoints turn {found}",
            (*path, "turns"),
        )
    lighting = d.lighting or world.default_lighting
    if lighting not in world.lightings:
        raise doc.error(
            f"unknown lighting '{lighting}'",
            (*path, "lighting"),
            hint=f"known lightings: {', '.join(world.lightings)}",
        )
    dx, dy = pts[1] - pts[0]
    heading = math.radians(d.heading_deg) if d.heading_deg is not None else math.atan2(dy, dx)
    _check_clear(doc, world, name, pts, (*path, "waypoints"))
    return Route(
        name,
        (float(pts[0, 0]), float(pts[0, 1]), heading),
        pts,
        (float(pts[-1, 0]), float(pts[-1, 1])),
        found,
        lighting,
        d.description,
        doc.line(path),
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


def _check_clear(doc: Located, world: World, name: str, pts: np.ndarray, path: KeyPath) -> None:
    seg = world.segment_array()
    for i, (p, q) in enumerate(itertools.pairwise(pts)):
        gaps = segment_distances(p, q, seg)
        j = int(np.argmin(gaps)) if len(gaps) else -1
        if j >= 0 and gaps[j] < ROUTE_CLEARANCE:
            w = world.walls[j]
            what = "passes through" if gaps[j] == 0 else f"passes {gaps[j]:.2f} m from"
            raise doc.error(
                f"route '{name}' leg {i} {what} a {w.material} {w.label} "
                f"(line {w.line}), needs {ROUTE_CLEARANCE} m clearance",
                path,
            )
        for post in world.posts:
            centre = np.array([post.x, post.y])
            gap = float(segment_distances(centre, centre, np.array([[*p, *q]]))[0]) - post.radius
            if gap < ROUTE_CLEARANCE:
                raise doc.error(
                    f"route '{name}' leg {i} passes {max(gap, 0):.2f} m from the "
                    f"{post.label} at ({post.x}, {post.y})",
                    path,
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


def _start(doc: Located, start: str | _Start | None, world: World) -> tuple[float, float, float]:
    if start is None:
        if world.routes:
            return next(iter(world.routes.values())).start
        return (0.0, 0.0, 0.0)
    if isinstance(start, str):
        if start not in world.routes:
            raise doc.error(
                f"unknown route '{start}'",
                ("start",),
                hint="name a route, or give {at, heading_deg}",
            )
        return world.routes[start].start
    return (start.at[0], start.at[1], math.radians(start.heading_deg))


def load_world(name_or_path: str | Path) -> World:
    """A built-in world by name (``"fgh3"``) or any world file by path."""
    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        builtin = WORLDS_DIR / f"{name_or_path}.yaml"
        if not builtin.exists():
            known = ", ".join(builtin_worlds())
            raise ImaError(
                f"no built-in world '{name_or_path}'",
                hint=f"built-in worlds: {known}; or pass a path to a .yaml file",
            )
        path = builtin
    if not path.exists():
        raise ImaError(f"world file '{path}' does not exist", file=path)
    return _build(read_yaml(path, what="world file"))


def builtin_worlds() -> list[str]:
    return sorted(p.stem for p in WORLDS_DIR.glob("*.yaml"))
