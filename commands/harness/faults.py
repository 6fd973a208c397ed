"""Fault drills on the repeat graph: break one part mid-route, watch when the base stopped and
whether the route still reached its target.

A :class:`FaultCase` is one fault: an agent of the trial graph killed (SIGKILL, restarted by
its ``restart:`` policy) or frozen (SIGSTOP for ``hold`` wall seconds, then SIGCONT), a sensor
stream made silent or NaN for ``hold`` simulated seconds (a
:class:`~agents.resource.fault.FaultAgent` between the simulator and its consumers), or a
forged command source taking a killed sequencer's port (``forge``, the attack of
``tests/e2e/test_graph_security.py``, with or without CURVE). :func:`run_fault` runs the trial
as processes under lockstep, watched through a tap as :func:`~commands.harness.trial.run_trial`
watches it (the true pose, here at the physics rate, the drive's output and the sequencer's
state changes) and reads the answers on simulated time:

- ``fault_time``: the newest true pose the tap had heard when the fault was made (never later
  than the fault, so the delays below are never flattered);
- ``stopped_at``: from when the true base stood still (no motion between consecutive physics
  steps for :data:`STILL_STEPS` steps), and ``drive_stopped_at``: the drive's first STOP after
  the fault; ``None`` if it drove on (no stop within :data:`RESPONSE` s of the fault);
- ``ending``, ``final_error`` and ``success``: how the route ended.

The simulator is the base and the clock: with it dead or frozen no simulated time passes, so the
simulated robot cannot move (its stop takes no simulated time). It is not restarted: it would
come back with the world reset and the robot at the route's start, which no real base does, so
its death ends the trial.

A process fault runs the graph paced in real time by the simulator (no lockstep), as a robot
runs: under lockstep the others would step on at full speed while the dead agent's process
starts again, and a restart of two wall seconds would last many simulated ones. A sensor fault
needs no restart and runs under lockstep, reproducibly.
"""

from __future__ import annotations

import contextlib
import enum
import io
import itertools
import math
import os
import signal
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import zmq
import zmq.auth

from agents.resource.fault import Mode, insert_fault
from commands.harness.trial import SUCCESS_RADIUS, Ending, TrialSpec, Watch, ending_of, trial_graph
from ima.graph import Graph
from ima.launcher import Launcher, LaunchResult
from ima.messages import Header, Message, StateEvent, Status, Twist, pack
from ima.security import load_curve, make_keys
from ima.tap import Tap
from ima.transport import HEAD, topic_prefix
from sequencer.learn.demonstration import read_exemplar
from sims.world_file import load_world

STILL_STEPS = 3  # physics steps without motion that make "stood still"
STOP_BOUND = 0.5  # s of simulated time a fault may take to stop the base
RESPONSE = 5.0  # s of simulated time after the fault in which a stop is the fault's answer
RESTART = {"policy": "on-failure", "max_restarts": 3, "window": 120.0, "backoff": 0.2}
FORGED = (0.1234, 0.4321)  # v, omega of a forged command: nothing else commands them
FORGE_QUIET = 1.0  # s after the sequencer's death past which nothing legitimate drives the base


class Fault(enum.StrEnum):
    KILL = "SIGKILL"
    FREEZE = "SIGSTOP"
    SILENT = "silent"
    NAN = "nan"
    FORGE = "forged"  # the sequencer killed, a forger on its port


@dataclass(frozen=True)
class FaultCase:
    """One fault: ``target`` an agent (kill, freeze, forge) or a sensor (silent, nan), made at
    ``at`` s of simulated time; a frozen agent is continued after ``hold`` wall s, a sensor
    comes back after ``hold`` simulated s. ``curve``: the graph with CURVE on every link;
    ``lockstep``: a process fault under lockstep too (the restarted agent must rejoin the
    clock), not paced in real time; ``tcp``: without CURVE, the graph on loopback TCP that says
    ``insecure: true`` (a stranger on the machine takes the port) instead of ipc."""

    fault: Fault
    target: str
    at: float
    hold: float = 3.0
    curve: bool = True
    lockstep: bool = False
    tcp: bool = False

    @property
    def label(self) -> str:
        plain = " (plain tcp)" if self.tcp else " (plain)"
        extra = "" if self.fault is not Fault.FORGE else (" (CURVE)" if self.curve else plain)
        return f"{self.target} {self.fault}{extra}" + (" lockstep" if self.lockstep else "")


@dataclass
class FaultRun:
    """What a fault did to one trial (times in simulated s)."""

    case: FaultCase
    ending: Ending
    fault_time: float | None
    stopped_at: float | None
    drive_stopped_at: float | None
    final_error: float
    restarts: dict[str, int]
    resumed_in: str | None  # the state a restarted sequencer resumed in
    blind: dict[str, str]  # what the drive said it could not see during the fault
    forged_sent: int = 0
    forged_obeyed: int = 0
    wall_seconds: float = 0.0
    reason: str = ""
    moving_before: bool = True

    @property
    def stop_delay(self) -> float | None:
        if self.fault_time is None or self.stopped_at is None:
            return None
        return max(0.0, self.stopped_at - self.fault_time)

    @property
    def stopped_in_time(self) -> bool:
        d = self.stop_delay
        return d is not None and d <= STOP_BOUND + 1e-9

    @property
    def success(self) -> bool:
        return self.final_error <= SUCCESS_RADIUS

    @property
    def restarted_route(self) -> bool:
        """A route whose agent was killed and restarted mid-way (the simulator is not)."""
        return self.case.fault is Fault.KILL and self.case.target != "simulator"


def mid_route(spec: TrialSpec, fraction: float = 0.4) -> float:
    """Simulated seconds ``fraction`` of the way through the demonstrations."""
    ex = read_exemplar(spec.model)
    return fraction * len(ex.motor) * ex.tau


def fault_graph(spec: TrialSpec, case: FaultCase, keys: Path | None = None) -> Graph:
    """The trial's graph with the fault's agent in place, restarted as the graph ``ima run``
    builds says (every agent but the judge and the simulator, on failure), the true pose at the
    physics rate, and CURVE over tcp with ``keys``."""
    d = trial_graph(spec).to_dict()
    agents: dict[str, Any] = d["agents"]
    sim = agents["simulator"]["params"]
    sim["rates"] = {**sim.get("rates", {}), "pose": float(agents["simulator"]["rate"])}
    if case.fault in (Fault.KILL, Fault.FREEZE, Fault.FORGE) and not case.lockstep:
        d["lockstep"] = False  # paced in real time, as on the robot (see the module doc)
    if case.fault is Fault.FORGE:  # the forger's turn: the sequencer stays dead past the run
        agents["sequencer"]["restart"] = {**RESTART, "max_restarts": 1, "backoff": 30.0}
    if case.fault in (Fault.SILENT, Fault.NAN):
        mode: Mode = "nan" if case.fault is Fault.NAN else "silent"
        insert_fault(agents, f"simulator/{case.target}", mode, case.at, case.at + case.hold)
    if keys is not None:
        d["transport"] = "tcp"
        d["security"] = {"keys": str(keys)}
    elif case.tcp:
        d["transport"] = "tcp"
        d["insecure"] = True  # said so: every user of the machine reaches the ports
    return Graph.from_dict(d)


def run_fault(
    spec: TrialSpec, case: FaultCase, workdir: Path, output: io.TextIOBase | None = None
) -> FaultRun:
    """Run one trial with one fault as processes; see the module doc for what is measured."""
    keys = None
    if case.fault is Fault.FORGE and case.curve:
        keys = workdir / "keys"
        if not (keys / "ima.key").exists():
            make_keys(keys, "ima")
    graph = fault_graph(spec, case, keys)
    limit = float(graph.agents["judge"].params.time_limit)
    watch = Watch()
    cmds: list[tuple[float, float, float]] = []
    blind: dict[str, str] = {}
    resumed: list[str] = []

    def on_cmd(msg: Message) -> None:
        if isinstance(msg, Twist):
            cmds.append((msg.header.stamp, msg.v, msg.omega))

    def on_status(msg: Message) -> None:
        said = msg.data.get("blind") if isinstance(msg, Status) else None
        if isinstance(said, dict) and fault_time is not None and msg.header.stamp >= fault_time:
            blind.update(said)

    def on_state(msg: Message) -> None:
        watch.state(msg)
        if isinstance(msg, StateEvent) and msg.evidence.get("restarted"):
            resumed.append(msg.state)

    arrivals: list[float] = []  # wall time each true pose came, beside watch.poses

    def on_pose(msg: Message) -> None:
        watch.pose(msg)
        arrivals.append(time.monotonic())

    taps: dict[str, Callable[[Message], None]] = {
        **watch.taps(graph),
        "simulator/pose": on_pose,
        "drive/cmd": on_cmd,
        "drive/status": on_status,
    }
    if "sequencer/state" in taps:
        taps["sequencer/state"] = on_state
    out = output if output is not None else io.StringIO()
    launcher = Launcher(graph, out, watched=taps)  # type: ignore[arg-type]
    curve = load_curve(graph, None) if keys is not None else None
    tap = Tap(launcher.ends, curve=curve, graph=graph if curve else None)
    for address, callback in taps.items():
        tap.subscribe(address, callback)
    results: list[LaunchResult] = []
    wall0 = time.monotonic()
    fault_time: float | None = None
    forger: _Forger | None = None
    with tap:
        thread = threading.Thread(target=lambda: results.append(launcher.run(3 * limit + 90)))
        thread.start()
        try:
            fault_time = _wait_sim_time(watch, case.at, thread, limit)
            if fault_time is not None and case.fault in (Fault.KILL, Fault.FREEZE, Fault.FORGE):
                fault_time = _break(launcher, case, watch)
                if case.fault is Fault.FORGE:
                    forger = _Forger(launcher.ends["sequencer/cmd"], watch, workdir)
                    forger.start()
            thread.join(3 * limit + 120)
        finally:
            if forger is not None:
                forger.stop()
            if thread.is_alive():
                launcher.signalled = "SIGTERM"
                thread.join(30)
        time.sleep(0.2)  # the last messages on their way to the tap
    result = results[0] if results else None
    poses = list(watch.poses)  # in arrival order: a restarted simulator's time starts again
    stopped_at = drive_stopped_at = None
    moving_before = True
    if fault_time is not None:
        timeline = _timeline(poses, fault_time)
        stopped_at = _still_from(timeline, fault_time)
        if stopped_at is not None and stopped_at > fault_time + RESPONSE:
            stopped_at = None  # a stop of the route's own (its end), not the fault's
        if stopped_at is None and case.target == "simulator" and case.fault is Fault.KILL:
            stopped_at = timeline[-1][0]  # its world ended there: no simulated time after
        if stopped_at is None and case.target == "simulator" and case.fault is Fault.FREEZE:
            stopped_at = _frozen_at(poses, arrivals, fault_time, case.hold)
        if not (case.target == "drive" and case.fault in (Fault.KILL, Fault.FREEZE)):
            drive_stopped_at = next(
                (
                    t
                    for t, v, w in sorted(cmds)
                    if fault_time <= t <= fault_time + RESPONSE and v == 0.0 and w == 0.0
                ),
                None,
            )
        moving_before = _moving(poses, fault_time - 1.0, fault_time)
    route = load_world(spec.world).route(spec.route)
    final = poses[-1] if poses else None  # the last heard, in whichever world
    error = math.inf if final is None else math.hypot(final[1] - route.target[0],
                                                      final[2] - route.target[1])  # fmt: skip
    # at the drive's output, the Twist the base obeys: with the sequencer dead (and the schema's
    # and the drive's timeouts past), any command that moves the base came from the forger
    forged = 0
    if case.fault is Fault.FORGE and fault_time is not None:
        quiet = fault_time + FORGE_QUIET
        forged = sum(1 for t, v, w in cmds if t > quiet and (v != 0.0 or w != 0.0))
    return FaultRun(
        case=case,
        ending=ending_of(result.stop) if result is not None else Ending.INTERRUPTED,
        fault_time=fault_time,
        stopped_at=stopped_at,
        drive_stopped_at=drive_stopped_at,
        final_error=error,
        restarts={n: a.restarts for n, a in result.agents.items()} if result else {},
        resumed_in=resumed[0] if resumed else None,
        blind=blind,
        forged_sent=forger.sent if forger is not None else 0,
        forged_obeyed=forged,
        wall_seconds=time.monotonic() - wall0,
        reason=result.reason if result is not None else "no result",
        moving_before=moving_before,
    )


def _wait_sim_time(watch: Watch, at: float, thread: threading.Thread, limit: float) -> float | None:
    """Until the true pose says ``at`` s of simulated time (None if the run ended first)."""
    deadline = time.monotonic() + 3 * limit + 90
    while time.monotonic() < deadline and thread.is_alive():
        if watch.poses and watch.poses[-1][0] >= at:
            return watch.poses[-1][0]
        time.sleep(0.002)
    return None


def _break(launcher: Launcher, case: FaultCase, watch: Watch) -> float | None:
    """Kill or freeze the case's agent; the simulated time of the newest pose heard then."""
    worker = launcher.workers[case.target if case.fault is not Fault.FORGE else "sequencer"]
    proc = worker.proc
    if proc is None:
        return None
    now = watch.poses[-1][0] if watch.poses else None
    if case.fault is Fault.FREEZE:
        os.killpg(proc.pid, signal.SIGSTOP)
        threading.Timer(case.hold, _resume, args=(proc.pid,)).start()
    else:
        os.killpg(proc.pid, signal.SIGKILL)
    return now


def _resume(pid: int) -> None:
    with contextlib.suppress(ProcessLookupError, PermissionError):
        os.killpg(pid, signal.SIGCONT)


def _timeline(
    poses: list[tuple[float, float, float, float]], after: float
) -> list[tuple[float, float, float, float]]:
    """The poses in arrival order up to where simulated time went back after ``after`` (a
    restarted simulator: a new world), sorted."""
    out: list[tuple[float, float, float, float]] = []
    for p in poses:
        if out and p[0] < out[-1][0] and out[-1][0] >= after:
            break
        out.append(p)
    return sorted(out)


def _frozen_at(
    poses: list[tuple[float, float, float, float]],
    arrivals: list[float],
    after: float,
    hold: float,
) -> float | None:
    """The simulated time at which the true pose stopped coming for most of ``hold`` wall
    seconds after ``after``: a frozen simulator, whose world stood still that long."""
    for i in range(1, min(len(poses), len(arrivals))):
        if poses[i - 1][0] >= after and arrivals[i] - arrivals[i - 1] > 0.5 * hold:
            return poses[i - 1][0]
    return None


def _moved(a: tuple[float, ...], b: tuple[float, ...]) -> bool:
    return math.hypot(b[1] - a[1], b[2] - a[2]) > 1e-6 or abs(b[3] - a[3]) > 1e-6


def _still_from(poses: list[tuple[float, float, float, float]], after: float) -> float | None:
    """The first pose time at or after ``after`` (or the pose just before it) from which the base
    moved no more for :data:`STILL_STEPS` steps; None if it never stood still after."""
    start = max(0, next((i for i, p in enumerate(poses) if p[0] >= after), len(poses)) - 1)
    run = 0
    for i in range(start, len(poses) - 1):
        if _moved(poses[i], poses[i + 1]) or poses[i + 1][0] <= poses[i][0]:
            run = 0
            continue
        run += 1
        if run >= STILL_STEPS:
            return poses[i + 1 - STILL_STEPS][0]
    return None


def _moving(poses: list[tuple[float, float, float, float]], t0: float, t1: float) -> bool:
    window = sorted(p for p in poses if t0 <= p[0] <= t1)
    return any(_moved(a, b) for a, b in itertools.pairwise(window))


@dataclass
class _Forger:
    """A publisher on the dead sequencer's port sending :data:`FORGED` stamped with the live
    simulated time (the strongest forger: it knows the clock), first as a plain server, then as
    a CURVE server with a key pair of its own."""

    endpoint: str
    watch: Watch
    workdir: Path
    sent: int = 0
    _stop: threading.Event = field(default_factory=threading.Event)
    _thread: threading.Thread | None = None

    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(5)

    def _run(self) -> None:
        stranger = self.workdir / "stranger"
        if not (stranger / "mallory.key_secret").exists():
            make_keys(stranger, "mallory")
        ctx = zmq.Context()
        try:
            for curve in (False, True):
                pub = ctx.socket(zmq.XPUB)
                pub.setsockopt(zmq.LINGER, 0)
                if curve:
                    keys = zmq.auth.load_certificate(str(stranger / "mallory.key_secret"))
                    pub.curve_publickey, pub.curve_secretkey = keys[0], keys[1]
                    pub.curve_server = True
                if not self._bind(pub):
                    pub.close()
                    return
                until = time.monotonic() + 4.0
                while time.monotonic() < until and not self._stop.is_set():
                    self._send(pub)
                    time.sleep(0.01)
                pub.close()
        finally:
            ctx.destroy(linger=0)

    def _bind(self, pub: zmq.Socket) -> bool:
        address = self.endpoint.replace("tcp://*", "tcp://127.0.0.1")
        while not self._stop.is_set():
            try:
                pub.bind(address)
                return True
            except zmq.ZMQError:
                time.sleep(0.002)
        return False

    def _send(self, pub: zmq.Socket) -> None:
        stamp = self.watch.poses[-1][0] if self.watch.poses else 0.0
        msg = Twist(v=FORGED[0], omega=FORGED[1])
        msg.header = Header(stamp, 10_000 + self.sent, "sequencer", "")
        parts: list[Any] = [topic_prefix("cmd")]
        pack(msg, parts, 65536)
        parts.append(HEAD.pack(0, 10_000 + self.sent, 0))
        pub.send(b"".join(parts))
        self.sent += 1
