"""``ima run``: drive a taught route once with its learned FSM, in the simulated world.

Loads the built-in ``sim-repeat`` graph with the world, route, start, seed and FSM file of
the run, launches it as one ZeroMQ process per agent (``--inline``: all in this process,
deterministic) and prints the FSM's states as they change, then the ground-truth distance from
where the robot stopped to the route's target. The world defaults to the one the FSM was taught
in, the route to its route; giving another world (``fgh2``) repeats the route on a similar floor.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from agents.sequence.fsm_agent import describe
from commands.teach import REACH_TOLERANCE
from ima.errors import ImaError
from ima.graph import Graph, builtin_graph, load_graph
from ima.messages import Message, Pose2D, StateEvent
from sequencer.fsm.spec import read_fsm
from sims.world_file import load_world

REPEAT_GRAPH = builtin_graph("sim-repeat")


@dataclass(frozen=True)
class RunPlan:
    """One autonomous run: which FSM, in which world, from where, with which seed."""

    fsm: Path
    world: str | None = None  # default: the FSM's world
    route: str | None = None  # default: the FSM's route
    seed: int = 0
    start: tuple[float, float, float] | None = None  # default: the route's start pose
    start_state: str = "initial"
    inline: bool = False
    time_limit: float | None = None  # graph seconds; default: 3x the route's demonstrations
    graph: Path = REPEAT_GRAPH
    overrides: dict[str, dict[str, Any]] = field(default_factory=dict)


@dataclass
class RunResult:
    reason: str
    exit_code: int
    final: tuple[float, float, float] | None
    target: tuple[float, float]
    error: float
    reached: bool
    states: list[str] = field(default_factory=list)


def repeat_graph(plan: RunPlan, trace: Path | None = None) -> tuple[Graph, tuple[float, float]]:
    """The repeat graph of ``plan`` and the target of its route."""
    spec = read_fsm(plan.fsm)
    world = load_world(plan.world or spec.world)
    route_name = plan.route or spec.route
    route = world.route(route_name)
    sim: dict[str, Any] = {"world": world.name, "route": route_name, "seed": plan.seed}
    if plan.start is not None:
        sim["start"] = list(plan.start)
    if trace is not None:
        sim["trace"] = str(trace)
    overrides: dict[str, dict[str, Any]] = {
        "simulator": sim,
        "features": {"rate": 1.0 / spec.tau},
        "sequencer": {"fsm": str(Path(plan.fsm).resolve()), "start": plan.start_state},
    }
    for agent, values in plan.overrides.items():
        overrides.setdefault(agent, {}).update(values)
    return load_graph(plan.graph, overrides=overrides), route.target


def time_limit(plan: RunPlan) -> float:
    """Three times the demonstrations' longest durations, summed over the states, plus 30 s."""
    if plan.time_limit is not None:
        return plan.time_limit
    spec = read_fsm(plan.fsm)
    return 3.0 * sum(s.duration["max"] for s in spec.states) + 30.0


def run_route(plan: RunPlan, out: TextIO | None = None) -> RunResult:
    """Drive the route once; state changes go to ``out`` as they happen."""
    out = out if out is not None else sys.stdout
    states: list[str] = []
    with tempfile.TemporaryDirectory(prefix="ima-run-") as tmp:
        trace = None if plan.inline else Path(tmp) / "trace.csv"
        graph, target = repeat_graph(plan, trace)
        limit = time_limit(plan)
        if plan.inline:
            reason, code, final = _inline(graph, limit, out, states)
        else:
            reason, code, final = _processes(graph, limit, out, states, trace)  # type: ignore[arg-type]
    error = math.inf if final is None else math.hypot(final[0] - target[0], final[1] - target[1])
    return RunResult(reason, code, final, target, error, error <= REACH_TOLERANCE, states)


def _inline(
    graph: Graph, limit: float, out: TextIO, states: list[str]
) -> tuple[str, int, tuple[float, float, float] | None]:
    from ima.inline import InlineRunner

    last: list[Pose2D] = []

    def on_pose(msg: Message) -> None:
        if isinstance(msg, Pose2D):
            last[:] = [msg]

    def on_state(msg: Message) -> None:
        if isinstance(msg, StateEvent):
            line = describe(msg)
            if line is not None:
                states.append(line)
                print(line, file=out, flush=True)

    with InlineRunner(graph) as runner:
        runner.subscribe("simulator/pose", on_pose)
        runner.subscribe("sequencer/state", on_state)
        reason = runner.run(max_time=limit)
        seq = runner.agents["sequencer"]
        code = 0 if getattr(seq, "done", None) is not None else 1
    final = (last[0].x, last[0].y, last[0].theta) if last else None
    return reason, code, final


class _StateLines:
    """The launcher's output, reduced to the sequencer's state lines and the graph's own."""

    def __init__(self, out: TextIO, states: list[str]) -> None:
        self.out = out
        self.states = states
        self._lock = threading.Lock()

    def write(self, text: str) -> int:
        for line in text.splitlines():
            if line.startswith("[sequencer]") and " t=" in line:
                line = line.split(" t=", 1)[1]
                with self._lock:
                    self.states.append("t=" + line)
                print("t=" + line, file=self.out, flush=True)
            elif line.startswith("[ima]") or "ERROR" in line or "Traceback" in line:
                print(line, file=self.out, flush=True)
        return len(text)

    def flush(self) -> None:
        self.out.flush()


def _processes(
    graph: Graph, limit: float, out: TextIO, states: list[str], trace: Path
) -> tuple[str, int, tuple[float, float, float] | None]:
    from ima.launcher import run_graph

    # the launcher's timeout is wall time; lockstep runs faster than real time, rarely slower
    result = run_graph(graph, timeout=limit, output=_StateLines(out, states))  # type: ignore[arg-type]
    final = None
    if trace.exists():
        rows = np.atleast_2d(np.loadtxt(trace, delimiter=",", comments="#"))
        if rows.size:
            final = (float(rows[-1, 2]), float(rows[-1, 3]), float(rows[-1, 4]))
    done = result.exit_code == 0 and "route done" in result.reason
    return result.reason, 0 if done else 1, final


def _parse_pose(text: str) -> tuple[float, float, float]:
    try:
        x, y, theta = (float(v) for v in text.split(","))
    except ValueError:
        raise ImaError(f"--start expects x,y,theta, got '{text}'", key="--start") from None
    return x, y, theta


def _run(args: argparse.Namespace) -> int:
    plan = RunPlan(
        fsm=Path(args.fsm),
        world=args.world,
        route=args.route,
        seed=args.seed,
        start=None if args.start is None else _parse_pose(args.start),
        start_state=args.start_state,
        inline=args.inline,
        time_limit=args.time_limit,
    )
    spec = read_fsm(plan.fsm)
    where = "inline" if plan.inline else "as processes"
    print(
        f"repeating {plan.world or spec.world}/{plan.route or spec.route} with {plan.fsm} "
        f"({len(spec.states)} states), seed {plan.seed}, {where}",
        flush=True,
    )
    res = run_route(plan)
    print(f"[ima] {res.reason}")
    if res.final is None:
        print("no ground-truth pose was received", file=sys.stderr)
        return 1
    x, y, _ = res.final
    verdict = "reached" if res.reached else "missed"
    print(
        f"final position ({x:.2f}, {y:.2f}); target ({res.target[0]:.2f}, {res.target[1]:.2f}): "
        f"{res.error:.2f} m ({verdict}, tolerance {REACH_TOLERANCE} m)"
    )
    return 0 if res.exit_code == 0 and res.reached else 1


def register(subparsers: Any) -> None:
    p = subparsers.add_parser("run", help="drive a taught route once with its learned FSM")
    p.add_argument("--fsm", required=True, help="FSM file written by `ima learn`")
    p.add_argument("--world", default=None, help="world to drive in (default: the FSM's)")
    p.add_argument("--route", default=None, help="route whose start and target to use")
    p.add_argument("--seed", type=int, default=0, help="simulator seed")
    p.add_argument("--start", default=None, metavar="X,Y,THETA", help="start pose (m, m, rad)")
    p.add_argument(
        "--start-state",
        default="initial",
        help="initial | auto (where the live features best match the learned ones) | a state name",
    )
    p.add_argument("--inline", action="store_true", help="all agents in one process")
    p.add_argument("--time-limit", type=float, default=None, help="graph seconds before giving up")
    p.set_defaults(func=_run)
