"""``ima experiment thesis``: the thesis's experiments, one report.

Runs every experiment (or ``--only`` a subset, in the order given), shows progress on stderr,
and writes ``report.md`` (a table per experiment, the thesis's figure beside ours, figures
linked) and ``summary.json`` into ``--out``; recordings, models and evaluations are cached
there, so a second run only redoes what changed. ``--quick`` shrinks every trial count for a
smoke test.
"""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from ima.errors import ImaError

RESULTS = "results.json"  # every experiment's full result dict, for subset runs
Experiment = Callable[[Any], dict[str, Any]]


def experiments() -> dict[str, Experiment]:
    """Name -> function, in the order a full run goes (shared data first)."""
    from commands.experiments import (
        attention,
        comparison,
        indexes,
        operators,
        outdoor,
        routes,
        trial_count,
        uniqueness,
    )

    return {
        "outdoor": outdoor.run,
        "indexes": indexes.run,
        "trial_count": trial_count.run,
        "uniqueness": uniqueness.run,
        "operators": operators.run,
        "attention": attention.run,
        "routes": routes.run,
        "comparison": comparison.run,
    }


def parse_only(text: str | None, known: list[str]) -> list[str]:
    if not text:
        return list(known)
    names = [n.strip() for n in text.split(",") if n.strip()]
    unknown = [n for n in names if n not in known]
    if unknown or not names:
        raise ImaError(
            f"unknown experiment(s): {', '.join(unknown) or text!r}",
            key="--only",
            hint=f"choose from {', '.join(known)}",
        )
    return names


def run_thesis(
    out: Path,
    only: str | None = None,
    quick: bool = False,
    workers: int = 1,
    scheduler: str | None = None,
) -> dict[str, Any]:
    """Run the chosen experiments into ``out``, their evaluation trials on ``workers`` local
    processes (or the Dask cluster at ``scheduler``); returns their result dicts by name."""
    from commands.experiments.report import write
    from commands.experiments.workspace import Workspace
    from commands.harness.pool import TrialPool
    from commands.progress import Progress

    table = experiments()
    names = parse_only(only, list(table))
    ws = Workspace(Path(out), quick=quick)
    results: dict[str, Any] = _previous(Path(out), list(table))
    t0 = time.monotonic()
    with (
        TrialPool(workers, scheduler) as pool,
        Progress(len(names), "experiments", ws.stream, unit="experiment") as bar,
    ):
        ws.pool = pool
        ws.on_line = bar.write
        for i, name in enumerate(names, start=1):
            bar.note(name)
            ws.say(f"== {i}/{len(names)} {name}")
            t = time.monotonic()
            result = table[name](ws)
            result["seconds"] = round(time.monotonic() - t, 1)
            results[name] = result
            _keep(Path(out), results)
            write(out, results, _header(quick, time.monotonic() - t0))  # a partial report
            bar.advance()
        ws.on_line = None
    report = write(out, results, _header(quick, time.monotonic() - t0))
    ws.say(f"report: {report}")
    return results


def _previous(out: Path, order: list[str]) -> dict[str, Any]:
    """Results of an earlier run in ``out`` (a subset run keeps the others in the report)."""
    path = out / RESULTS
    if not path.exists():
        return {}
    old = json.loads(path.read_text())
    return {name: old[name] for name in order if name in old}


def _keep(out: Path, results: dict[str, Any]) -> None:
    (out / RESULTS).write_text(json.dumps(results, indent=1, default=str))


def _header(quick: bool, seconds: float) -> str:
    mode = "quick smoke run (trial counts shrunk; figures not comparable)" if quick else "full run"
    robots = "Simulated Scooter (in the maze, a TurtleBot 3)"
    return f"{mode}, {seconds:.0f} s of wall time. {robots}; thesis figures from Ch. VIII."


def _run(args: argparse.Namespace) -> int:
    if args.what == "network":
        from commands.experiments.network import CONDITIONS, run_network

        conditions = [c.strip() for c in (args.conditions or ",".join(CONDITIONS)).split(",")]
        run_network(
            Path(args.out),
            conditions,
            errands=args.errands,
            loops=args.loops,
            alone=args.alone,
            seed=args.seed,
            workers=args.workers,
            scheduler=args.scheduler,
            quick=args.quick,
        )
        return 0
    run_thesis(Path(args.out), args.only, args.quick, args.workers, args.scheduler)
    return 0


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "experiment",
        help="reproduce the thesis's experiments into one report (ima experiment thesis)",
        description=__doc__.split("\n\n")[0] if __doc__ else None,
    )
    p.add_argument(
        "what",
        choices=("thesis", "network"),
        help="the experiment set: the thesis's, or errands over a network of routes",
    )
    p.add_argument("--out", default="results", help="folder for the report, data and figures")
    p.add_argument(
        "--only",
        default=None,
        help="comma-separated subset: outdoor,indexes,trial_count,uniqueness,operators,"
        "attention,routes,comparison",
    )
    p.add_argument("--quick", action="store_true", help="shrink trial counts for a smoke test")
    p.add_argument(
        "--workers",
        type=int,
        default=1,
        help="evaluation trials in parallel on a local Dask cluster of this many processes",
    )
    p.add_argument(
        "--scheduler", default=None, help="run the trials on an existing Dask cluster instead"
    )
    net = p.add_argument_group("network (ima experiment network)")
    net.add_argument(
        "--conditions",
        default=None,
        help="comma-separated: careful,joystick,careful-slip,joystick-slip (default: all)",
    )
    net.add_argument("--errands", type=int, default=20, help="random errands per condition")
    net.add_argument("--loops", type=int, default=10, help="rounds of the patrol")
    net.add_argument("--alone", type=int, default=3, help="trials of each route driven alone")
    net.add_argument("--seed", type=int, default=0, help="seed of the errands and trials")
    p.set_defaults(func=_run)
