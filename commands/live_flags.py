"""The flags that put a command on a real robot and in front of people: ``--link``,
``--connect`` and ``--foxglove``, the same on ``ima run`` and ``ima teach``."""

from __future__ import annotations

import argparse

from agents.environment.foxglove_door import DEFAULT_PORT

LINKS = ("zenoh",)


def add_live_flags(p: argparse.ArgumentParser, teach: bool = False) -> None:
    what = "record its teleop trials" if teach else "drive it"
    p.add_argument(
        "--link",
        choices=LINKS,
        default=None,
        help=f"a real robot over ROS 2 on Zenoh (zenoh-bridge-ros2dds): {what} there",
    )
    p.add_argument(
        "--connect",
        action="append",
        default=[],
        metavar="ENDPOINT",
        help="with --link: the robot's Zenoh endpoint (default tcp/127.0.0.1:7447); repeatable",
    )
    p.add_argument(
        "--foxglove",
        nargs="?",
        type=int,
        const=DEFAULT_PORT,
        default=None,
        metavar="PORT",
        help=f"serve the graph's topics to the Foxglove app on ws://127.0.0.1:PORT "
        f"(default {DEFAULT_PORT}); the run is then paced to the wall clock"
        + ("; its Teleop panel drives through the drive's teleop layer" if teach else ""),
    )
    if not teach:
        p.add_argument(
            "--foxglove-teleop",
            action="store_true",
            help="with --foxglove: the app's Teleop panel may drive, through the drive's arbiter "
            "and its deadman (off by default)",
        )
