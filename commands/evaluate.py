"""``ima evaluate``: trials of a learned route (or a baseline) from perturbed starts, scored.

Prints a table per policy and a side-by-side summary; ``--json`` prints the summary as one JSON
object on the last line. The trajectory plot goes to ``--out`` (default: the model folder).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from commands.harness.evaluation import POLICIES


def side_by_side(summaries: list[dict[str, Any]]) -> str:
    """One line per policy: successes, collisions, final error and deviation."""
    rows = [f"{'policy':<10} {'success':>8} {'collisions':>10} {'final m':>8} {'dev m':>6}"]
    for s in summaries:
        rows.append(
            f"{s['policy']:<10} {s['successes']:>3}/{s['trials']:<4} {s['collisions']:>10} "
            f"{s['final_error_mean']:>8} {s['deviation_mean']:>6}"
        )
    return "\n".join(rows)


def run(args: argparse.Namespace) -> int:
    from commands.harness.evaluation import StartNoise, evaluate, plot_trajectories
    from commands.progress import Progress, step_callback
    from commands.report_trials import write_trials

    policies = list(POLICIES) if args.policy == "all" else [args.policy]
    noise = StartNoise(args.start_fraction, args.heading_error, args.lateral)
    fsm = Path(args.fsm)
    out = Path(args.out) if args.out else fsm.parent
    results = []
    for policy in policies:
        bar = Progress(args.trials, f"evaluate {policy}", sys.stderr, quiet=args.json, unit="trial")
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
                progress=step_callback(bar),
                robot=args.robot,
            )
        print(result.table())
        print()
        results.append(result)
    tag = f"{args.world}_{args.route}" + (f"_slip{args.slip:g}" if args.slip else "")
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
    p.add_argument("--world", default="fgh3", help="world to drive in (built-in name or file)")
    p.add_argument("--route", default="route1", help="the world's route: start and target")
    p.add_argument("--robot", default="scooter", help="built-in robot or description file")
    p.add_argument("--fsm", required=True, help="learned FSM file (exemplar.npz beside it)")
    p.add_argument("--trials", type=int, default=10)
    p.add_argument("--policy", choices=(*POLICIES, "all"), default="learned")
    p.add_argument("--seed", type=int, default=0, help="trial i: simulator seed + i, i-th start")
    p.add_argument("--slip", type=float, default=0.0, help="wheel slip fraction, [0, 0.5)")
    p.add_argument("--lighting", default=None, help="lighting condition (the route's if unset)")
    p.add_argument("--no-people", action="store_true", help="no walkers in the world")
    p.add_argument("--start-fraction", type=float, default=0.6, help="of the first episode")
    p.add_argument("--heading-error", type=float, default=12.0, help="+/- degrees at the start")
    p.add_argument("--lateral", type=float, default=0.1, help="sd across the path at the start, m")
    p.add_argument("--json", action="store_true", help="the summary as JSON on the last line")
    p.add_argument("--out", default=None, help="folder for the plot (default: the model folder)")
    p.set_defaults(func=run)
