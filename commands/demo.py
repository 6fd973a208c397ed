"""``ima demo``: the whole method on the built-in simulator, in one command.

Teach route 1 of ``fgh3`` with five scripted trials, learn its FSM, evaluate ten trials from
perturbed starts with the learned chain and the two baselines on the same starts, and print what
was learned and the results. Everything lands in one folder: the recordings, the model (FSM file,
score table, learning report, mean demonstration) and the evaluation report with its plot.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path
from typing import Any, TextIO

from commands.arguments import seed
from commands.evaluate import side_by_side
from commands.harness.evaluation import POLICIES
from commands.progress import Progress, fraction_callback, trial_callback


def learn_model(data: Path, model: Path, say: TextIO) -> Any:
    """``ima learn`` on the demo's recordings: the model folder evaluation reads."""
    from sequencer.learn.dataset import load_trials
    from sequencer.learn.model import write_model
    from sequencer.learn.pipeline import learn

    with warnings.catch_warnings(), Progress(100.0, "learn", say, unit="%") as bar:
        warnings.simplefilter("ignore")
        trials = load_trials(data)
        result = learn(trials, progress=fraction_callback(bar))
    write_model(result, model)
    return result


def learned_text(result: Any) -> str:
    """Episodes and, per boundary, the salient features and the guards that fire it."""
    chain = result.chain
    rows = [f"episodes: {' -> '.join(n.label for n in chain.nodes)}"]
    for n in chain.nodes:
        params = ", ".join(f"{k} {v:g}" for k, v in n.params.items())
        rows.append(
            f"  {n.name} {n.label:<8} {n.behavior}({params})  "
            f"{n.duration.mean:5.1f} s, {n.distance.mean:5.1f} m"
        )
    sel = result.selection
    for link in chain.links:
        salient = sel.salient.get(link.boundary, [])
        rows.append(
            f"boundary {link.boundary} ({link.source} -> {link.dest}): "
            f"{len(salient)} salient: {', '.join(salient)}"
        )
        for g in link.guards:
            rows.append(
                f"    guard {g.feature}: {g.form} {g.direction} through {g.level:.3g} "
                f"(before {g.before:.3g}, after {g.after:.3g}), weight {g.weight:.2f}"
            )
    return "\n".join(rows)


def run_demo(
    out: Path,
    trials: int = 10,
    seed: int = 0,
    stream: TextIO | None = None,
    robot: str = "scooter",
    workers: int = 1,
) -> dict:
    """Teach, learn, evaluate (on ``workers`` local processes); returns the summaries by
    policy (also in ``out/results.json``)."""
    from commands.harness.evaluation import evaluate, plot_trajectories
    from commands.harness.pool import TrialPool
    from commands.teach import TeachPlan, teach

    say = stream if stream is not None else sys.stdout
    t0 = time.monotonic()
    recordings, model = out / "recordings", out / "model"
    say.write(f"== 1/3 teach: five scripted trials of fgh3/route1 ({robot}) into {recordings}\n")
    plan = TeachPlan(
        world="fgh3", route="route1", robot=robot, trials=5, out=recordings, overwrite=True
    )
    teach(plan, say)
    say.write(f"== 2/3 learn: the FSM into {model}\n")
    say.flush()
    result = learn_model(recordings, model, say)
    learned = learned_text(result)
    say.write(learned + "\n")
    say.write(f"== 3/3 evaluate: {trials} trials from perturbed starts, learned vs baselines\n")
    results = []
    with TrialPool(workers) as pool:
        for policy in POLICIES:
            with Progress(trials, f"evaluate {policy}", say, unit="trial") as bar:
                fsm = model / "fsm.yaml"
                r = evaluate(
                    "fgh3", "route1", fsm, trials, seed, policy,
                    progress=trial_callback(bar), robot=robot, pool=pool,
                )  # fmt: skip
            say.write(r.table() + "\n\n")
            results.append(r)
    summaries = [r.summary() for r in results]
    table = side_by_side(summaries)
    plot = plot_trajectories(results, out / "trajectories.png")
    elapsed = time.monotonic() - t0
    say.write(
        table + f"\ntrajectory plot: {plot}\ndone in {elapsed:.0f} s; everything is in {out}\n"
    )
    report = [
        "# ima demo: fgh3 route 1",
        "",
        "## What was learned",
        "",
        "```",
        learned,
        "```",
        "",
        f"## Evaluation: {trials} trials from perturbed starts",
        "",
        "```",
        table,
        "```",
        "",
        *(f"```\n{r.table()}\n```\n" for r in results),
        "![trajectories](trajectories.png)",
        "",
    ]
    (out / "report.md").write_text("\n".join(report))
    text = json.dumps({s["policy"]: s for s in summaries}, indent=1, sort_keys=True)
    (out / "results.json").write_text(text + "\n")
    return dict(json.loads(text))  # what the file says, to the last digit


def _run(args: argparse.Namespace) -> int:
    doc = run_demo(Path(args.out), args.trials, args.seed, robot=args.robot, workers=args.workers)
    return 0 if doc["learned"]["successes"] == doc["learned"]["trials"] else 1


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "demo",
        help="teach, learn and evaluate route 1 of fgh3 in one go (about a minute)",
        description=__doc__.split("\n\n")[0] if __doc__ else None,
    )
    p.add_argument("--out", default="ima-demo", help="folder for everything the demo makes")
    p.add_argument("--trials", type=int, default=10, help="evaluation trials per policy")
    p.add_argument("--seed", type=seed, default=0, help="seed of the evaluation starts")
    p.add_argument("--robot", default="scooter", help="built-in robot or description file")
    p.add_argument(
        "--workers", type=int, default=1, help="evaluation trials in parallel on N processes"
    )
    p.set_defaults(func=_run)
