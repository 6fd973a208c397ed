"""``ima run``: drive a taught route once with its learned FSM, in the simulated world.

One trial of the trial harness (:mod:`commands.harness.trial`), the same graph and judge as an
evaluation's: launched as one ZeroMQ process per agent (``--inline``: all in this process,
deterministic). The FSM's state changes are printed as they happen, then the ground-truth
distance from where the robot stopped to the route's target. The world defaults to the one the
FSM was taught in, the route to its route; another world (``fgh2``, or a world file) repeats
the route on a similar floor.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path
from typing import Any

from commands.arguments import seed
from commands.harness.trial import (
    DEFAULT_SEQUENCER,
    SEQUENCERS,
    SUCCESS_RADIUS,
    Ending,
    TrialSpec,
    run_trial,
)
from commands.live_flags import add_live_flags
from ima.errors import ImaError
from sequencer.fsm.events import StateChange, describe
from sequencer.fsm.spec import read_fsm


def _parse_pose(text: str) -> tuple[float, float, float]:
    try:
        x, y, theta = (float(v) for v in text.split(","))
    except ValueError:
        raise ImaError(f"--start expects x,y,theta, got '{text}'", key="--start") from None
    return x, y, theta


def _run(args: argparse.Namespace) -> int:
    from sequencer.learn.learned_on import model_defaults

    fsm = Path(args.fsm)
    spec = read_fsm(fsm)
    robot, world, route = model_defaults(fsm.parent, args.robot, args.world, args.route)
    trial = TrialSpec(
        fsm=fsm,
        world=world or spec.world,
        route=route or spec.route,
        robot=robot,
        start=None if args.start is None else _parse_pose(args.start),
        start_state=args.start_state,
        seed=args.seed,
        time_limit=args.time_limit,
        link=args.link,
        connect=tuple(args.connect),
        truth=args.truth,
        foxglove=args.foxglove,
        sequencer=args.sequencer,
        foxglove_teleop=args.foxglove_teleop,
        realtime=args.realtime,
    )
    where = "inline" if args.inline else "as processes"
    if trial.link is not None:
        where += f", over {trial.link} to {', '.join(trial.connect) or 'the graph default'}"
    print(
        f"repeating {trial.world}/{trial.route} with {fsm} ({len(spec.states)} states) on "
        f"{trial.robot}, seed {trial.seed}, {where}",
        flush=True,
    )

    first: list[float] = []

    def say(change: StateChange) -> None:
        if trial.link is not None:  # a robot's clock: seconds since the run's first change
            first[:] = first or [change.time]
            change = replace(change, time=change.time - first[0])
        print(describe(change), flush=True)

    run = run_trial(trial, processes=not args.inline, on_change=say)
    print(f"[ima] {run.stop.sentence}")
    if run.final is None:
        print("no ground-truth pose was received")
        return 1
    x, y, _ = run.final
    verdict = "reached" if run.success else "missed"
    print(
        f"final position ({x:.2f}, {y:.2f}); target ({run.target[0]:.2f}, {run.target[1]:.2f}): "
        f"{run.final_error:.2f} m ({verdict}, tolerance {SUCCESS_RADIUS} m)"
    )
    return 0 if run.ending is Ending.ROUTE_DONE and run.success else 1


def register(subparsers: Any) -> None:
    p = subparsers.add_parser("run", help="drive a taught route once with its learned FSM")
    p.add_argument("--fsm", required=True, help="FSM file written by `ima learn`")
    p.add_argument("--world", default=None, help="built-in world or world file (default: FSM's)")
    p.add_argument("--route", default=None, help="route whose start and target to use")
    p.add_argument(
        "--robot", default=None, help="robot description (default: the one the model learned on)"
    )
    p.add_argument("--seed", type=seed, default=0, help="simulator seed")
    p.add_argument("--start", default=None, metavar="X,Y,THETA", help="start pose (m, m, rad)")
    p.add_argument(
        "--start-state",
        default="initial",
        help="initial | auto (where the live features best match the learned ones) | a state name",
    )
    p.add_argument("--inline", action="store_true", help="all agents in one process")
    p.add_argument(
        "--sequencer",
        choices=SEQUENCERS,
        default=DEFAULT_SEQUENCER,
        help="run the FSM by its guards (fsm) or by a belief over its chain (filter)",
    )
    p.add_argument(
        "--time-limit", type=float, default=None, help="seconds at most (the robot's with --link)"
    )
    add_live_flags(p)
    p.add_argument(
        "--realtime",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="pace the simulation to the wall clock (default: on with --foxglove, else as fast "
        "as it goes)",
    )
    p.add_argument(
        "--truth",
        action="store_true",
        help="with --link: the robot publishes a ground-truth pose on /pose (else odometry)",
    )
    p.set_defaults(func=_run)
