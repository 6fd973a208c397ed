"""``ima teach``: record teaching trials of a route in simulation, one MCAP file per trial.

Step 1 of the method: the route is driven several times while everything is recorded. Each
scripted trial runs the teach graph inline in lockstep, as fast as the machine goes and the same
to the bit for a seed; trial ``i`` gets seed ``seed + i`` (simulator noise and operator habits)
and starts at the route's start moved by a small seeded perturbation, so the trials are
"essentially the same, yet non-identical" (thesis Fig. 49). ``--keyboard`` runs the keyboard
graph inline paced to the wall clock, so a person drives from this terminal.

A scripted operator never gives up, so every trial has a time limit (3x the route's length at
the trial's cruise speed, a fraction of the robot's own top speed, or ``--time-limit``); a trial
that hits it is reported, not hidden.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, TextIO

import numpy as np

from agents.environment.foxglove import attach_foxglove
from agents.sequence.operator import robot_operator, teach_time_limit
from commands.arguments import seed
from commands.harness.trial import SUCCESS_RADIUS, Watch, run_inline, world_ref
from commands.live_flags import add_live_flags
from commands.progress import Progress
from commands.teach_link import record_link_trial
from ima.builder import GraphBuilder
from ima.errors import ImaError
from ima.geometry import path_length
from ima.graph import Graph, builtin_graph
from ima.robot import load_robot
from sims.operator_styles import OPERATOR_STYLES
from sims.world import Route, World
from sims.world_file import load_world

SCRIPTED_GRAPH = builtin_graph("sim-teach")
KEYBOARD_GRAPH = builtin_graph("keyboard-teleop")
SENSOR_RATE = 3.0  # Hz: what the thesis logged every sensor at
EYE_RATE = 10.0  # Hz: the pose the operator watches
SAMPLE_PERIOD = 1.0 / SENSOR_RATE


@dataclass(frozen=True)
class TeachPlan:
    """What to record: which route, how many trials, driven by whom, written where."""

    world: str = "fgh3"
    route: str = "route1"
    trials: int = 5
    operator: str = "careful"
    out: Path = Path("data/route1")
    seed: int = 0
    lighting: str | None = None
    keyboard: bool = False
    graph: Path | None = None
    start_sd: tuple[float, float] = (0.05, math.radians(2.0))  # m along/across, rad of heading
    time_limit: float | None = None
    camera: bool = True
    overwrite: bool = False
    robot: str = "scooter"
    export: str | None = None  # "rosbag2": each trial also as a rosbag2 folder under out/rosbag2
    export_storage: str = "mcap"
    link: str | None = None  # "zenoh": a real robot over its ROS 2 link, in real time
    connect: tuple[str, ...] = ()
    truth: bool = False  # the robot publishes a ground-truth pose on /pose
    foxglove: int | None = None  # serve the trial live on this port
    origin: str | None = None  # --from: the place the route starts at
    destination: str | None = None  # --to: the place it ends at

    def places(self) -> dict[str, str]:
        """``from`` and ``to`` for a recording's metadata, when the plan names them."""
        if self.origin is None or self.destination is None:
            return {}
        return {"from": self.origin, "to": self.destination}


@dataclass
class TrialResult:
    """How one trial went: duration, whether the operator stopped at the target, how close."""

    index: int
    path: str
    seed: int
    outcome: str  # "reached", "stopped short", "timed out", "ended by the operator"
    reached: bool
    duration: float
    distance_to_target: float
    start: list[float]
    messages: int = 0
    megabytes: float = 0.0
    gaps: int = 0
    reason: str = ""
    path_length: float = 0.0
    wall_seconds: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)

    def line(self) -> str:
        return (
            f"{Path(self.path).name}  seed {self.seed:<4d} {self.duration:6.1f} s  "
            f"{self.outcome:<21s} {self.distance_to_target:5.2f} m from target  "
            f"({self.messages} messages, {self.megabytes:.1f} MB, {self.gaps} gaps, "
            f"{self.wall_seconds:.1f} s wall)"
        )


def start_pose(route: Route, seed: int, sd: tuple[float, float]) -> tuple[float, float, float]:
    """The route's start moved by a small seeded error along, across and in heading."""
    rng = np.random.default_rng([seed, 0x5EED])
    x, y, theta = route.start
    along, across = rng.normal(0.0, sd[0], 2)
    dtheta = float(rng.normal(0.0, sd[1]))
    c, s = math.cos(theta), math.sin(theta)
    return (
        float(x + along * c - across * s),
        float(y + along * s + across * c),
        float(theta + dtheta),
    )


def trial_graph(
    plan: TeachPlan, world: World, route: Route, index: int
) -> tuple[Graph, dict[str, Any]]:
    """The teach graph of trial ``index`` and the metadata its recording carries."""
    seed = plan.seed + index
    keyboard = plan.keyboard
    start = route.start if keyboard else start_pose(route, seed, plan.start_sd)
    lighting = plan.lighting or route.lighting
    world.lighting(lighting)  # an unknown lighting fails here, naming the known ones
    path = plan.out / f"trial_{index:03d}.mcap"
    robot = load_robot(plan.robot)
    rates = dict.fromkeys(robot.present, SENSOR_RATE)
    if plan.export == "rosbag2":  # a bag for ROS tools: each sensor at its description's rate
        rates = {s: float(getattr(getattr(robot.sensors, s), "rate", SENSOR_RATE))
                 for s in robot.present}  # fmt: skip
    rates["pose"] = EYE_RATE
    meta: dict[str, Any] = {
        "start": list(start),
        "route_start": list(route.start),
        "target": list(route.target),
        "sensor_rates": rates,
        "mode": "keyboard, real time" if keyboard else "scripted, lockstep",
        **plan.places(),
    }
    overrides: dict[str, dict[str, Any]] = {
        "simulator": {
            "world": plan.world,
            "route": plan.route,
            "start": list(start),
            "seed": seed,
            "lighting": lighting,
            "rates": rates,
            "camera": plan.camera,
        },
        "recorder": {
            "path": str(path),
            "world": world_ref(plan.world),
            "route": plan.route,
            "lighting": lighting,
            "seed": seed,
            "operator": "keyboard" if keyboard else plan.operator,
            "trial": index,
            "sample_period": SAMPLE_PERIOD,
            "metadata": meta,
        },
    }
    if not keyboard:
        operator = robot_operator(route, plan.operator, seed, plan.robot)
        limit = plan.time_limit or teach_time_limit(route, operator)
        meta["operator_habits"] = operator.habits
        meta["time_limit"] = limit
        overrides["operator"] = {
            "world": plan.world,
            "route": plan.route,
            "style": plan.operator,
            "seed": seed,
            "time_limit": limit,
        }
    graph_file = plan.graph or (KEYBOARD_GRAPH if keyboard else SCRIPTED_GRAPH)
    if not graph_file.exists():
        raise ImaError(
            "teach graph not found", file=graph_file, hint="give one with --graph FILE.yaml"
        )
    return GraphBuilder.load(graph_file, overrides).set_robot(plan.robot).build(), meta


def record_trial(
    plan: TeachPlan,
    world: World,
    route: Route,
    index: int,
    progress: Callable[[str], None] | None = None,
) -> TrialResult:
    if plan.link is not None:
        return _record_over_link(plan, world, route, index, progress)
    graph, meta = trial_graph(plan, world, route, index)
    if plan.foxglove is not None:
        watched = attach_foxglove(GraphBuilder.from_graph(graph), plan.foxglove)  # to watch
        watched.pace()  # a person watches: in real time
        graph = watched.build()
    seed = plan.seed + index
    watch = Watch()
    label = f"trial {index + 1}/{plan.trials}"

    def step(t: float) -> None:
        if progress is not None and watch.poses:
            _, x, y, _ = watch.poses[-1]
            d = math.hypot(x - route.target[0], y - route.target[1])
            progress(f"{label}  t {t:6.1f} s  {d:5.1f} m to go")

    limit = meta.get("time_limit") or plan.time_limit
    wall0 = time.monotonic()
    run = run_inline(
        graph,
        {"simulator/pose": watch.pose},  # the harness's own watch on the true pose
        max_time=None if limit is None else limit + 5.0,  # the operator's limit comes first
        paced=plan.keyboard,  # a person drives: the simulated clock held to the wall clock
        progress=step,
    )
    reason, duration = run.stop, run.time  # a Stop: its words go in the record
    operator = run.agents.get("operator")
    writer = run.agents["recorder"].writer  # type: ignore[attr-defined]
    poses = [(x, y) for _, x, y, _ in watch.poses]
    distance = math.inf
    if poses:
        distance = math.hypot(poses[-1][0] - route.target[0], poses[-1][1] - route.target[1])
    xy = np.array(poses).reshape(-1, 2)
    length = path_length(xy)
    close = distance <= SUCCESS_RADIUS
    if plan.keyboard:
        outcome = "reached" if close else "ended by the operator"
    else:
        stopped = getattr(operator, "outcome", "") == "stopped"
        outcome = "timed out" if not stopped else ("reached" if close else "stopped short")
    return TrialResult(
        index=index,
        path=str(writer.path),
        seed=seed,
        outcome=outcome,
        reached=outcome == "reached",
        duration=duration,
        distance_to_target=distance,
        start=meta["start"],
        messages=writer.message_count,
        megabytes=writer.bytes_written / 1e6,
        gaps=len(writer.gaps),
        reason=str(reason),
        path_length=length,
        wall_seconds=time.monotonic() - wall0,
    )


def _record_over_link(
    plan: TeachPlan,
    world: World,
    route: Route,
    index: int,
    progress: Callable[[str], None] | None,
) -> TrialResult:
    meta, poses, writer, ended, wall = record_link_trial(plan, world, route, index, progress)
    distance = math.inf
    if poses:
        distance = math.hypot(poses[-1][0] - route.target[0], poses[-1][1] - route.target[1])
    xy = np.array(poses).reshape(-1, 2)
    length = float(np.hypot(*np.diff(xy, axis=0).T).sum()) if len(xy) > 1 else 0.0
    close = distance <= SUCCESS_RADIUS
    stopped = ended == "the operator stopped"
    outcome = ("reached" if close else "stopped short") if stopped else ended
    return TrialResult(
        index=index,
        path=str(writer.path),
        seed=plan.seed + index,
        outcome=outcome,
        reached=outcome == "reached",
        duration=wall,
        distance_to_target=distance,
        start=meta["start"],
        messages=writer.message_count,
        megabytes=writer.bytes_written / 1e6,
        gaps=len(writer.gaps),
        reason=ended,
        path_length=length,
        wall_seconds=wall,
    )


def teach(plan: TeachPlan, stream: TextIO | None = None) -> list[TrialResult]:
    """Record every trial of ``plan``; a summary line per trial goes to ``stream``."""
    out = stream if stream is not None else sys.stdout
    if plan.trials < 1:
        raise ImaError(f"--trials {plan.trials}: record at least one trial", key="--trials")
    if plan.link is None and not plan.keyboard and plan.operator not in OPERATOR_STYLES:
        raise ImaError(
            f"unknown operator style '{plan.operator}'",
            key="--operator",
            hint=f"styles: {', '.join(OPERATOR_STYLES)}; or --keyboard to drive yourself",
        )
    world = load_world(plan.world)
    if (plan.origin is None) != (plan.destination is None):
        raise ImaError(
            "--from and --to go together", key="--from", hint="give both places, or --route"
        )
    if plan.origin is not None and plan.destination is not None and plan.link is None:
        route = world.route_between(plan.origin, plan.destination)
        plan = replace(plan, route=route.name)
    else:
        route = world.route(plan.route, key="--route")
    existing = sorted(plan.out.glob("trial_*.mcap")) if plan.out.is_dir() else []
    if existing and not plan.overwrite:
        raise ImaError(
            f"{len(existing)} recording(s) already in the folder",
            file=plan.out,
            hint="choose another --out, or pass --overwrite to replace them",
        )
    who = "keyboard (you)" if plan.keyboard else f"scripted operator '{plan.operator}'"
    if plan.link is not None:
        teleop = "the Foxglove app" if plan.foxglove is not None else "the robot's teleop topic"
        who = f"{plan.link} link, teleop from {'the keyboard (you)' if plan.keyboard else teleop}"
    out.write(
        f"teaching {world.name}/{route.name} ({route.length:.1f} m, {route.description}): "
        f"{plan.trials} trial(s), {who}, into {plan.out}\n"
    )
    if plan.keyboard:
        out.write("drive with the arrow keys or WASD, space stops, q ends the trial\n")
    out.flush()
    results = []
    with Progress(plan.trials, "teach", out, quiet=plan.keyboard, unit="trial") as progress:
        for i in range(plan.trials):
            result = record_trial(plan, world, route, i, None if plan.keyboard else progress.note)
            progress.advance()
            progress.write(result.line())
            results.append(result)
    reached = sum(r.reached for r in results)
    out.write(f"{reached}/{len(results)} trial(s) reached the target\n")
    if plan.export == "rosbag2":
        from ima.recording.rosbag2 import export_rosbag2

        for r in results:
            bag = plan.out / "rosbag2" / Path(r.path).stem
            export_rosbag2(r.path, bag, storage=plan.export_storage)
            r.extra["rosbag2"] = str(bag)
            out.write(f"{Path(r.path).name} -> {bag} (rosbag2, {plan.export_storage})\n")
    plan_values = {k: str(v) if isinstance(v, Path) else v for k, v in asdict(plan).items()}
    summary = {"plan": plan_values, "trials": [asdict(r) for r in results]}
    plan.out.mkdir(parents=True, exist_ok=True)
    (plan.out / "teach.json").write_text(json.dumps(summary, indent=1, default=str) + "\n")
    return results


def _run(args: argparse.Namespace) -> int:
    plan = TeachPlan(
        world=args.world,
        route=args.route or TeachPlan.route,
        origin=args.origin,
        destination=args.destination,
        robot=args.robot,
        trials=args.trials,
        operator=args.operator,
        out=Path(args.out),
        seed=args.seed,
        lighting=args.lighting,
        keyboard=args.keyboard,
        graph=Path(args.graph) if args.graph else None,
        time_limit=args.time_limit,
        camera=not args.no_camera,
        overwrite=args.overwrite,
        export=args.export,
        export_storage=args.export_storage,
        link=args.link,
        connect=tuple(args.connect),
        truth=args.truth,
        foxglove=args.foxglove,
    )
    results = teach(plan)
    return 0 if all(r.reached for r in results) or plan.keyboard else 1


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "teach",
        help="record teaching trials of a route in simulation (scripted or keyboard)",
        description=__doc__.split("\n\n")[0] if __doc__ else None,
    )
    p.add_argument("--world", default="fgh3", help="built-in world name or world file")
    which = p.add_mutually_exclusive_group()
    which.add_argument("--route", default=None, help="route of the world to teach (route1)")
    which.add_argument(
        "--from",
        dest="origin",
        metavar="PLACE",
        default=None,
        help="with --to: teach the world's route from this place (with --link: the name recorded)",
    )
    p.add_argument(
        "--to", dest="destination", metavar="PLACE", default=None, help="the route's end place"
    )
    p.add_argument("--robot", default="scooter", help="built-in robot or description file")
    p.add_argument("--trials", type=int, default=5, help="how many trials to record")
    p.add_argument(
        "--operator",
        default="careful",
        help=f"scripted operator style ({', '.join(OPERATOR_STYLES)})",
    )
    p.add_argument("--out", default="data/route1", help="folder for trial_NNN.mcap")
    p.add_argument("--seed", type=seed, default=0, help="base seed; trial i uses seed + i")
    p.add_argument("--lighting", default=None, help="lighting condition (the route's if unset)")
    p.add_argument("--keyboard", action="store_true", help="drive yourself, in real time")
    p.add_argument("--graph", default=None, help="teach graph to use instead of the example")
    p.add_argument("--time-limit", type=float, default=None, help="seconds per trial at most")
    p.add_argument("--no-camera", action="store_true", help="record without camera frames")
    p.add_argument("--overwrite", action="store_true", help="replace recordings in --out")
    p.add_argument(
        "--export",
        choices=("rosbag2",),
        default=None,
        help="also write each trial as a rosbag2 folder under OUT/rosbag2/",
    )
    p.add_argument(
        "--export-storage", choices=("mcap", "sqlite3"), default="mcap", help="rosbag2 storage"
    )
    add_live_flags(p, teach=True)
    p.add_argument(
        "--truth",
        action="store_true",
        help="with --link: the robot publishes a ground-truth pose on /pose (else odometry)",
    )
    p.set_defaults(func=_run)
