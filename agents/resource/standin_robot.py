"""A stand-in robot on a Zenoh network: the simulator, speaking ROS 2 as a bridged robot does.

What a robot running ``zenoh-bridge-ros2dds`` puts on the network, this process puts there
from :class:`~sims.simulation.Simulation`, in real time: every sensor of the description at its
rate, CDR-serialised on its topic's key (the ground-truth pose too, as a simulator or a motion
capture system would give it, on ``pose``), and it drives the simulated base with the
``geometry_msgs/Twist`` it receives on the base's command topic. Like a base controller, it
stops by itself ``cmd_timeout`` seconds (wall clock) after the last command, and a command that
does not deserialise is logged and dropped. With ``operator`` set, a scripted operator sitting
at the robot drives the route and its twist goes out on the robot's teleop topic, as a joystick
node's would; the robot still only moves on what comes back on the command topic.

    python -m agents.resource.standin_robot --world fgh3 --route route1 --listen tcp/127.0.0.1:7447
"""

from __future__ import annotations

import argparse
import logging
import math
import signal
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from agents.resource.simulator import laser_scan, sonar_ring
from agents.resource.zenoh_session import DEFAULT_ENDPOINT, open_session
from ima.errors import ImaError
from ima.messages import Compass, Dmu, Image, Message, Odometry, Pose2D, Twist
from ima.recording.ros2_codec import (
    DMU_ODOMETRY_SUFFIX,
    TRANSLATIONAL,
    BadPayload,
    codec,
    encode_dmu_odometry,
    key_of,
)
from ima.robot import Robot, load_robot
from sims.operators import ScriptedOperator
from sims.simulation import Simulation
from sims.world_file import load_world

log = logging.getLogger("standin")
POSE_RATE = 10.0  # Hz of the ground-truth pose


@dataclass
class StandinCounts:
    sent: dict[str, int] = field(default_factory=dict)
    commands: int = 0
    bad_commands: int = 0
    timeouts: int = 0  # times the base stopped because commands stopped


class StandinRobot:
    """The simulated robot of ``world``, published over a Zenoh ``session`` in real time."""

    def __init__(
        self,
        session: Any,
        world: str = "fgh3",
        route: str = "route1",
        robot: str = "scooter",
        seed: int = 0,
        start: tuple[float, float, float] | None = None,
        lighting: str | None = None,
        people: bool = True,
        rates: dict[str, float] | None = None,
        operator: str | None = None,
        prefix: str = "",
    ) -> None:
        self.session = session
        self.robot: Robot = load_robot(robot)
        w = load_world(world)
        self.route = w.route(route, key="--route")
        if start is None:
            start = self.route.start
        rates = {"pose": POSE_RATE, **(rates or {})}
        self.sim = Simulation(
            w, seed=seed, lighting=lighting or self.route.lighting, people=people,
            start=start, rates=rates, robot=self.robot,
        )  # fmt: skip
        self.counts = StandinCounts()
        self.prefix = prefix
        self._pubs: dict[str, Any] = {}
        self._codecs = {s: codec(self.robot, s) for s in [*self.robot.present, "cmd", "pose"]}
        for stream, sensor in self.robot.present.items():
            self._pubs[stream] = session.declare_publisher(key_of(sensor.topic, prefix))
        dmu = self.robot.sensors.dmu
        self._dmu_extra = None
        if dmu is not None and any(c in TRANSLATIONAL for c in dmu.components):
            self._dmu_extra = session.declare_publisher(
                key_of(dmu.topic + DMU_ODOMETRY_SUFFIX, prefix)
            )
        self._pubs["pose"] = session.declare_publisher(key_of("/pose", prefix))
        self._cmd = (0.0, 0.0)
        self._cmd_at = -math.inf
        self._cmd_lock = threading.Lock()
        self._sub = session.declare_subscriber(
            key_of(self.robot.base.cmd_topic, prefix), self._on_cmd
        )
        self.operator: ScriptedOperator | None = None
        self._teleop_pub = None
        if operator is not None:
            base = self.robot.base
            self.operator = ScriptedOperator(
                self.route.waypoints, self.route.target, operator, seed,
                max_v=base.max_v, max_omega=base.max_omega,
            )  # fmt: skip
            self._teleop_pub = session.declare_publisher(key_of(self.robot.teleop_topic, prefix))
        self.trajectory: list[tuple[float, float, float, float]] = []
        self._stop = threading.Event()

    # --- commands in ---------------------------------------------------------------------------
    def _on_cmd(self, sample: Any) -> None:
        try:
            msg = self._codecs["cmd"].decode(sample.payload.to_bytes())
        except BadPayload as exc:
            self.counts.bad_commands += 1
            log.warning("dropped a command: %s", exc)
            return
        assert isinstance(msg, Twist)
        with self._cmd_lock:
            self._cmd = (msg.v, msg.omega)
            self._cmd_at = time.monotonic()
        self.counts.commands += 1

    def command(self) -> tuple[float, float]:
        """The base's command now: the last one received, or a stop once it is too old."""
        with self._cmd_lock:
            cmd, at = self._cmd, self._cmd_at
        if cmd != (0.0, 0.0) and time.monotonic() - at > self.robot.base.cmd_timeout:
            with self._cmd_lock:
                self._cmd = (0.0, 0.0)
            self.counts.timeouts += 1
            log.warning("no command for %.2f s: base stopped", time.monotonic() - at)
            return (0.0, 0.0)
        return cmd

    # --- the loop -----------------------------------------------------------------------------
    def step(self) -> None:
        """One physics step with the current command; what came due goes out."""
        sim = self.sim
        readings = sim.step(*self.command())
        stamp = time.time()
        for name, value in readings.items():
            msg = self._message(name, value)
            if msg is None:
                continue
            self._pubs[name].put(self._codecs[name].encode(msg, stamp))
            self.counts.sent[name] = self.counts.sent.get(name, 0) + 1
            if name == "dmu" and self._dmu_extra is not None:
                assert isinstance(msg, Dmu)
                self._dmu_extra.put(encode_dmu_odometry(self._codecs["dmu"], msg, stamp))
            if name == "pose":
                assert isinstance(msg, Pose2D)
                self.trajectory.append((sim.time, msg.x, msg.y, msg.theta))
                self._operate(sim.time, msg)

    def _operate(self, t: float, pose: Pose2D) -> None:
        if self.operator is None or self._teleop_pub is None:
            return
        v, omega = self.operator.command(t, np.array([pose.x, pose.y, pose.theta]))
        if self.operator.done:
            v, omega = 0.0, 0.0
        self._teleop_pub.put(self._codecs["cmd"].encode(Twist(v=v, omega=omega), time.time()))

    def _message(self, name: str, value: Any) -> Message | None:
        s = self.robot.sensors
        if name == "laser" and s.laser is not None:
            return laser_scan(s.laser, value)
        if name == "sonar" and s.sonar is not None:
            return sonar_ring(s.sonar, value)
        if name == "odom" and s.odom is not None:
            x, y, theta, v, omega = (float(c) for c in value)
            return Odometry(x=x, y=y, theta=theta, v=v, omega=omega)
        if name == "dmu":
            return Dmu(values=np.asarray(value, dtype=float))
        if name == "compass":
            return Compass(heading_deg=float(value))
        if name == "camera":
            return Image(encoding="rgb8", data=np.ascontiguousarray(value, dtype=np.uint8))
        if name == "pose":
            pose = Pose2D(x=float(value[0]), y=float(value[1]), theta=float(value[2]))
            pose.header.frame_id = "world"
            return pose
        return None

    def run(self, duration: float | None = None, speed: float = 1.0) -> None:
        """Step in real time (``speed`` x) until :meth:`stop` or ``duration`` wall seconds."""
        dt = self.sim.dt / speed
        start = time.monotonic()
        k = 0
        while not self._stop.is_set():
            now = time.monotonic()
            if duration is not None and now - start >= duration:
                break
            due = start + k * dt
            if due > now:
                self._stop.wait(due - now)
                continue
            if now - due > 1.0:  # far behind (a stall of the machine): catch up, don't race
                start, k = now, 0
            self.step()
            k += 1

    def stop(self) -> None:
        self._stop.set()

    def close(self) -> None:
        self._sub.undeclare()
        for pub in self._pubs.values():
            pub.undeclare()


def _pose(text: str) -> tuple[float, float, float]:
    try:
        x, y, theta = (float(v) for v in text.split(","))
    except ValueError:
        raise ImaError(f"--start expects x,y,theta, got '{text}'", key="--start") from None
    return x, y, theta


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m agents.resource.standin_robot", description=__doc__)
    p.add_argument("--world", default="fgh3")
    p.add_argument("--route", default="route1")
    p.add_argument("--robot", default="scooter")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--start", default=None, metavar="X,Y,THETA")
    p.add_argument("--lighting", default=None)
    p.add_argument("--no-people", action="store_true")
    p.add_argument("--operator", default=None, help="a scripted operator style on /teleop")
    p.add_argument("--listen", action="append", default=[], help=f"default {DEFAULT_ENDPOINT}")
    p.add_argument("--connect", action="append", default=[])
    p.add_argument("--prefix", default="", help="the bridge's namespace")
    p.add_argument("--duration", type=float, default=None, help="wall seconds, then exit")
    p.add_argument("--speed", type=float, default=1.0, help="x real time")
    args = p.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    listen = args.listen or ([] if args.connect else [DEFAULT_ENDPOINT])
    try:
        session = open_session(args.connect, listen)
        robot = StandinRobot(
            session, args.world, args.route, args.robot, args.seed,
            None if args.start is None else _pose(args.start), args.lighting,
            not args.no_people, operator=args.operator, prefix=args.prefix,
        )  # fmt: skip
    except ImaError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    signal.signal(signal.SIGTERM, lambda *_: robot.stop())
    signal.signal(signal.SIGINT, lambda *_: robot.stop())
    print(f"stand-in {robot.robot.name} up on {listen or args.connect}", flush=True)
    try:
        robot.run(args.duration, args.speed)
    finally:
        robot.close()
        session.close()
    print(f"stand-in sent {robot.counts.sent}, {robot.counts.commands} commands", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())


class StandinProcess:
    """The stand-in robot as its own process (as a robot is), for tests and benchmarks:
    ``with StandinProcess(endpoint, world=..., seed=...) as robot: ...``."""

    def __init__(self, endpoint: str, **options: Any) -> None:
        self.endpoint = endpoint
        self.options = options
        self.proc: Any = None

    def command(self) -> list[str]:
        cmd = [sys.executable, "-m", "agents.resource.standin_robot", "--listen", self.endpoint]
        for key, value in self.options.items():
            flag = "--" + key.replace("_", "-")
            if value is True:
                cmd.append(flag)
            elif value is not None and value is not False:
                text = ",".join(map(str, value)) if isinstance(value, tuple | list) else str(value)
                cmd += [flag, text]
        return cmd

    def __enter__(self) -> StandinProcess:
        import subprocess

        self.proc = subprocess.Popen(
            self.command(), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
        )
        assert self.proc.stdout is not None
        line = self.proc.stdout.readline()  # "stand-in ... up on ...": its session is open
        if "up on" not in line:
            self.proc.kill()
            raise ImaError(f"the stand-in robot did not start: {line.strip()}")
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def stop(self) -> str:
        """End the process (SIGTERM, then its own clean stop); what it printed after start."""
        import subprocess

        if self.proc is None:
            return ""
        self.proc.terminate()
        try:
            out, _ = self.proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            out, _ = self.proc.communicate()
        self.proc = None
        return out or ""
