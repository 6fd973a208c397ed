"""One autonomous trial of a taught route, the same for ``ima run``, ``ima evaluate``, ``ima demo``
and the experiments: one graph builder, one time limit, one success radius, typed endings.

A :class:`TrialSpec` says what to drive (the learned chain or a baseline, from a model folder),
which robot, in which world (a built-in name or a world file), from where and with which seed.
:func:`trial_graph` turns it into the repeat graph (the built-in ``sim-repeat`` graph with the
trial's settings, the robot set on every agent that has one, the features at the FSM's period)
with a :class:`~agents.sequence.judge.JudgeAgent` that ends the run at the time limit or when
the robot stalls. :func:`run_trial` runs it inline (deterministic, fast) or as one process per
agent (as on the robot) and watches it the same way both times: the ground-truth pose, contacts
and the sequencer's typed state changes, taken off the graph's outputs. How it ended is an
:class:`Ending`, read from the typed stop of the run, never from its text.
"""

from __future__ import annotations

import enum
import io
import math
import sys
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from agents.sequence.judge import Verdict
from ima.agent import Agent
from ima.builder import GraphBuilder
from ima.errors import ImaError
from ima.graph import Graph
from ima.inline import InlineRunner
from ima.launcher import Launcher
from ima.messages import Contact, Message, Pose2D, StateEvent
from ima.stop import Stop, StopKind
from ima.tap import Tap
from sequencer.fsm.events import StateChange, StopCode, state_change
from sequencer.fsm.spec import read_fsm
from sequencer.learn.demonstration import ExemplarPath, read_exemplar

SUCCESS_RADIUS = 1.5  # m of ground truth from the route's target (thesis Chapter VIII)
STALL_TIME = 20.0  # s of simulated time standing within STALL_DISTANCE ends a trial
STALL_DISTANCE = 0.05  # m
POSE_RATE = 10.0  # Hz of the ground-truth pose a trial is watched at
PHYSICS_RATE = 30.0  # Hz: one physics step per simulator tick
REPEAT_GRAPH = "sim-repeat"
LINK_GRAPHS = {"zenoh": "zenoh-repeat"}  # a real robot's repeat graph, by link
Pose = tuple[float, float, float]


class Policy(enum.StrEnum):
    """What drives the route: the learned chain, or a baseline it is measured against."""

    LEARNED = "learned"
    REPLAY = "replay"  # the mean demonstration's commands, open loop
    ODOMETRY = "odometry"  # pure pursuit of the mean path, laid down where the robot is found
    DISTANCE_CHAIN = "distance-chain"  # the learned FSM without its guards: distance alone


BASELINE_KINDS = {Policy.REPLAY: "replay-baseline", Policy.ODOMETRY: "odometry-repeat"}


class Ending(enum.StrEnum):
    """How a trial ended (whether it succeeded is the final position's business)."""

    ROUTE_DONE = "finished"  # the learned FSM reached the end of the route
    POLICY_DONE = "policy done"  # a baseline played its path or profile to the end
    WATCHDOG = "failed"  # a state outlived its demonstrations
    STALLED = "stalled"
    TIMED_OUT = "timed out"
    CRASHED = "crashed"  # an agent failed past its restart policy
    INTERRUPTED = "interrupted"  # a signal, or the graph ended for another reason
    NO_WAY = "no way"  # a network run found no taught way to its goal, and never moved


_BY_CODE = {
    StopCode.ROUTE_DONE.value: Ending.ROUTE_DONE,
    StopCode.POLICY_DONE.value: Ending.POLICY_DONE,
    StopCode.NO_WAY.value: Ending.NO_WAY,
    StopCode.WATCHDOG.value: Ending.WATCHDOG,
    Verdict.TIMED_OUT.value: Ending.TIMED_OUT,
    Verdict.STALLED.value: Ending.STALLED,
}


def ending_of(stop: Stop) -> Ending:
    """The ending a typed stop stands for."""
    if stop.kind is StopKind.REQUESTED and stop.code in _BY_CODE:
        return _BY_CODE[stop.code]
    if stop.kind is StopKind.TIMEOUT:
        return Ending.TIMED_OUT
    if stop.kind in (StopKind.AGENT_FAILED, StopKind.NOT_READY):
        return Ending.CRASHED
    return Ending.INTERRUPTED


BELIEF_PERIOD = 0.5  # s between the sequencer's beliefs a trial keeps
SEQUENCERS = ("fsm", "filter")  # how the learned FSM is run: its guards, or its belief
DEFAULT_SEQUENCER = "filter"


@dataclass(frozen=True)
class TrialSpec:
    """One trial: the model (its ``fsm.yaml``, with ``exemplar.npz`` beside it), the policy, the
    robot and world, where it starts and with which seed, and the world's conditions.
    ``sim`` holds further simulator parameters (boxes, walkers, rates).

    ``start_state`` is where the learned FSM (and the distance chain) begins: ``initial``
    (placed along the first state by its profile), ``auto`` (the best-matching state and
    place) or a state's name. The odometry baseline localises itself the same way, unless
    ``oracle`` gives the truth: the exemplar row the start was drawn at and the start's pose
    relative to the mean path's pose there (x along, y left, theta), which ``--oracle-start``
    hands it."""

    fsm: Path
    world: str
    route: str
    robot: str = "scooter"
    policy: Policy = Policy.LEARNED
    start: Pose | None = None  # default: the route's start
    start_state: str = "initial"
    seed: int = 0
    lighting: str | None = None
    people: bool = True
    slip: float = 0.0
    time_limit: float | None = None  # simulated s; default: :func:`time_limit` of the model
    sim: dict[str, Any] = field(default_factory=dict)
    oracle: tuple[int, float, float, float] | None = None
    link: str | None = None  # "zenoh": a real robot over its link in the simulator's place
    connect: tuple[str, ...] = ()  # the link's endpoints (default: the graph's, loopback)
    truth: bool = False  # the robot publishes a ground-truth pose (else: odometry from start)
    foxglove: int | None = None  # serve the trial's topics to Foxglove on this port
    sequencer: str = DEFAULT_SEQUENCER  # the FSM run by its guards (fsm) or its belief (filter)
    foxglove_teleop: bool = False  # its clients may drive (through the drive's arbiter)
    realtime: bool | None = None  # paced to the wall clock; None: when someone watches (foxglove)
    network: Path | None = None  # a network file in ``fsm``'s place: go to ``goals`` over it
    goals: tuple[str, ...] = ()  # the places to go to, in turn
    loops: int = 1  # rounds of ``goals`` (0: until stopped)
    target: tuple[float, float] | None = None  # where success is judged (default: the route's)

    @property
    def model(self) -> Path:
        return Path(self.fsm).parent


def time_limit(ex: ExemplarPath) -> float:
    """Simulated seconds a trial may take: 2.5x the demonstrations' duration plus 20 s."""
    return 2.5 * len(ex.motor) * ex.tau + 20.0


def trial_graph(spec: TrialSpec) -> Graph:
    """The graph of one trial: the repeat graph (or a baseline in the sequencer's place) with the
    trial's settings, and its judge."""
    if spec.link is not None:
        return _link_graph(spec)
    graph = GraphBuilder.load(REPEAT_GRAPH).rename(f"trial-{spec.policy}")
    graph.set_params(
        "simulator",
        world=spec.world,
        route=spec.route,
        seed=int(spec.seed),
        people=spec.people,
        slip=float(spec.slip),
        start=None if spec.start is None else [float(v) for v in spec.start],
    )
    if spec.lighting is not None:
        graph.set_params("simulator", lighting=spec.lighting)
    else:
        graph.unset_params("simulator", "lighting")  # the route's own
    graph.set_params("simulator", **spec.sim)
    if spec.policy in (Policy.LEARNED, Policy.DISTANCE_CHAIN):
        graph.set_params("sequencer", **sequencer_params(spec))
        if spec.network is not None:
            graph.unset_params("sequencer", "fsm")
    else:
        _baseline(graph, spec)
    if "features" in graph.agents:
        graph.set_rate("features", 1.0 / _tau(spec))
    graph.set_robot(spec.robot)
    rates = graph.params_of("simulator").get("rates", {})
    graph.set_params("simulator", rates={**rates, "pose": POSE_RATE})
    if spec.realtime or (spec.realtime is None and spec.foxglove is not None):
        graph.set_params("simulator", realtime=True)
    _judge(graph, spec, "simulator/pose")
    return _with_foxglove(graph, spec)


def sequencer_params(spec: TrialSpec) -> dict[str, Any]:
    """The learned FSM's sequencer's parameters for a trial: the one place a trial sets them
    (a network run's: the network, its goals and rounds, in the FSM's place)."""
    if spec.network is not None:
        return {
            "network": str(Path(spec.network).resolve()),
            "goals": list(spec.goals),
            "loops": int(spec.loops),
            "sequencer": "filter",
        }
    params: dict[str, Any] = {
        "fsm": str(Path(spec.fsm).resolve()),
        "start": spec.start_state,
        "sequencer": spec.sequencer,
    }
    if spec.link is None:
        params["guards"] = spec.policy is Policy.LEARNED
    return params


def _judge(graph: GraphBuilder, spec: TrialSpec, pose: str) -> None:
    """The judge that ends the trial at its time limit or when the robot stalls at ``pose``."""
    limit = _limit(spec)
    graph.add(
        "judge",
        "judge",
        rate=2.0,
        params={"time_limit": limit, "stall_time": STALL_TIME, "stall_distance": STALL_DISTANCE},
        inputs={"pose": pose},
    )


def _limit(spec: TrialSpec) -> float:
    """The trial's time limit: the spec's, else :func:`time_limit` of the model; a network
    run's, 2.5x every route's demonstrated duration for each round of goals, plus 20 s (no
    errand drives a route twice in a round)."""
    if spec.time_limit is not None:
        return spec.time_limit
    if spec.network is not None:
        from sequencer.network.network_file import read_network

        net = read_network(spec.network)
        once = sum(s.duration["mean"] for r in net.routes for s in r.spec.states)
        return 2.5 * once * max(spec.loops, 1) * max(len(spec.goals), 1) + 20.0
    return time_limit(read_exemplar(spec.model))


def _tau(spec: TrialSpec) -> float:
    """The sample period the features are computed at: the FSM's, or the network's routes'."""
    if spec.network is not None:
        from sequencer.network.network_file import read_network

        return read_network(spec.network).routes[0].spec.tau
    return read_fsm(spec.fsm).tau


def _link_graph(spec: TrialSpec) -> Graph:
    """The repeat graph of a real robot: its link in the simulator's place, on the wall clock
    (the time limit is then the robot's seconds); the pose watched is the link's."""
    from sims.world_file import load_world

    if spec.link not in LINK_GRAPHS:
        raise ImaError(
            f"unknown link '{spec.link}'", key="--link", hint=f"links: {', '.join(LINK_GRAPHS)}"
        )
    if spec.policy is not Policy.LEARNED:
        raise ImaError("over a link only the learned FSM drives", key="--policy")
    graph = GraphBuilder.load(LINK_GRAPHS[spec.link]).rename(f"trial-{spec.link}")
    if spec.connect:
        graph.set_params("link", connect=list(spec.connect))
    start = spec.start or load_world(spec.world).route(spec.route).start
    graph.set_params("link", truth=spec.truth, start=[float(v) for v in start])
    graph.set_rate("features", 1.0 / _tau(spec))
    graph.set_params("sequencer", **sequencer_params(spec))
    if spec.network is not None:
        graph.unset_params("sequencer", "fsm")
    graph.set_robot(spec.robot)
    _judge(graph, spec, "link/pose")
    return _with_foxglove(graph, spec)


def _with_foxglove(graph: GraphBuilder, spec: TrialSpec) -> Graph:
    if spec.foxglove is not None:
        from agents.environment.foxglove import attach_foxglove

        attach_foxglove(graph, spec.foxglove, teleop=spec.foxglove_teleop)
    return graph.build()


def world_ref(world: str) -> str:
    """How a recording or an FSM file names a world: a built-in's name, else its file's
    absolute path (so the file is found again from anywhere)."""
    path = Path(world)
    return str(path.resolve()) if path.suffix in (".yaml", ".yml") else world


def _baseline(graph: GraphBuilder, spec: TrialSpec) -> None:
    """The sequencer's place taken by a baseline policy. The open-loop replay sees nothing; the
    odometry baseline keeps the features, to find where on the route it was put down as the
    learned FSM does (or is told by the ``oracle``)."""
    params: dict[str, Any] = {"exemplar": str(spec.model.resolve())}
    inputs: dict[str, str] = {}
    if spec.policy is Policy.ODOMETRY:
        inputs = {"odom": "simulator/odom", "laser": "simulator/laser"}
        if spec.oracle is not None:
            row, *offset = spec.oracle
            params.update(localise="oracle", row=int(row), offset=[float(v) for v in offset])
        else:
            inputs["features"] = "features/features"
            params.update(localise="features", fsm=str(Path(spec.fsm).resolve()))
            params["start"] = spec.start_state
    graph.rewire("sequencer/cmd", "policy/cmd")
    graph.remove("sequencer")  # and the inputs it fed: a baseline has no states to say
    if spec.policy is Policy.REPLAY or spec.oracle is not None:
        graph.remove("features")
    graph.add("policy", BASELINE_KINDS[spec.policy], rate=10, params=params, inputs=inputs)
    if "features" not in graph.agents:
        rates = graph.params_of("simulator").get("rates", {})
        graph.set_params(
            "simulator", camera=False, rates={**rates, "camera": 0.0, "dmu": 0.0, "compass": 0.0}
        )


# --- watching a trial --------------------------------------------------------------------------


@dataclass
class Watch:
    """What a trial's outputs said: the true pose, contacts, the sequencer's state changes."""

    on_change: Callable[[StateChange], None] | None = None
    poses: list[tuple[float, float, float, float]] = field(default_factory=list)  # t, x, y, th
    collisions: int = 0
    changes: list[StateChange] = field(default_factory=list)
    beliefs: list[tuple[float, dict[str, float]]] = field(default_factory=list)  # t, p by state

    def taps(self, graph: Graph) -> dict[str, Callable[[Message], None]]:
        robot = "simulator" if "simulator" in graph.agents else "link"
        out: dict[str, Callable[[Message], None]] = {f"{robot}/pose": self.pose}
        if "contact" in graph.agents[robot].cls.outputs:
            out[f"{robot}/contact"] = self.contact
        if "sequencer" in graph.agents:
            out["sequencer/state"] = self.state
        return out

    def pose(self, msg: Message) -> None:
        if isinstance(msg, Pose2D):
            self.poses.append((msg.header.stamp, msg.x, msg.y, msg.theta))

    def contact(self, msg: Message) -> None:
        if isinstance(msg, Contact) and msg.active:
            self.collisions += 1

    def state(self, msg: Message) -> None:
        if isinstance(msg, StateEvent) and not msg.trigger:
            belief = msg.evidence.get("belief")  # the filter sequencer's heartbeat
            stamp = msg.header.stamp
            due = not self.beliefs or stamp - self.beliefs[-1][0] >= BELIEF_PERIOD
            if due and isinstance(belief, dict) and isinstance(belief.get("p"), dict):
                self.beliefs.append((stamp, {k: float(v) for k, v in belief["p"].items()}))
        if isinstance(msg, StateEvent):
            change = state_change(msg)
            if change is not None:
                self.changes.append(change)
                if self.on_change is not None:
                    self.on_change(change)

    @property
    def trajectory(self) -> np.ndarray:
        """(N, 3) true poses in time order."""
        rows = sorted(self.poses)
        return np.asarray([r[1:] for r in rows], dtype=float).reshape(-1, 3)

    @property
    def stamped(self) -> np.ndarray:
        """(N, 4) true poses in time order, each with its stamp first (t, x, y, theta)."""
        return np.asarray(sorted(self.poses), dtype=float).reshape(-1, 4)


@dataclass
class TrialRun:
    """One trial as it went: how it ended, where the robot went and what the FSM said."""

    spec: TrialSpec
    ending: Ending
    stop: Stop
    trajectory: np.ndarray
    changes: list[StateChange]
    collisions: int
    time: float  # simulated s
    wall_seconds: float
    target: tuple[float, float]
    checkpoint: tuple[float, float] | None = None  # a loop's point to pass (Route.checkpoint)
    beliefs: list[tuple[float, dict[str, float]]] = field(default_factory=list)  # the filter's
    stamped: np.ndarray = field(default_factory=lambda: np.empty((0, 4)))  # t, x, y, theta

    @property
    def final(self) -> Pose | None:
        if not len(self.trajectory):
            return None
        x, y, theta = self.trajectory[-1]
        return float(x), float(y), float(theta)

    @property
    def final_error(self) -> float:
        f = self.final
        return math.inf if f is None else math.hypot(f[0] - self.target[0], f[1] - self.target[1])

    @property
    def success(self) -> bool:
        """Within :data:`SUCCESS_RADIUS` of the route's target when the run ended (and, on a
        route that ends where it started, having passed within it of the route's checkpoint)."""
        return self.final_error <= SUCCESS_RADIUS and self.passed_checkpoint

    @property
    def passed_checkpoint(self) -> bool:
        """Whether the run came within :data:`SUCCESS_RADIUS` of the route's checkpoint (true
        on a route that has none)."""
        if self.checkpoint is None:
            return True
        if not len(self.trajectory):
            return False
        gaps = np.hypot(*(self.trajectory[:, :2] - np.asarray(self.checkpoint)).T)
        return bool(gaps.min() <= SUCCESS_RADIUS)

    @property
    def end_state(self) -> str:
        """The state the FSM was in at the end ("" for a baseline, which has none)."""
        return self.changes[-1].state if self.changes else ""

    @property
    def report(self) -> str:
        return str(self.stop)


def run_trial(
    spec: TrialSpec,
    processes: bool = False,
    on_change: Callable[[StateChange], None] | None = None,
    output: TextIO | None = None,
) -> TrialRun:
    """Run one trial; ``on_change`` hears each state change as it happens. As processes, the
    launcher's own output (the agents' warnings and errors) goes to ``output``."""
    from sims.world_file import load_world

    route = load_world(spec.world).route(spec.route, key="--route")
    graph = trial_graph(spec)
    limit = float(graph.agents["judge"].params.time_limit)
    watch = Watch(on_change)
    wall0 = time.monotonic()
    if processes:
        stop, duration = _processes(graph, watch, limit, output)
    else:
        run = run_inline(graph, watch.taps(graph), max_time=limit + 5.0)  # the judge ends it first
        stop, duration = run.stop, run.time
    if graph.clock == "wall":  # a robot's run: its seconds from the first pose to the last
        stamps = [p[0] for p in watch.poses]
        duration = max(stamps) - min(stamps) if stamps else 0.0
    return TrialRun(
        spec=spec,
        ending=ending_of(stop),
        stop=stop,
        trajectory=watch.trajectory,
        stamped=watch.stamped,
        changes=watch.changes,
        beliefs=watch.beliefs,
        collisions=watch.collisions,
        time=duration,
        wall_seconds=time.monotonic() - wall0,
        target=spec.target if spec.target is not None else route.target,
        checkpoint=route.checkpoint if spec.target is None else None,
    )


@dataclass
class InlineRun:
    """A graph run in one process: how it ended, its graph seconds and its agents (torn down,
    what they kept still there to read: a recorder's writer, an operator's outcome)."""

    stop: Stop
    time: float
    agents: dict[str, Agent]


def run_inline(
    graph: Graph,
    taps: Mapping[str, Callable[[Message], None]],
    *,
    max_time: float | None,
    paced: bool = False,
    progress: Callable[[float], None] | None = None,
) -> InlineRun:
    """Run a graph in one process with its outputs tapped: a trial of a taught route, and each
    teaching trial, run here.

    Args:
        graph: the graph (a simulated clock runs as fast as it can, unless ``paced``).
        taps: ``agent/output`` -> what hears each of its messages.
        max_time: graph seconds after which it ends (None: when an agent stops it).
        paced: hold the simulated clock to the wall clock (a person drives it).
        progress: hears the graph time after every step.

    Returns:
        How it ended, when, and its agents.
    """
    wall0 = time.monotonic()
    with InlineRunner(graph) as runner:
        for address, callback in taps.items():
            runner.subscribe(address, callback)

        def step() -> bool:
            if paced:
                delay = wall0 + runner.time - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
            if progress is not None:
                progress(runner.time)
            return False

        watched = paced or progress is not None
        stop = runner.run(until=step if watched else None, max_time=max_time)
        return InlineRun(stop, runner.time, dict(runner.agents))


def _processes(
    graph: Graph, watch: Watch, limit: float, output: TextIO | None
) -> tuple[Stop, float]:
    problems = _Problems(output if output is not None else sys.stderr)
    taps = watch.taps(graph)
    launcher = Launcher(graph, problems, watched=taps)  # type: ignore[arg-type]
    tap = Tap(launcher.ends)
    for address, callback in taps.items():
        tap.subscribe(address, callback)
    with tap:
        # lockstep runs faster than real time, rarely slower: the judge ends the run on
        # simulated time, the wall limit only catches a graph that hangs
        result = launcher.run(timeout=3.0 * limit + 60.0)
        time.sleep(0.2)  # the last messages on their way to the tap
    duration = max((p[0] for p in watch.poses), default=0.0)
    return result.stop, duration


class _Problems(io.TextIOBase):
    """The launcher's output cut to what a person running a trial needs: problems."""

    def __init__(self, out: TextIO) -> None:
        super().__init__()
        self.out = out

    def write(self, text: str) -> int:
        for line in text.splitlines():
            if any(w in line for w in ("ERROR", "WARNING", "Traceback", "[ima]")):
                self.out.write(line + "\n")
        return len(text)

    def flush(self) -> None:
        self.out.flush()

    def writable(self) -> bool:
        return True
