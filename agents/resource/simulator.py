"""The simulated Scooter as one resource agent: its whole hardware, and the graph's clock.

On the real robot each device (laser, sonar ring, odometry, DMU, compass, camera, drive base) is
its own resource agent. In simulation they all read one physics state, and splitting that state
across processes would only add a round trip per step and lose the bit-for-bit repeatability of
a seeded run; so one agent owns the :class:`~sims.simulation.Simulation` and publishes every
device's output under the name and type the real device's agent would use. Each tick is one
physics step with the newest base command; the readings that came due are published after it,
stamped with the simulated time the agent has just moved the clock to.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from ima.agent import Agent, AgentKind, Input
from ima.config import ParamError
from ima.errors import ImaError
from ima.messages import (
    Clock,
    Compass,
    Contact,
    Dmu,
    Image,
    LaserScan,
    Message,
    Odometry,
    Pose2D,
    RangeArray,
    Twist,
)
from sims.sensors import laser as laser_model
from sims.sensors import sonar as sonar_model
from sims.simulation import SensorRates, Simulation
from sims.world_file import load_world

_RATE_KEYS = tuple(SensorRates.__dataclass_fields__)
_TRACE_COLUMNS = "wall,t,x,y,theta,v,omega,cmd_v,cmd_omega"


class SimulatorAgent(Agent):
    """Scooter's hardware in a pymunk world: sensors out, the drive base's twist in."""

    kind = AgentKind.RESOURCE
    inputs: ClassVar[dict[str, Input]] = {"cmd": Input(Twist)}
    outputs: ClassVar[dict[str, type[Message]]] = {
        "clock": Clock,
        "laser": LaserScan,
        "sonar": RangeArray,
        "odom": Odometry,
        "dmu": Dmu,
        "compass": Compass,
        "camera": Image,
        "pose": Pose2D,
        "contact": Contact,
    }

    @dataclass
    class Params:
        """``rate`` is the physics rate (one step per tick); ``rates`` the sensors' rates in Hz
        by name (laser, sonar, odometry, dmu, compass, camera, pose, contact), 3 Hz if unset.
        ``boxes`` are ``[x, y, width, height]`` (centre and size, metres); ``walkers`` extra
        people as ``{path: [[x, y], ...], speed, loop}``. ``trace`` names a CSV file that gets
        the true pose, twist and command of every step when the graph stops."""

        world: str = "fgh3"
        route: str = ""
        start: tuple[float, float, float] | None = None
        seed: int = 1
        lighting: str | None = None
        people: bool = True
        physics_hz: float = 30.0
        rate: float | None = None
        rates: dict[str, float] = field(default_factory=dict)
        camera: bool = True
        slip: float = 0.0
        boxes: list[tuple[float, float, float, float]] = field(default_factory=list)
        walkers: list[dict[str, Any]] = field(default_factory=list)
        trace: str = ""

        def __post_init__(self) -> None:
            if self.rate is None:
                self.rate = self.physics_hz
            elif self.rate != self.physics_hz:
                if self.physics_hz != 30.0:
                    raise ParamError(
                        f"rate {self.rate:g} and physics_hz {self.physics_hz:g} disagree: "
                        "each tick is one physics step",
                        "rate",
                    )
                self.physics_hz = self.rate
            for key, value in self.rates.items():
                if key not in _RATE_KEYS:
                    raise ParamError(
                        f"unknown sensor '{key}' (sensors: {', '.join(_RATE_KEYS)})", f"rates.{key}"
                    )
                if not math.isfinite(value) or value < 0:
                    raise ParamError(f"sensor rate must be >= 0 Hz, got {value}", f"rates.{key}")
            for i, b in enumerate(self.boxes):
                if not all(math.isfinite(c) for c in b) or b[2] <= 0 or b[3] <= 0:
                    what = f"box {list(b)} needs finite numbers and a size > 0"
                    raise ParamError(what, f"boxes[{i}]")

    def setup(self) -> None:
        p = self.params
        world = load_world(p.world)
        start = p.start
        if start is None and p.route:
            route = world.route(p.route)
            start = route.start
        rates = SensorRates(**{**{k: 3.0 for k in _RATE_KEYS}, **p.rates})
        self.sim = Simulation(
            world,
            seed=p.seed,
            lighting=p.lighting,
            people=p.people,
            start=start,
            physics_hz=p.physics_hz,
            rates=rates,
            camera=p.camera,
            slip=p.slip,
        )
        for x, y, w, h in p.boxes:
            self.sim.add_box(x, y, w, h)
        for i, spec in enumerate(p.walkers):
            self._add_walker(i, spec)
        self.cmd = (0.0, 0.0)
        self._collisions = 0
        self._trace: list[tuple[float, ...]] = []

    def _add_walker(self, i: int, spec: dict[str, Any]) -> None:
        try:
            path = np.asarray(spec["path"], dtype=float)
            speed = float(spec.get("speed", 0.8))
            loop = bool(spec.get("loop", True))
        except (KeyError, TypeError, ValueError) as exc:
            raise ImaError(
                f"walker {i} is malformed: {exc}",
                key=f"walkers[{i}]",
                hint="give {path: [[x, y], ...], speed: m/s, loop: true|false}",
            ) from None
        if path.ndim != 2 or path.shape[1] != 2 or len(path) < 2 or not np.isfinite(path).all():
            raise ImaError(
                f"walker {i} needs a path of at least two [x, y] points", key=f"walkers[{i}].path"
            )
        self.sim.add_person(path, speed, loop)

    def on_cmd(self, msg: Twist) -> None:
        # The drive agent has already validated and limited the command; a non-finite one can
        # only come from a graph that bypasses it, and the base then stands still.
        if math.isfinite(msg.v) and math.isfinite(msg.omega):
            self.cmd = (msg.v, msg.omega)
        else:
            self.log.warning("non-finite twist from %s: base stopped", msg.header.source)
            self.cmd = (0.0, 0.0)

    def tick(self) -> None:
        sim = self.sim
        readings = sim.step(*self.cmd)
        self.publish("clock", Clock(time=sim.time))
        for name, value in readings.items():
            self._publish_reading(name, value)
        new = sim.collisions[self._collisions :]
        self._collisions = len(sim.collisions)
        for c in new:
            self.publish("contact", Contact(active=True, x=c.x, y=c.y, other=c.other))
        if self.params.trace:
            x, y, theta = sim.pose
            self._trace.append((time.time(), sim.time, x, y, theta, *sim.twist, *self.cmd))

    def _publish_reading(self, name: str, value: Any) -> None:
        if name == "laser":
            self.publish("laser", laser_scan(value))
        elif name == "sonar":
            self.publish("sonar", sonar_ring(value))
        elif name == "odometry":
            x, y, theta, v, omega = (float(c) for c in value)
            self.publish("odom", _odometry(x, y, theta, v, omega))
        elif name == "dmu":
            self.publish("dmu", Dmu(values=np.asarray(value, dtype=float)))
        elif name == "compass":
            self.publish("compass", Compass(heading_deg=float(value)))
        elif name == "camera":
            self.publish("camera", Image(encoding="rgb8", data=value))
        elif name == "pose":
            msg = Pose2D(x=float(value[0]), y=float(value[1]), theta=float(value[2]))
            msg.header.frame_id = "world"
            self.publish("pose", msg)
        # "contact" readings (touched since the last one) are covered by the Contact messages

    def teardown(self) -> None:
        if self.params.trace and hasattr(self, "sim"):
            rows = np.asarray(self._trace, dtype=float).reshape(-1, 9)
            np.savetxt(Path(self.params.trace), rows, delimiter=",", header=_TRACE_COLUMNS)


def laser_scan(ranges: np.ndarray) -> LaserScan:
    """The SICK LMS-200's scan as a ``LaserScan``: beam 0 on the right, 1 degree apart."""
    return LaserScan(
        angle_min=-math.pi / 2,
        angle_max=math.pi / 2,
        angle_increment=math.pi / 180,
        range_min=0.0,
        range_max=laser_model.MAX_RANGE,
        ranges=np.asarray(ranges, dtype=np.float32),
    )


def sonar_ring(ranges: np.ndarray) -> RangeArray:
    """The 17 Polaroid readings with each transducer's bearing from the robot's x axis."""
    return RangeArray(
        range_min=sonar_model.MIN_RANGE,
        range_max=sonar_model.MAX_RANGE,
        field_of_view=sonar_model.CONE,
        ranges=np.asarray(ranges, dtype=np.float32),
        angles=np.asarray(sonar_model.SONAR_ANGLES, dtype=np.float32),
    )


def _odometry(x: float, y: float, theta: float, v: float, omega: float) -> Odometry:
    msg = Odometry(x=x, y=y, theta=theta, v=v, omega=omega)
    msg.header.frame_id = "odom"
    return msg


def sensor_mounts() -> dict[str, Any]:
    """Where the simulated body carries its range sensors (robot frame), for the drive's params."""
    return {
        "laser_origin": (laser_model.MOUNT_X, 0.0),
        "sonar_origins": [
            (float(x), float(y))
            for x, y in zip(sonar_model.SONAR_X, sonar_model.SONAR_Y, strict=True)
        ],
    }
