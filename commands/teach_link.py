"""``ima teach --link zenoh``: the teaching trials recorded on a real robot over its ROS 2 link.

The teach graph ``zenoh-teach`` runs inline on the wall clock: the link brings the robot's
sensors in and sends the drive's command out; the operator's twist comes from the robot side
(a joystick or teleop node on the description's teleop topic), from this terminal
(``--keyboard``) or from the Foxglove app's Teleop panel (``--foxglove`` without
``--keyboard``), and passes the drive's deadman and emergency stop before the base sees it. The
recorder writes every stream as in simulation. A trial ends when the robot, having moved,
stands still for ``settle`` seconds (the operator stopped at the target), at the time limit, or
on Ctrl-C; the next trial starts when the operator is back at the start.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from commands.harness.trial import world_ref
from ima.builder import GraphBuilder
from ima.graph import Graph
from ima.inline import InlineRunner
from ima.messages import Message, Pose2D
from ima.robot import load_robot
from sims.world import Route, World

LINK_TEACH_GRAPHS = {"zenoh": "zenoh-teach"}
MOVED = 0.5  # m from where the trial began before standing still counts as the end
SETTLE = 3.0  # s standing (within STILL m) that end a trial
STILL = 0.02  # m
DEFAULT_LIMIT = 900.0  # s of a trial without --time-limit


def link_trial_graph(plan: Any, world: World, route: Route, index: int) -> tuple[Graph, dict]:
    """The link's teach graph of trial ``index`` and the metadata its recording carries."""
    path = Path(plan.out) / f"trial_{index:03d}.mcap"
    robot = load_robot(plan.robot)
    teleop = "keyboard" if plan.keyboard else ("foxglove" if plan.foxglove is not None else "robot")
    meta: dict[str, Any] = {
        "start": list(route.start),
        "route_start": list(route.start),
        "target": list(route.target),
        "sensor_rates": {n: s.rate for n, s in robot.present.items()},
        "mode": f"{plan.link} link, real time, teleop from {teleop}",
        **plan.places(),
    }
    graph = GraphBuilder.load(LINK_TEACH_GRAPHS[plan.link]).rename(f"teach-{plan.link}")
    if plan.connect:
        graph.set_params("link", connect=list(plan.connect))
    graph.set_params(
        "link", truth=plan.truth, start=[float(v) for v in route.start], teleop=teleop == "robot"
    )
    graph.set_params(
        "recorder",
        path=str(path),
        world=world_ref(plan.world),
        route=plan.route,
        lighting=plan.lighting or route.lighting,
        seed=plan.seed + index,
        operator=teleop,
        trial=index,
        metadata=meta,
    )
    if teleop != "robot":
        graph.disconnect("drive", "teleop").disconnect("recorder", "teleop")
    if teleop == "keyboard":
        graph.add(
            "keyboard",
            "keyboard-teleop",
            rate=10,
            inputs={"pose": "link/pose", "odom": "link/odom"},
        )
        graph.connect("drive", "teleop", "keyboard/cmd")
        graph.connect("recorder", "teleop", "keyboard/cmd")
    if plan.foxglove is not None:
        from agents.environment.foxglove import attach_foxglove

        attach_foxglove(graph, plan.foxglove, teleop=teleop == "foxglove")
        if teleop == "foxglove":
            graph.connect("recorder", "teleop", "foxglove/teleop")
    graph.set_robot(plan.robot)
    return graph.build(), meta


def record_link_trial(
    plan: Any, world: World, route: Route, index: int, progress: Callable[[str], None] | None
) -> tuple[dict[str, Any], list[tuple[float, float]], Any, str, float]:
    """Record one trial over the link: (metadata, poses, the recorder's writer, how it ended,
    its duration in s)."""
    graph, meta = link_trial_graph(plan, world, route, index)
    poses: list[tuple[float, float, float]] = []  # t, x, y

    def watch(msg: Message) -> None:
        if isinstance(msg, Pose2D):
            poses.append((time.monotonic(), msg.x, msg.y))

    limit = plan.time_limit or DEFAULT_LIMIT
    ended = ["time limit"]

    def done() -> bool:
        if not poses:
            return False
        t, x, y = poses[-1]
        if progress is not None:
            d = math.hypot(x - route.target[0], y - route.target[1])
            progress(f"trial {index + 1}/{plan.trials}  {d:5.1f} m to go")
        moved = math.hypot(x - poses[0][1], y - poses[0][2]) > MOVED
        recent = [p for p in poses if p[0] >= t - SETTLE]
        if not moved or poses[0][0] > t - SETTLE:
            return False
        spread = np.ptp(np.array([p[1:] for p in recent]), axis=0).max()
        if spread < STILL:
            ended[0] = "the operator stopped"
            return True
        return False

    wall0 = time.monotonic()
    with InlineRunner(graph) as runner:
        runner.subscribe("link/pose", watch)
        try:
            runner.run(until=done, max_time=limit)
        except KeyboardInterrupt:
            ended[0] = "ended by the operator"
        writer = runner.agents["recorder"].writer  # type: ignore[attr-defined]
    return meta, [(p[1], p[2]) for p in poses], writer, ended[0], time.monotonic() - wall0
