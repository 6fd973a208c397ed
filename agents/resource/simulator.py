"""The simulated robot as one resource agent: its whole hardware, and the graph's clock.

On a real robot each device (laser, sonar ring, odometry, IMU, compass, camera, drive base) is
its own driver behind a topic. In simulation they all read one physics state, and splitting that
state across processes would only add a round trip per step and lose the bit-for-bit
repeatability of a seeded run; so one agent owns the :class:`~sims.simulation.Simulation` of the
robot its description names and publishes every sensor's output under the stream name and frame
the description gives. Each tick is one physics step with the newest base command; the readings
that came due are published after it, stamped with the simulated time the agent has just moved
the clock to.

Like a real base controller, the simulated base stops by itself when commands stop: no physics
step that would end more than the base's ``cmd_timeout`` (0.5 s of simulated time for Scooter)
after the last command was sent (its stamp, or its arrival if that is earlier) is driven with it,
whoever stopped sending. That is the contract of every base resource agent (``docs/safety.md``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Annotated, Any, ClassVar

import numpy as np
from pydantic import Field

from ima.agent import Agent, AgentKind, Input
from ima.config import ParamError
from ima.config.types import Hz, RateOrOff, Seed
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
from ima.robot import STREAMS, Laser, Robot, Sonar, load_robot
from sims.simulation import TRUTH, Simulation
from sims.world_file import load_world


class SimulatorAgent(Agent):
    """A robot's hardware in a pymunk world: sensors out, the drive base's twist in."""

    kind = AgentKind.RESOURCE
    inputs: ClassVar[dict[str, Input]] = {"cmd": Input(Twist)}
    base_input: ClassVar[str | None] = "cmd"  # the wheels: only the drive may feed it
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
        """``robot`` a built-in robot or a description file; ``rate`` the physics rate (one step
        per tick); ``rates`` the streams' rates in Hz by name (the robot's sensors, at their
        described rates if unset, and the simulator's ``pose`` and ``contact``, 3 Hz; a rate
        for a kind of sensor this robot does not have is left unused, so that one graph runs
        any robot).
        ``boxes`` are ``[x, y, width, height]`` (centre and size, metres); ``walkers`` extra
        people as ``{path: [[x, y], ...], speed, loop}``."""

        world: str = "fgh3"
        robot: str = "scooter"
        route: str = ""
        start: tuple[float, float, float] | None = None
        seed: Seed = 1
        lighting: str | None = None
        people: bool = True
        physics_hz: Annotated[float, Field(ge=30.0, le=1000.0)] = 30.0
        rate: Hz | None = None
        rates: dict[str, RateOrOff] = field(default_factory=dict)
        camera: bool = True
        slip: Annotated[float, Field(ge=0.0, lt=0.5)] = 0.0
        boxes: list[tuple[float, float, float, float]] = field(default_factory=list)
        walkers: list[dict[str, Any]] = field(default_factory=list)
        realtime: bool = False  # pace the steps to the wall clock (a person watches or drives)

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
            streams = [*STREAMS, *TRUTH]
            for key in self.rates:
                if key not in streams:
                    what = f"unknown sensor '{key}' (streams: {', '.join(streams)})"
                    raise ParamError(what, f"rates.{key}")
            for i, b in enumerate(self.boxes):
                if not all(math.isfinite(c) for c in b) or b[2] <= 0 or b[3] <= 0:
                    what = f"box {list(b)} needs finite numbers and a size > 0"
                    raise ParamError(what, f"boxes[{i}]")

    def setup(self) -> None:
        p = self.params
        self._wall_start: float | None = None  # monotonic time at simulated 0, when paced
        world = load_world(p.world)
        start = p.start
        if start is None and p.route:
            route = world.route(p.route)
            start = route.start
        self.robot: Robot = load_robot(p.robot)
        known = {*self.robot.present, *TRUTH}
        unused = sorted(set(p.rates) - known)
        if unused:
            self.log.info("robot '%s' has no %s: rates left unused", p.robot, ", ".join(unused))
        self.sim = Simulation(
            world,
            seed=p.seed,
            lighting=p.lighting,
            people=p.people,
            start=start,
            physics_hz=p.physics_hz,
            rates={k: v for k, v in p.rates.items() if k in known},
            camera=p.camera,
            slip=p.slip,
            robot=self.robot,
        )
        for x, y, w, h in p.boxes:
            self.sim.add_box(x, y, w, h)
        for i, spec in enumerate(p.walkers):
            self._add_walker(i, spec)
        self.cmd = (0.0, 0.0)
        self._cmd_at = -math.inf  # when the last command arrived (graph time)
        self._collisions = 0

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
        now, sent = self.now(), msg.header.stamp
        self._cmd_at = min(sent, now) if math.isfinite(sent) else now

    def tick(self) -> None:
        sim = self.sim
        ends = sim.time + sim.dt - self._cmd_at  # the command's age when this step ends
        if self.cmd != (0.0, 0.0) and ends > self.robot.base.cmd_timeout + 1e-9:
            self.log.warning("no command for %.2f s: base stopped", sim.time - self._cmd_at)
            self.cmd = (0.0, 0.0)  # the base controller's own deadman
        readings = sim.step(*self.cmd)
        if self.params.realtime:
            self._pace(sim.time)
        self.publish("clock", Clock(time=sim.time))
        for name, value in readings.items():
            self._publish_reading(name, value)
        new = sim.collisions[self._collisions :]
        self._collisions = len(sim.collisions)
        for c in new:
            self.publish("contact", Contact(active=True, x=c.x, y=c.y, other=c.other))

    def _pace(self, now: float) -> None:
        """Wait until the wall clock reaches simulated time ``now`` (from the first step); a
        run that falls behind by over a second is not made to sprint to catch up."""
        wall = time.monotonic()
        start = self._wall_start
        if start is None or wall - (start + now) > 1.0:
            start = self._wall_start = wall - now
        delay = start + now - wall
        if delay > 0:
            time.sleep(delay)

    def _publish_reading(self, name: str, value: Any) -> None:
        s = self.robot.sensors
        msg: Message
        if name == "laser" and s.laser is not None:
            msg = laser_scan(s.laser, value)
        elif name == "sonar" and s.sonar is not None:
            msg = sonar_ring(s.sonar, value)
        elif name == "odom" and s.odom is not None:
            x, y, theta, v, omega = (float(c) for c in value)
            msg = Odometry(x=x, y=y, theta=theta, v=v, omega=omega)
            msg.header.frame_id = s.odom.frame_id
        elif name == "dmu" and s.dmu is not None:
            msg = Dmu(values=np.asarray(value, dtype=float))
            msg.header.frame_id = s.dmu.frame_id
        elif name == "compass" and s.compass is not None:
            msg = Compass(heading_deg=float(value))
            msg.header.frame_id = s.compass.frame_id
        elif name == "camera" and s.camera is not None:
            msg = Image(encoding="rgb8", data=value)
            msg.header.frame_id = s.camera.frame_id
        elif name == "pose":
            msg = Pose2D(x=float(value[0]), y=float(value[1]), theta=float(value[2]))
            msg.header.frame_id = "world"
        else:  # "contact" readings (touched since the last one): the Contact messages say so
            return
        self.publish(name, msg)


def laser_scan(spec: Laser, ranges: np.ndarray) -> LaserScan:
    """A scan as ``sensor_msgs/LaserScan``, its angles and range from the description."""
    msg = LaserScan(
        angle_min=float(spec.angles[0]),
        angle_max=float(spec.angles[-1]),
        angle_increment=spec.increment,
        range_min=spec.range_min,
        range_max=spec.range_max,
        ranges=np.asarray(ranges, dtype=np.float32),
    )
    msg.header.frame_id = spec.frame_id
    return msg


def sonar_ring(spec: Sonar, ranges: np.ndarray) -> RangeArray:
    """One sweep with each transducer's bearing in ``base_link``."""
    msg = RangeArray(
        range_min=spec.range_min,
        range_max=spec.range_max,
        field_of_view=math.radians(spec.cone_deg),
        ranges=np.asarray(ranges, dtype=np.float32),
        angles=np.asarray(spec.angles, dtype=np.float32),
    )
    msg.header.frame_id = spec.frame_id
    return msg
