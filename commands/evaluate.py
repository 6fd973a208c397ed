"""``ima evaluate``: trials of a learned route (or a baseline) from perturbed starts, scored.

Every policy runs from the same seeded starts: ``learned`` (the FSM), ``replay`` (the mean
commands, open loop), ``odometry`` (the mean path on odometry, laid where the FSM's start
matching finds the robot; ``--oracle-start`` lays it at the true start) and ``distance-chain``
(the FSM without its guards). ``--stretch`` changes the world's geometry for the evaluation;
``--start-in``, ``--start-from`` and ``--lateral`` start anywhere. Prints a table per policy and
a side-by-side summary; ``--json`` prints the summary as one JSON object on the last line. The
trajectory plot goes to ``--out`` (default: the model folder). ``--workers N`` runs the trials
on a local Dask cluster of N processes, ``--scheduler tcp://HOST:8786`` on an existing one; the
results are the same to the bit as a serial run's.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from commands.arguments import seed
from commands.harness.evaluation import POLICIES
from commands.harness.trial import DEFAULT_SEQUENCER, SEQUENCERS
from ima.errors import ImaError


def side_by_side(summaries: list[dict[str, Any]]) -> str:
    """One line per policy: successes, collisions, final error and deviation."""
    rows = [f"{'policy':<16} {'success':>8} {'collisions':>10} {'final m':>8} {'dev m':>6}"]
    for s in summaries:
        rows.append(
            f"{s['policy']:<16} {s['successes']:>3}/{s['trials']:<4} {s['collisions']:>10} "
            f"{s['final_error_mean']:>8} {s['deviation_mean']:>6}"
        )
    return "\n".join(rows)


def start_states(text: str, fsm: Path) -> tuple[int, ...] | None:
    """``--start-in``: ``first``, ``all`` or states by name or 1-based number (``e2,3``)."""
    from ima.errors import ImaError
    from sequencer.fsm.spec import read_fsm

    if text == "first":
        return (0,)
    if text == "all":
        return None
    names = [s.name for s in read_fsm(fsm).states]
    out = []
    for part in (p.strip() for p in text.split(",") if p.strip()):
        if part in names:
            out.append(names.index(part))
        elif part.isdigit() and 1 <= int(part) <= len(names):
            out.append(int(part) - 1)
        else:
            raise ImaError(
                f"--start-in {part!r} is not a state of the FSM",
                key="--start-in",
                hint=f"first, all, or of {', '.join(names)} (or 1..{len(names)})",
            )
    return tuple(sorted(set(out)))


def stretches(texts: list[str] | None, world: str, route: str) -> list[Any]:
    """``--stretch``: a bare factor stretches every leg of the route, ``AXIS:FROM:TO:FACTOR``
    one interval; several apply in order."""
    from ima.errors import ImaError
    from sims.stretch import parse_stretch, route_stretches

    out: list[Any] = []
    for text in texts or []:
        if ":" in text:
            out.append(parse_stretch(text))
            continue
        try:
            factor = float(text)
        except ValueError:
            raise ImaError(f"--stretch {text!r} is not a factor or AXIS:FROM:TO:FACTOR") from None
        out.extend(route_stretches(world, route, factor))
    return out


def run(args: argparse.Namespace) -> int:
    from commands.harness.evaluation import StartNoise, evaluate, plot_trajectories
    from commands.harness.pool import TrialPool
    from commands.progress import Progress, trial_callback
    from commands.report_trials import write_trials
    from sequencer.learn.learned_on import model_defaults

    fsm = Path(args.fsm)
    args.robot, args.world, args.route = model_defaults(
        fsm.parent, args.robot, args.world, args.route, ("scooter", "fgh3", "route1")
    )
    if not args.world:
        raise ImaError(
            "the model was learned on recordings of no known world",
            file=fsm.parent,
            key="--world",
            hint="give the world to evaluate it in (--world NAME or FILE, --route NAME)",
        )
    runs = [(p, False) for p in POLICIES] if args.policy == "all" else [(args.policy, False)]
    if args.oracle_start:
        if args.policy == "all":
            runs.append(("odometry", True))
        else:
            runs = [(args.policy, True)]
    noise = StartNoise(
        args.start_fraction,
        args.heading_error,
        args.lateral,
        min_fraction=args.start_from,
        states=start_states(args.start_in, fsm),
    )
    stretch = stretches(args.stretch, args.world, args.route)
    out = Path(args.out) if args.out else fsm.parent
    results = []
    with TrialPool(args.workers, args.scheduler) as pool:
        for policy, oracle in runs:
            label = "odometry-oracle" if oracle else policy
            bar = Progress(
                args.trials, f"evaluate {label}", sys.stderr, quiet=args.json, unit="trial"
            )
            with bar:
                result = evaluate(
                    args.world,
                    args.route,
                    fsm,
                    trials=args.trials,
                    seed=args.seed,
                    policy=policy,
                    lighting=args.lighting,
                    people=not args.no_people,
                    slip=args.slip,
                    start_noise=noise,
                    progress=trial_callback(bar),
                    robot=args.robot,
                    stretch=stretch,
                    oracle_start=oracle,
                    start_state=args.start_state,
                    pool=pool,
                    sequencer=args.sequencer,
                )
            print(result.table())
            print()
            results.append(result)
    tag = f"{Path(args.world).stem}_{args.route}" + (f"_slip{args.slip:g}" if args.slip else "")
    tag += "_stretched" if stretch else ""
    plot = plot_trajectories(results, out / f"trajectories_{tag}_{args.policy}.png")
    summaries = [r.summary() for r in results]
    print(side_by_side(summaries))
    print(f"trajectory plot: {plot}")
    page = write_trials(fsm.parent, results)
    if page is not None:
        print(f"report with the trials: {page}")
    if args.json:
        doc = summaries[0] if len(summaries) == 1 else {s["policy"]: s for s in summaries}
        print(json.dumps(doc, sort_keys=True))
    return 0 if all(r.successes == len(r.trials) for r in results) else 1


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "evaluate",
        help="evaluate a learned route (or a baseline) from perturbed starts, as the thesis did",
        description=__doc__.split("\n\n")[0] if __doc__ else None,
    )
    p.add_argument(
        "--world", default=None, help="world to drive in (default: the model's, else fgh3)"
    )
    p.add_argument("--route", default=None, help="the world's route (default: the model's)")
    p.add_argument(
        "--robot", default=None, help="robot description (default: the one the model learned on)"
    )
    p.add_argument("--fsm", required=True, help="learned FSM file (exemplar.npz beside it)")
    p.add_argument("--trials", type=int, default=10)
    p.add_argument("--policy", choices=(*POLICIES, "all"), default="learned")
    p.add_argument(
        "--sequencer",
        choices=SEQUENCERS,
        default=DEFAULT_SEQUENCER,
        help="run the learned FSM by its guards (fsm) or by a belief over its chain (filter)",
    )
    p.add_argument("--seed", type=seed, default=0, help="trial i: simulator seed + i, i-th start")
    p.add_argument("--slip", type=float, default=0.0, help="wheel slip fraction, [0, 0.5)")
    p.add_argument("--lighting", default=None, help="lighting condition (the route's if unset)")
    p.add_argument("--no-people", action="store_true", help="no walkers in the world")
    p.add_argument(
        "--oracle-start",
        action="store_true",
        help="the odometry baseline's path laid at the true start (with --policy all: as well)",
    )
    p.add_argument(
        "--stretch",
        action="append",
        metavar="FACTOR|AXIS:FROM:TO:FACTOR",
        help="change the world: every leg of the route by FACTOR, or one interval of an axis",
    )
    p.add_argument(
        "--start-in",
        default="first",
        help="states a start is drawn in: first (the thesis), all, or names/numbers (e2,3)",
    )
    p.add_argument(
        "--start-fraction", type=float, default=0.6, help="farthest start, fraction of its state"
    )
    p.add_argument(
        "--start-from",
        type=float,
        default=0.0,
        help="nearest start, fraction of its state (negative: behind its beginning)",
    )
    p.add_argument(
        "--start-state",
        choices=("initial", "auto"),
        default=None,
        help="where the FSM begins (default: initial when starts are on the first state)",
    )
    p.add_argument("--heading-error", type=float, default=12.0, help="+/- degrees at the start")
    p.add_argument("--lateral", type=float, default=0.1, help="sd across the path at the start, m")
    p.add_argument(
        "--workers",
        type=int,
        default=1,
        help="trials in parallel on a local Dask cluster of this many processes (1: serially)",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        help="run the trials on an existing Dask cluster (tcp://HOST:8786) instead",
    )
    p.add_argument("--json", action="store_true", help="the summary as JSON on the last line")
    p.add_argument("--out", default=None, help="folder for the plot (default: the model folder)")
    p.set_defaults(func=run)
