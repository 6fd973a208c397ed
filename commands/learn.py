"""``ima learn DATA_DIR --out MODEL_DIR``: recordings in, fsm.yaml, scores.csv and a report out."""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from dataclasses import replace
from pathlib import Path
from typing import Any


def register(subparsers: Any) -> None:
    p = subparsers.add_parser("learn", help="learn a route's FSM from teach recordings")
    p.add_argument("data", help="folder of trial recordings")
    p.add_argument("--out", required=True, help="model folder to write")
    p.add_argument("--segment", choices=("threshold", "ruptures"), default="threshold")
    p.add_argument("--resample", choices=("linear", "poly"), default="linear")
    p.add_argument("--window", type=int, default=10, help="boundary window width, samples")
    p.add_argument("--index", choices=("ci", "vi"), default="ci", help="consistency index")
    p.add_argument("--ci-threshold", type=float, default=None, help="CI per sample threshold")
    p.add_argument("--vi-threshold", type=float, default=None, help="VI per sample threshold")
    p.add_argument("--rho-threshold", type=float, default=None, help="min max|rho|")
    p.add_argument("--min-separation", type=float, default=None, help="0 disables")
    p.add_argument("--no-report", action="store_true", help="skip the figures and report.md")
    p.add_argument(
        "--figures",
        choices=("svg", "png"),
        default="svg",
        help="the report's figures: svg, drawn directly (fast), or png through matplotlib",
    )
    p.add_argument(
        "--robot",
        default=None,
        help="robot description to read the trials with (default: the one each trial names)",
    )
    p.add_argument(
        "--cross-validate",
        action="store_true",
        help="also learn on all trials but one and check on the one left out, every way round "
        "(cross_validation.json and a section of report.html)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from commands.progress import Progress, fraction_callback
    from sequencer.learn.dataset import load_trials
    from sequencer.learn.model import write_model
    from sequencer.learn.pipeline import LearnConfig, learn
    from sequencer.learn.select import SelectionConfig

    sel: dict[str, Any] = {"index": args.index}
    for key in ("ci_threshold", "vi_threshold", "rho_threshold", "min_separation"):
        if getattr(args, key) is not None:
            sel[key] = getattr(args, key)
    config = replace(
        LearnConfig(),
        segment=args.segment,
        resample=args.resample,
        window=args.window,
        selection=SelectionConfig(**sel),
    )
    t0 = time.perf_counter()
    print(f"[learn] loading {args.data}", file=sys.stderr, flush=True)
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        warnings.showwarning = lambda m, *a, **k: print(f"warning: {m}", file=sys.stderr)
        trials = load_trials(args.data, robot=args.robot)
        with Progress(100.0, "learn", sys.stderr, unit="%") as bar:
            result = learn(trials, config, fraction_callback(bar))
    out = Path(args.out)
    if not args.no_report:
        print("[learn] writing the model and its report", file=sys.stderr, flush=True)
    if args.cross_validate:
        import json

        from sequencer.learn.check import CROSS_VALIDATION_FILE, cross_validate

        print("[learn] cross-validating, leaving one trial out at a time", file=sys.stderr)
        cv = cross_validate(trials, config)
        out.mkdir(parents=True, exist_ok=True)
        (out / CROSS_VALIDATION_FILE).write_text(json.dumps(cv, indent=2))
        print(
            f"[learn] cross-validation: median |error| {cv['median_abs_error_m']} m, "
            f"max {cv['max_abs_error_m']} m, {cv['missed']} missed, {cv['early']} early, "
            f"end errors {cv['end_error_m']} m",
            file=sys.stderr,
        )
    with Progress(1, "report", sys.stderr, unit="figure", quiet=args.no_report) as figures:

        def drawn(done: int, total: int, file: str) -> None:
            figures.retotal(total)
            figures.set(done, file)
            if not figures.live:
                print(f"[learn] figure {done}/{total}: {file}", file=sys.stderr, flush=True)

        write_model(result, out, report=not args.no_report, progress=drawn, figures=args.figures)
    triggers = {
        k: [u.feature for u in result.selection.triggers(k)] for k in result.selection.salient
    }
    print(
        f"[learn] {len(result.alignment.included)} trials, "
        f"{len(result.chain.nodes)} episodes, triggers {triggers}; "
        f"wrote {out} in {time.perf_counter() - t0:.1f} s",
        file=sys.stderr,
    )
    return 0
