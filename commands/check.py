"""``ima check MODEL RECORDING...``: a learned model replayed open loop over recorded trials.

For a user with real recordings and no simulator: where each boundary of the model would have
fired against where the operator changed motion, in metres along the odometry path and in
seconds, the misses, the early firings and where the route would have ended
(:mod:`sequencer.learn.check`). RECORDING is a trial_*.mcap file or a folder of them.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path
from typing import Any


def register(subparsers: Any) -> None:
    p = subparsers.add_parser("check", help="check a learned model on recorded trials")
    p.add_argument("model", help="model folder (or its fsm.yaml)")
    p.add_argument("recordings", nargs="+", help="trial_*.mcap files or folders of them")
    p.add_argument("--sequencer", choices=("fsm", "filter"), default="fsm")
    p.add_argument("--robot", default=None, help="robot to read the recordings with")
    p.add_argument("--json", default=None, help="also write the figures to this JSON file")
    p.set_defaults(func=run)


def model_fsm(model: str | Path) -> Path:
    """The FSM file of a model folder (or the file itself)."""
    from ima.errors import ImaError

    path = Path(model)
    fsm = path / "fsm.yaml" if path.is_dir() else path
    if not fsm.is_file():
        raise ImaError(
            "no learned model here", file=path, hint="give the folder `ima learn --out` wrote"
        )
    return fsm


def recording_paths(items: list[str]) -> list[Path]:
    """Every trial recording named: files as given, folders by their trial_*.mcap."""
    from ima.errors import ImaError

    out: list[Path] = []
    for item in items:
        p = Path(item)
        if p.is_dir():
            found = sorted(p.glob("trial_*.mcap"))
            if not found:
                raise ImaError("no trial_*.mcap recordings in the folder", file=p)
            out.extend(found)
        elif p.is_file():
            out.append(p)
        else:
            raise ImaError("no such recording", file=p, hint="give trial_*.mcap files or folders")
    return out


def run(args: argparse.Namespace) -> int:
    from sequencer.fsm.spec import read_fsm
    from sequencer.learn.check import CheckSummary, check_trial
    from sequencer.learn.dataset import load_trial

    spec = read_fsm(model_fsm(args.model))
    checks = []
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        warnings.showwarning = lambda m, *a, **k: print(f"warning: {m}", file=sys.stderr)
        for path in recording_paths(args.recordings):
            trial = load_trial(path, tau=spec.tau, robot=args.robot)
            tc = check_trial(spec, trial, args.sequencer)
            checks.append(tc)
            print(f"{path.name}  ({tc.length_m:.2f} m recorded)")
            for b in tc.boundaries:
                if b.fired_m is None:
                    said = "never fired"
                else:
                    said = f"fired at {b.fired_m:6.2f} m {b.fired_s:6.1f} s ({b.kind})"
                err = "" if b.error_m is None else f"  error {b.error_m:+.2f} m {b.error_s:+.1f} s"
                flags = " MISSED" if b.missed else ""
                flags += " EARLY" if b.early else ""
                print(
                    f"  boundary {b.boundary}: operator at {b.operator_m:6.2f} m "
                    f"{b.operator_s:6.1f} s; {said}{err}{flags}"
                )
            if tc.end_m is None:
                print(
                    f"  end: operator stopped at {tc.end_operator_m:.2f} m; the route did not end"
                )
            else:
                print(
                    f"  end: operator stopped at {tc.end_operator_m:.2f} m; the route would end "
                    f"at {tc.end_m:.2f} m ({tc.end_error_m:+.2f} m)"
                )
            if tc.failure:
                print(f"  watchdog: {tc.failure}")
    summary = CheckSummary(tuple(checks)).to_dict()
    print(
        f"{len(checks)} trial(s): median |error| {summary['median_abs_error_m']} m, "
        f"max {summary['max_abs_error_m']} m, {summary['missed']} missed, "
        f"{summary['early']} early, {summary['not_ended']} not ended"
    )
    if args.json:
        Path(args.json).write_text(json.dumps(summary, indent=2))
    return 0
