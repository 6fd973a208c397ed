"""A robot in its world: one physics step at a time, sensors sampled as they come due.

A :class:`Simulation` owns a pymunk space (walls, boxes and posts static, people kinematic, the
robot dynamic), the ray-casting :class:`~sims.sensors.raycast.Scene` mirroring it, and one model
per sensor the robot's description has (Scooter's by default). :meth:`Simulation.step` applies
a twist for ``1 / physics_hz`` seconds and returns the readings due at that step, each sampling
the state *after* the step. All noise comes from child streams of one ``SeedSequence`` (one per
sensor), so a seeded run repeats to the bit.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pymunk

from ima.errors import ImaError
from ima.geometry import wrap
from ima.robot import Robot, load_robot
from sims import body as base
from sims.lighting import ambient
from sims.people import Walker
from sims.sensors.camera import Appearance, Camera
from sims.sensors.compass import Compass
from sims.sensors.dmu import Dmu
from sims.sensors.laser import Laser, reference_scan
from sims.sensors.odometry import Odometry
from sims.sensors.raycast import Scene
from sims.sensors.sonar import Sonar
from sims.world import FABRIC, MATERIALS, PersonSpec, Wall, World
from sims.world_file import box_corners

_NOISE = ("laser", "sonar", "odometry", "dmu", "compass", "camera", "people")  # seed streams
TRUTH_RATE = 3.0  # Hz of the ground-truth streams (pose, contact) unless given
TRUTH = ("pose", "contact")  # what only a simulator knows: the true pose, and touching


@dataclass(frozen=True)
class Collision:
    """A new contact between the robot and something: when, where, and what (its label)."""

    time: float
    x: float
    y: float
    other: str


class Simulation:
    """A robot (its description: the body, the limits, the sensors) in a world.

    ``rates`` are sampling rates in Hz by stream: the robot's sensors (``laser``, ``odom``, ...,
    each at its described rate unless given; 0 turns one off) and the simulator's own ``pose``
    (ground truth) and ``contact`` (whether the bumpers touched anything since the previous
    report), 3 Hz unless given."""

    def __init__(
        self,
        world: World,
        seed: int = 1,
        lighting: str | None = None,
        people: bool = True,
        start: tuple[float, float, float] | None = None,
        physics_hz: float = 30.0,
        rates: Mapping[str, float] | None = None,
        camera: bool = True,
        slip: float = 0.0,
        robot: Robot | None = None,
    ) -> None:
        if physics_hz < 30.0:
            raise ImaError(
                f"physics_hz {physics_hz} is below 30",
                key="physics_hz",
                hint="contacts need a step of 1/30 s or finer",
            )
        self.world = world
        self.robot = robot = robot if robot is not None else load_robot("scooter")
        self.seed = seed
        self.physics_hz = float(physics_hz)
        self.dt = 1.0 / self.physics_hz
        self.rates = self._rates(rates or {})
        streams = dict(zip(_NOISE, np.random.SeedSequence(seed).spawn(len(_NOISE)), strict=True))
        rng = {name: np.random.default_rng(s) for name, s in streams.items()}

        self.space = pymunk.Space()
        self.space.collision_slop = 0.002  # metres: pymunk's default (0.1) is meant for pixels
        self.space.iterations = 20
        self.collisions: list[Collision] = []
        self._labels: dict[pymunk.Shape, str] = {}
        self._touching = 0
        self._touched = False
        self.space.on_collision(base.ROBOT, None, begin=self._begin, separate=self._separate)

        self._walls: list[Wall] = list(world.walls)
        for w in world.walls:
            self._add_static(
                pymunk.Segment(self.space.static_body, (w.x0, w.y0), (w.x1, w.y1), 0.0),
                base.WALL,
                w.label,
            )
        for p in world.posts:
            shape = pymunk.Circle(self.space.static_body, p.radius, (p.x, p.y))
            self._add_static(shape, base.WALL, p.label)
        self.walkers: list[Walker] = []
        x, y, theta = world.default_start if start is None else start
        self.base = base.Base(self.space, robot.base, x, y, theta)

        s = robot.sensors
        self.laser = Laser(rng["laser"], s.laser) if s.laser is not None else None
        self.sonar = Sonar(rng["sonar"], s.sonar) if s.sonar is not None else None
        self.odometry = Odometry(rng["odometry"], slip=slip)
        self.dmu = Dmu(rng["dmu"])
        noise = s.compass.noise_deg if s.compass is not None else 0.0
        self.compass = Compass(rng["compass"], world.anomalies, noise)
        self._lighting = world.lighting(lighting)
        self.camera_model = None
        if s.camera is not None:
            if s.camera.mount.z <= 0:
                raise ImaError(
                    "the camera's mount z must be above the floor",
                    file=robot.file or None,
                    key="sensors.camera.mount.z",
                )
            self.camera_model = Camera(world, rng["camera"], self._lighting, s.camera)
        self.camera_on = camera and self.camera_model is not None
        self._posts = np.array([[p.x, p.y, p.radius] for p in world.posts]).reshape(-1, 3)
        self.scene = Scene(np.zeros((0, 4)))
        self._rebuild_scene()
        if people:
            for spec in world.people:
                self.add_person(spec.path, spec.speed, spec.loop, spec.colour, spec.radius)

        self._k = 0
        self._twist = (0.0, 0.0)
        self._schedule = self._make_schedule()

    # ---- the world as it changes ------------------------------------------------------------
    def _add_static(self, shape: pymunk.Shape, kind: int, label: str) -> None:
        shape.collision_type = kind
        shape.friction = 0.3
        self.space.add(shape)
        self._labels[shape] = label

    def _rebuild_scene(self) -> None:
        seg = np.array([[w.x0, w.y0, w.x1, w.y1] for w in self._walls]).reshape(-1, 4)
        people = np.array([w.circle for w in self.walkers]).reshape(-1, 3)
        self.scene.set_segments(seg)
        self.scene.circles = np.concatenate([self._posts, people])
        walls, posts = self._walls, self.world.posts
        self.look = Appearance(
            colour=np.array(
                [w.colour for w in walls]
                + [p.colour for p in posts]
                + [w.spec.colour for w in self.walkers],
                dtype=np.float32,
            ).reshape(-1, 3),
            texture=np.array(
                [MATERIALS[w.material].texture for w in walls]
                + [MATERIALS[p.material].texture for p in posts]
                + [FABRIC] * len(self.walkers),
                dtype=np.int64,
            ),
            height=np.array(
                [w.height for w in walls] + [p.height for p in posts] + [1.75] * len(self.walkers),
                dtype=float,
            ),
        )

    def add_box(
        self,
        x: float,
        y: float,
        width: float,
        height: float,
        angle: float = 0.0,
        material: str = "wood",
        box_height: float = 0.8,
    ) -> None:
        """A static box (``width`` along its own x, ``height`` along its y) on the floor."""
        if material not in MATERIALS:
            raise ImaError(
                f"unknown material '{material}'",
                key="material",
                hint=f"known materials: {', '.join(MATERIALS)}",
            )
        corners = box_corners(x, y, width, height, angle)
        label = f"box:{sum(1 for v in self._labels.values() if v.startswith('box:'))}"
        self._add_static(
            pymunk.Poly(self.space.static_body, [tuple(c) for c in corners]), base.BOX, label
        )
        colour = MATERIALS[material].colour
        for i in range(4):
            a, b = corners[i], corners[(i + 1) % 4]
            self._walls.append(Wall(a[0], a[1], b[0], b[1], material, colour, box_height, label))
        self._rebuild_scene()

    def add_person(
        self,
        path: np.ndarray,
        speed: float,
        loop: bool = True,
        colour: tuple[int, int, int] = (60, 80, 120),
        radius: float = 0.25,
    ) -> None:
        spec = PersonSpec(np.asarray(path, dtype=float), speed, loop, radius, colour)
        walker = Walker(self.space, spec, f"person:{len(self.walkers)}")
        self._labels[walker.shape] = walker.label
        self.walkers.append(walker)
        self._rebuild_scene()

    def teleport(self, x: float, y: float, theta: float) -> None:
        """Put the robot down at a pose; odometry and DMU restart from zero there."""
        self.base.place(x, y, theta)
        self.odometry.reset()
        self.dmu.reset()
        self._twist = (0.0, 0.0)

    def set_lighting(self, name: str) -> None:
        self._lighting = self.world.lighting(name)
        if self.camera_model is not None:
            self.camera_model.set_lighting(self._lighting)

    @property
    def lighting(self) -> str:
        return self._lighting.name

    # ---- contacts ---------------------------------------------------------------------------
    def _begin(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        other = arbiter.shapes[1] if arbiter.shapes[0] is self.base.shape else arbiter.shapes[0]
        points = arbiter.contact_point_set.points
        px, py = points[0].point_a if points else self.base.body.position
        self.collisions.append(Collision(self.time, px, py, self._labels.get(other, "unknown")))
        self._touching += 1
        self._touched = True

    def _separate(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        self._touching = max(0, self._touching - 1)

    # ---- time -------------------------------------------------------------------------------
    def _rates(self, given: Mapping[str, float]) -> dict[str, float]:
        """Each stream's rate: the given one, else the described one (truth: 3 Hz)."""
        present = self.robot.present
        known = [*present, *TRUTH]
        for name, rate in given.items():
            if name not in known:
                raise ImaError(
                    f"robot '{self.robot.name}' has no sensor '{name}'",
                    key=f"rates.{name}",
                    hint=f"streams: {', '.join(known)}",
                )
            if not (math.isfinite(rate) and rate >= 0):
                raise ImaError(f"sensor rate {rate} is not a number >= 0", key=f"rates.{name}")
        out = {name: float(spec.rate) for name, spec in present.items()}
        out.update(dict.fromkeys(TRUTH, TRUTH_RATE))
        out.update({k: float(v) for k, v in given.items()})
        return out

    def _make_schedule(self) -> list[list[Any]]:
        """[next step due, name, samples so far, rate] per stream that is on."""
        out = []
        for name, rate in self.rates.items():
            if rate > 0 and not (name == "camera" and not self.camera_on):
                out.append([self._due_step(1, rate), name, 0, rate])
        return out

    def _due_step(self, n: int, rate: float) -> int:
        return max(1, math.ceil(n * self.physics_hz / rate - 1e-9))

    @property
    def time(self) -> float:
        return self._k / self.physics_hz

    @property
    def pose(self) -> np.ndarray:
        x, y, a = self.base.pose
        return np.array([x, y, wrap(a)])

    @property
    def twist(self) -> tuple[float, float]:
        return self._twist

    def step(self, v: float, omega: float) -> dict[str, Any]:
        """Drive with (v, omega) for one physics step; return the readings that came due."""
        v, omega = base.clamp(self.robot.base, float(v), float(omega))
        for w in self.walkers:
            w.advance(self.dt)
        body = self.base.body
        x0, y0 = body.position
        a0 = body.angle
        self.base.drive(v, omega, free=self._touching == 0)
        self.space.step(self.dt)
        self._k += 1
        x1, y1 = body.position
        a1 = body.angle
        dth = a1 - a0
        mid = a0 + 0.5 * dth
        ds = (x1 - x0) * math.cos(mid) + (y1 - y0) * math.sin(mid)
        self._twist = (ds / self.dt, dth / self.dt)
        self.odometry.advance(ds, dth, self.dt)
        self.dmu.advance(ds / self.dt, dth / self.dt, self.dt)
        if self.walkers:
            n = len(self._posts)
            self.scene.circles[n:, :2] = [(w.x, w.y) for w in self.walkers]
        readings: dict[str, Any] = {}
        for entry in self._schedule:
            if self._k >= entry[0]:
                entry[2] += 1
                entry[0] = self._due_step(entry[2] + 1, entry[3])
                readings[entry[1]] = self._sample(entry[1])
        return readings

    def _sample(self, name: str) -> Any:
        if name == "laser":
            return self.laser_scan()
        if name == "sonar":
            return self.sonar_sweep()
        if name == "odom":
            return self.odometry.reading()
        if name == "dmu":
            return self.dmu.reading()
        if name == "compass":
            x, y, a = self.base.pose
            return self.compass.reading(x, y, a)
        if name == "camera":
            return self.camera_frame()
        if name == "pose":
            return self.pose
        touched = self._touched or self._touching > 0
        self._touched = False
        return touched

    # ---- sample one sensor now --------------------------------------------------------------
    def laser_scan(self) -> np.ndarray:
        return self._need(self.laser, "laser").scan(self.scene, *self.base.pose)

    def sonar_sweep(self) -> np.ndarray:
        return self._need(self.sonar, "sonar").sweep(self.scene, *self.base.pose)

    def camera_frame(self) -> np.ndarray:
        x, y, a = self.base.pose
        lit = ambient(self.world.light_zones, x, y)
        camera = self._need(self.camera_model, "camera")
        return camera.render(self.scene, self.look, x, y, a, lit)

    def reference_laser_scan(self) -> np.ndarray:
        """The laser's beams cast with pymunk segment queries (noise-free), for comparison."""
        laser = self._need(self.laser, "laser")
        f = pymunk.ShapeFilter(mask=pymunk.ShapeFilter.ALL_MASKS() ^ base.ROBOT_CATEGORY)
        return reference_scan(self.space, laser.spec, *self.base.pose, f)

    def _need(self, model: Any, name: str) -> Any:
        if model is None:
            raise ImaError(f"robot '{self.robot.name}' has no {name}")
        return model
