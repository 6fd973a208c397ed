"""A world the simulated Scooter drives in: walls, windows, obstacles, light, magnetism, routes.

Worlds are data: YAML files in ``sims/worlds/`` read by :mod:`sims.world_file`, which checks
every key and names the file, line and key of any mistake. This module holds what a loaded world
*is*: plain frozen records plus the flat arrays the ray caster, camera and compass need.

Coordinates are metres in the world frame, angles radians counter-clockwise from +x. Magnetic
north is the world's +y axis (so a robot facing +y reads 0 degrees on the compass, facing +x
reads 90 degrees).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ima.geometry import path_length
from sims.lighting import Lighting, LightZone

LOOP_GAP = 3.0  # m: target this close to the start: a robot 1.5 m from both stood still


@dataclass(frozen=True)
class Material:
    """How a surface looks: a default colour (RGB 0-255) and a texture the camera draws."""

    colour: tuple[int, int, int]
    texture: int


# Texture codes the camera knows how to draw.
FLAT, BRICK, GLASS, DOOR, WOOD, STEEL, CONCRETE, BARK, METAL, FABRIC = range(10)

MATERIALS: dict[str, Material] = {
    "painted": Material((205, 198, 182), FLAT),
    "brick": Material((156, 74, 52), BRICK),
    "glass": Material((160, 190, 210), GLASS),
    "door": Material((122, 82, 46), DOOR),
    "wood": Material((150, 108, 64), WOOD),
    "red_panel": Material((196, 28, 30), FLAT),
    "blue_panel": Material((40, 70, 170), FLAT),
    "elevator_steel": Material((168, 172, 176), STEEL),
    "concrete": Material((172, 170, 164), CONCRETE),
    "bark": Material((92, 64, 40), BARK),
    "metal": Material((62, 64, 68), METAL),
    "fabric": Material((60, 80, 120), FABRIC),
}


@dataclass(frozen=True)
class Wall:
    """One straight piece of a wall (openings already cut out), with its file line."""

    x0: float
    y0: float
    x1: float
    y1: float
    material: str
    colour: tuple[int, int, int]
    height: float
    label: str = "wall"
    line: int | None = None


@dataclass(frozen=True)
class Post:
    """A round obstacle: tree trunk, lamp post, pillar."""

    x: float
    y: float
    radius: float
    material: str
    colour: tuple[int, int, int]
    height: float
    label: str = "post"


@dataclass(frozen=True)
class Anomaly:
    """A static magnetic disturbance: the compass reads ``deflection`` (rad) more at its centre,
    fading smoothly to nothing at ``radius``."""

    x: float
    y: float
    radius: float
    deflection: float


@dataclass(frozen=True)
class PersonSpec:
    """Someone walking a path at ``speed``; there and back (or round, if the path is closed)."""

    path: np.ndarray
    speed: float
    loop: bool = True
    radius: float = 0.25
    colour: tuple[int, int, int] = (60, 80, 120)


@dataclass(frozen=True)
class GroundArea:
    """A polygon of ground with its own colour (a sidewalk, a lawn, a carpet)."""

    polygon: np.ndarray
    colour: tuple[int, int, int]


@dataclass(frozen=True)
class Route:
    """A taught route: the corridor-centre polyline from start to target and its turns."""

    name: str
    start: tuple[float, float, float]
    waypoints: np.ndarray
    target: tuple[float, float]
    turns: list[str]
    lighting: str
    description: str = ""
    line: int | None = None

    @property
    def length(self) -> float:
        return path_length(self.waypoints)

    def pose_at(self, distance: float) -> tuple[float, float, float]:
        """The pose ``distance`` m along the route's centre line (clipped to it), facing along
        the leg it is on: where a robot put down part way along the route stands."""
        pts = np.asarray(self.waypoints, dtype=float)
        legs = np.diff(pts, axis=0)
        lengths = np.hypot(legs[:, 0], legs[:, 1])
        d = min(max(float(distance), 0.0), float(lengths.sum()))
        for i, ((x, y), (dx, dy), n) in enumerate(zip(pts[:-1], legs, lengths, strict=True)):
            if d <= n or i == len(legs) - 1:
                f = min(d / n, 1.0) if n > 0 else 0.0
                return float(x + f * dx), float(y + f * dy), float(np.arctan2(dy, dx))
            d -= n
        raise AssertionError("a route has at least one leg")

    @property
    def checkpoint(self) -> tuple[float, float] | None:
        """The waypoint a run must pass on a route that ends where it started (its target
        within :data:`LOOP_GAP` of its start): the inner one farthest from the target, so
        that standing still at the start is not arriving. ``None`` on any other route."""
        start = np.asarray(self.start[:2], dtype=float)
        target = np.asarray(self.target, dtype=float)
        inner = self.waypoints[1:-1]
        if float(np.hypot(*(target - start))) > LOOP_GAP or not len(inner):
            return None
        far = inner[int(np.argmax(np.hypot(*(inner - target).T)))]
        return float(far[0]), float(far[1])


@dataclass
class World:
    """A loaded world; ``lightings`` maps names to conditions (iterate it for the names)."""

    name: str
    file: str
    indoor: bool
    walls: list[Wall]
    posts: list[Post]
    anomalies: list[Anomaly]
    lightings: dict[str, Lighting]
    light_zones: list[LightZone]
    people: list[PersonSpec]
    places: dict[str, tuple[float, float]]
    routes: dict[str, Route]
    default_start: tuple[float, float, float]
    default_lighting: str
    floor_colour: tuple[int, int, int] = (120, 112, 104)
    ceiling_colour: tuple[int, int, int] = (226, 226, 220)
    ground_areas: list[GroundArea] = field(default_factory=list)
    description: str = ""

    def segment_array(self) -> np.ndarray:
        """All wall pieces as (N, 4) ``[x0, y0, x1, y1]``."""
        return np.array([[w.x0, w.y0, w.x1, w.y1] for w in self.walls], dtype=float).reshape(-1, 4)

    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of everything solid in the world."""
        seg = self.segment_array()
        xs = np.concatenate([seg[:, 0], seg[:, 2], [p.x for p in self.posts]])
        ys = np.concatenate([seg[:, 1], seg[:, 3], [p.y for p in self.posts]])
        return float(xs.min()), float(ys.min()), float(xs.max()), float(ys.max())

    def lighting(self, name: str | None = None) -> Lighting:
        from ima.errors import ImaError

        key = self.default_lighting if name is None else name
        if key not in self.lightings:
            raise ImaError(
                f"world '{self.name}' has no lighting '{key}'",
                file=self.file,
                hint=f"known lightings: {', '.join(self.lightings)}",
            )
        return self.lightings[key]

    def route(self, name: str, key: str = "route") -> Route:
        """The named route; an unknown name is an error listing the world's routes."""
        from ima.errors import ImaError

        if name not in self.routes:
            raise ImaError(
                f"world '{self.name}' has no route '{name}'",
                file=self.file,
                key=key,
                hint=f"routes: {', '.join(self.routes)}",
            )
        return self.routes[name]

    def route_between(self, origin: str, destination: str) -> Route:
        """The one route whose waypoints start at place ``origin`` and end at ``destination``.

        Args:
            origin: the place the route starts at.
            destination: the place it ends at.

        Returns:
            The route; an unknown place, no such route or more than one is an error naming the
            places and the routes the world has.
        """
        from ima.errors import ImaError

        for place, key in ((origin, "--from"), (destination, "--to")):
            if place not in self.places:
                raise ImaError(
                    f"world '{self.name}' has no place '{place}'",
                    file=self.file,
                    key=key,
                    hint=f"places: {', '.join(self.places) or 'none'}",
                )
        a, b = (np.asarray(self.places[p], dtype=float) for p in (origin, destination))
        found = [
            r
            for r in self.routes.values()
            if np.allclose(r.waypoints[0], a, atol=1e-6)
            and np.allclose(r.waypoints[-1], b, atol=1e-6)
        ]
        if len(found) == 1:
            return found[0]
        ways = ", ".join(f"{r.name} ({self._ends(r)})" for r in self.routes.values()) or "none"
        if not found:
            raise ImaError(
                f"world '{self.name}' has no route from '{origin}' to '{destination}'",
                file=self.file,
                key="--from",
                hint=f"routes: {ways}; add one to the world file or name one with --route",
            )
        raise ImaError(
            f"world '{self.name}' has {len(found)} routes from '{origin}' to '{destination}': "
            f"{', '.join(r.name for r in found)}",
            file=self.file,
            key="--from",
            hint="name the one to teach with --route",
        )

    def _ends(self, route: Route) -> str:
        """'place -> place' of a route's ends (a coordinate where no place is there)."""

        def name(p: np.ndarray) -> str:
            for place, xy in self.places.items():
                if np.allclose(p, xy, atol=1e-6):
                    return place
            return f"({p[0]:g}, {p[1]:g})"

        return f"{name(route.waypoints[0])} -> {name(route.waypoints[-1])}"
