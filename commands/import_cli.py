"""``ima import SOURCE... --robot ROBOT --out DIR``: ROS 2 and Foxglove recordings as ima trials.

Each source (a rosbag2 folder, sqlite3 or MCAP storage, or an MCAP file of ROS 2, protobuf or
JSON channels) becomes one ``trial_NNN.mcap`` in ``DIR``, in the order given, read through the
robot's description (:mod:`ima.recording.importer`): which topic holds which sensor, the
command, the beams the scan must have. ``--topic NAME=TOPIC`` reads a stream from another
topic (``--topic cmd=/cmd_vel_teleop``; ``--topic compass=none`` leaves a described sensor out).
Every warning names the file and the topic; a source that cannot be read is an error naming it,
and the other sources are still imported (exit status 1 then). ``ima learn DIR`` learns from
the trials.
"""

from __future__ import annotations

import argparse
import json
import sys
import warnings
from dataclasses import asdict
from pathlib import Path
from typing import Any

from ima.errors import ImaError


def _topics(pairs: list[str]) -> dict[str, str]:
    out: dict[str, str] = {}
    for pair in pairs:
        name, sep, topic = pair.partition("=")
        if not sep or not name:
            raise ImaError(
                f"--topic {pair!r} is not NAME=TOPIC", key="--topic", hint="e.g. cmd=/cmd_vel"
            )
        out[name] = topic
    return out


def run(args: argparse.Namespace) -> int:
    from ima.recording.importer import import_recording
    from ima.robot import load_robot

    robot = load_robot(args.robot)
    overrides = _topics(args.topic or [])
    out = Path(args.out)
    existing = sorted(out.glob("trial_*.mcap")) if out.is_dir() else []
    if existing and not args.overwrite:
        raise ImaError(
            f"{len(existing)} trial(s) already in the folder",
            file=out,
            hint="choose another --out, or pass --overwrite to replace them",
        )
    world = args.world
    if world and Path(world).suffix in (".yaml", ".yml"):  # a file: found again from anywhere
        world = str(Path(world).resolve())
    given: dict[str, Any] = {k: v for k, v in (("world", world), ("route", args.route)) if v}
    results = []
    failed = 0
    for i, source in enumerate(args.sources):
        target = out / f"trial_{i:03d}.mcap"
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # the importer's own warnings are returned
                result = import_recording(
                    source, robot, target, overrides, {**given, "trial": i}, args.clock
                )
        except ImaError as exc:
            failed += 1
            print(f"error: {exc}", file=sys.stderr)
            continue
        for w in result.warnings:
            print(f"warning: {source}: {w}", file=sys.stderr)
        results.append(result)
        rate = result.messages / result.wall_seconds if result.wall_seconds > 0 else 0.0
        kept = ", ".join(f"{s} {r.kept}" for s, r in result.streams.items())
        print(
            f"{target.name}  <- {source} ({result.kind}): {result.seconds:.1f} s recorded, "
            f"{result.messages} messages ({kept}), {rate:,.0f} msg/s; "
            f"clock: {result.clock} ({result.clock_why})"
        )
    print(f"{len(results)}/{len(args.sources)} source(s) imported into {out}")
    if args.json:
        print(json.dumps([asdict(r) for r in results], default=str))
    return 1 if failed else 0


def register(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "import",
        help="ROS 2 bags and MCAP files (ROS 2, protobuf, JSON) as trials to learn from",
        description=__doc__.split("\n\n")[0] if __doc__ else None,
    )
    p.add_argument("sources", nargs="+", metavar="SOURCE", help="rosbag2 folders or .mcap files")
    p.add_argument("--robot", required=True, help="built-in robot or description file")
    p.add_argument("--out", required=True, help="folder for trial_NNN.mcap")
    p.add_argument(
        "--topic", action="append", metavar="NAME=TOPIC", help="read a stream from this topic"
    )
    p.add_argument("--world", default=None, help="world the route was driven in (metadata)")
    p.add_argument("--route", default=None, help="name of the route driven (metadata)")
    p.add_argument(
        "--clock",
        choices=("header", "log"),
        default=None,
        help="read every stamp from the messages' headers or from the log times "
        "(default: the headers where they agree with the log times, else the log times)",
    )
    p.add_argument("--overwrite", action="store_true", help="replace trials in --out")
    p.add_argument("--json", action="store_true", help="the results as JSON on the last line")
    p.set_defaults(func=run)
