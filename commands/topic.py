"""``ima topic list|echo|hz|pub``, ``ima graph show``: a running graph as ``ros2 topic`` sees it.

The graph is the latest one running unless ``--run`` names it (by the graph's name or its run
folder). A topic is named either way: the framework's ``agent/output`` (``simulator/laser``) or
the robot's own ROS topic from its description (``/laser``, ``/cmd``), and ``list`` prints both
with both types (``ima/LaserScan``, ``sensor_msgs/msg/LaserScan``). ``echo`` prints messages as
they come (arrays summarised; ``--once``, ``--json``); ``hz`` prints the rate over a rolling
window of messages every second, and a summary of the whole time on Ctrl-C; ``pub`` sends a
Twist to the robot's teleop topic through the graph's Foxglove server (when it takes teleop),
so it drives through the drive's arbiter and its deadman, as every input does. ``graph show``
prints each agent's kind, rate, inputs, process, restarts and missed messages.

``list`` reads the launcher's run folder and the robot's description only: no agent is imported.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import math
import sys
import threading
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ima.errors import ImaError

if TYPE_CHECKING:
    from ima.messages import Message
    from ima.runs import RunningGraph

STREAMS = ("laser", "sonar", "odom", "dmu", "compass", "camera", "cmd")
TWIST_TYPES = ("geometry_msgs/msg/Twist", "geometry_msgs/msg/TwistStamped")


def plain(msg: Message, full: bool = False) -> dict[str, Any]:
    """A message as plain values; arrays as their shape and range unless ``full``."""
    import numpy as np

    out: dict[str, Any] = {"type": msg.type_name}
    for f in dataclasses.fields(msg):  # type: ignore[arg-type]
        value = getattr(msg, f.name)
        if f.name == "header":
            out["stamp"] = value.stamp
            out["seq"] = value.seq
            if value.frame_id:
                out["frame_id"] = value.frame_id
        elif isinstance(value, np.ndarray):
            if full:
                out[f.name] = value.tolist()
            else:
                finite = value[np.isfinite(value)] if value.dtype.kind == "f" else value
                span = (
                    [float(finite.min()), float(finite.max())] if finite.size else None
                )  # fmt: skip
                out[f.name] = {"shape": list(value.shape), "dtype": str(value.dtype), "range": span}
        else:
            out[f.name] = value
    return out


# --- which graph, which topic ------------------------------------------------------------------


@dataclass(frozen=True)
class Topic:
    """One output of a running graph, by the framework's name and the robot's."""

    address: str  # agent/output
    type_name: str  # ima/LaserScan
    ros: str | None = None  # /laser, from the robot's description
    ros_type: str | None = None  # sensor_msgs/msg/LaserScan


@dataclass(frozen=True)
class Run:
    """A running graph as its launcher's run folder describes it (read without importing it)."""

    folder: Path
    spec: dict[str, Any]

    @property
    def name(self) -> str:
        return str(self.spec["graph"].get("graph", "?"))

    @property
    def agents(self) -> dict[str, Any]:
        return dict(self.spec["graph"].get("agents", {}))

    def running(self) -> RunningGraph:
        from ima.runs import read

        return read(self.folder)


def _runs() -> list[Run]:
    from ima import run_folder

    out = []
    for folder in run_folder.live():
        try:
            out.append(Run(folder, json.loads((folder / "graph.json").read_text())))
        except (OSError, ValueError):
            continue  # a launcher still writing its spec
    return out


def pick(ref: str | None) -> Run:
    """The running graph ``ref`` names (its name or run folder); the latest one without."""
    if ref is not None and Path(ref).is_dir():
        try:
            return Run(Path(ref), json.loads((Path(ref) / "graph.json").read_text()))
        except (OSError, ValueError) as exc:
            raise ImaError(f"not a run folder of a running graph: {exc}", file=ref) from None
    runs = _runs()
    matches = [r for r in runs if ref is None or r.name == ref]
    listing = ", ".join(f"{r.name} ({r.folder})" for r in runs) or "none"
    if not matches:
        raise ImaError(
            f"no running graph called '{ref}'" if ref else "no graph is running",
            hint=f"running: {listing}",
        )
    if len(matches) > 1:
        print(
            f"[ima] {len(matches)} graphs running; the latest: {matches[0].name} "
            f"({matches[0].folder}); --run names another",
            file=sys.stderr,
        )
    return matches[0]


def topics(run: Run) -> list[Topic]:
    """Every output of ``run``, with the robot's ROS topic and type where it has one."""
    types: dict[str, str] | None = run.spec.get("types")
    if types is None:  # a launcher that did not write them: ask the agent classes
        types = {a: t.type_name for a, t in run.running().outputs().items()}
    robot_name = next(
        (e["params"]["robot"] for e in run.agents.values() if "robot" in (e.get("params") or {})),
        None,
    )
    ros: dict[str, tuple[str, str]] = {}
    if robot_name is not None:
        ros = _ros_names(run, robot_name, list(types))
    return [Topic(a, t, *ros.get(a, (None, None))) for a, t in types.items()]


def _ros_names(run: Run, robot_name: str, addresses: list[str]) -> dict[str, tuple[str, str]]:
    """address -> (ROS topic, ROS type): each robot stream from the first agent that gives it
    (the drive for the command), as the robot's description names it."""
    from ima.recording.ros2_codec import default_type
    from ima.robot import load_robot

    try:
        robot = load_robot(robot_name)
    except ImaError:
        return {}
    kinds = {n: str(e.get("kind", "")) for n, e in run.agents.items()}
    out: dict[str, tuple[str, str]] = {}
    for stream in STREAMS:
        topic = robot.topics.get(stream)
        if topic is None:
            continue
        given = [a for a in addresses if a.split("/", 1)[1] == stream
                 and kinds.get(a.split("/", 1)[0]) != "foxglove"]  # fmt: skip
        given.sort(key=lambda a: kinds.get(a.split("/", 1)[0]) != "drive")
        if given:
            ros_type = default_type(robot, stream)  # as the description says it travels
            out[given[0]] = (topic, ros_type)
    return out


def resolve(run: Run, name: str) -> Topic:
    """The topic ``name`` means: an ``agent/output`` or the robot's ROS topic."""
    known = topics(run)
    for t in known:
        if name == t.address:
            return t
    bare = name.lstrip("/")
    for t in known:
        if t.ros is not None and bare == t.ros.lstrip("/"):
            return t
    listing = ", ".join(t.address + (f" ({t.ros})" if t.ros else "") for t in known)
    raise ImaError(f"graph '{run.name}' has no output '{name}'", hint=f"outputs: {listing}")


def _run_and_topic(args: argparse.Namespace) -> tuple[Run, Topic]:
    """``[RUN] TOPIC`` positionals (the run also as ``--run``)."""
    names = list(args.names)
    if len(names) == 2:
        ref, topic = names
    elif len(names) == 1:
        ref, topic = args.run, names[0]
    else:
        raise ImaError("name one topic (and at most one running graph before it)", key="topic")
    run = pick(ref)
    return run, resolve(run, topic)


# --- the subcommands --------------------------------------------------------------------------


def _list(args: argparse.Namespace) -> int:
    run = pick(args.run if args.run is not None else args.ref)
    rows = topics(run)
    if args.json:
        print(json.dumps({"graph": run.name, "topics": [dataclasses.asdict(t) for t in rows]}))
        return 0
    width = max((len(t.address) for t in rows), default=10) + 2
    for t in rows:
        ros = f"{t.ros:<14} {t.ros_type}" if t.ros else ""
        print(f"{t.address:<{width}} {t.type_name:<20} {ros}".rstrip())
    return 0


def _echo(args: argparse.Namespace) -> int:
    run, topic = _run_and_topic(args)
    count = 1 if args.once else args.count
    done = threading.Event()
    seen = [0]

    def show(msg: Message) -> None:
        if done.is_set():
            return
        doc = plain(msg, args.full)
        line = json.dumps(doc, default=str) if args.json else _line(doc)
        print(line, flush=True)
        seen[0] += 1
        if count and seen[0] >= count:
            done.set()

    tap = run.running().tap()
    tap.subscribe(topic.address, show)
    with tap:
        done.wait(args.timeout)
    return 0 if seen[0] else 1


def _line(doc: dict[str, Any]) -> str:
    head = f"[{doc.pop('stamp'):.3f} #{doc.pop('seq')}] {doc.pop('type')}"
    return head + " " + " ".join(f"{k}={v}" for k, v in doc.items())


class Rate:
    """Arrivals of one topic: a rolling window of the last ``window`` messages, and all of them."""

    def __init__(self, window: int) -> None:
        self.stamps: deque[float] = deque(maxlen=window + 1)
        self.arrived: deque[float] = deque(maxlen=window + 1)
        self.count = 0
        self.first_stamp = self.last_stamp = math.nan
        self.first_wall = self.last_wall = math.nan
        self.lock = threading.Lock()

    def note(self, stamp: float, wall: float) -> None:
        with self.lock:
            self.stamps.append(stamp)
            self.arrived.append(wall)
            if not self.count:
                self.first_stamp, self.first_wall = stamp, wall
            self.last_stamp, self.last_wall = stamp, wall
            self.count += 1

    def window(self) -> dict[str, Any] | None:
        """Rate, min, max and standard deviation of the intervals in the window (graph clock),
        and the wall rate; None with fewer than 3 messages."""
        with self.lock:
            stamps, arrived = list(self.stamps), list(self.arrived)
        if len(stamps) < 3:
            return None
        gaps = [b - a for a, b in itertools.pairwise(stamps)]
        mean = sum(gaps) / len(gaps)
        wall = (arrived[-1] - arrived[0]) / (len(arrived) - 1)
        std = math.sqrt(sum((g - mean) ** 2 for g in gaps) / len(gaps))
        return {
            "hz": 1.0 / mean if mean > 0 else None,
            "min_s": min(gaps),
            "max_s": max(gaps),
            "std_s": std,
            "window": len(gaps),
            "wall_hz": 1.0 / wall if wall > 0 else None,
        }

    def summary(self) -> dict[str, Any]:
        """The whole time listened: messages, and their mean rate on each clock."""
        with self.lock:
            n, graph_span = self.count, self.last_stamp - self.first_stamp
            wall_span = self.last_wall - self.first_wall
        return {
            "messages": n,
            "hz": (n - 1) / graph_span if n > 2 and graph_span > 0 else None,
            "wall_hz": (n - 1) / wall_span if n > 2 and wall_span > 0 else None,
        }


def _hz(args: argparse.Namespace) -> int:
    run, topic = _run_and_topic(args)
    rate = Rate(args.window)
    tap = run.running().tap()
    tap.subscribe(topic.address, lambda msg: rate.note(msg.header.stamp, time.monotonic()))
    name = topic.address + (f" ({topic.ros})" if topic.ros else "")
    start = time.monotonic()
    interrupted = False
    with tap:
        try:
            end = math.inf if args.duration is None else start + args.duration
            due = start + 1.0
            while True:
                time.sleep(max(0.0, min(due, end) - time.monotonic()))
                if time.monotonic() >= end:
                    break
                due += 1.0
                w = rate.window()
                if args.json:
                    continue
                if w is None:
                    print(f"{name}: {rate.count} message(s), too few for a rate", flush=True)
                else:
                    print(
                        f"{name}: average rate {_hz_text(w['hz'])} (wall {_hz_text(w['wall_hz'])})"
                        f"  min {w['min_s']:.3f} s  max {w['max_s']:.3f} s"
                        f"  std dev {w['std_s']:.4f} s  window {w['window']}",
                        flush=True,
                    )
        except KeyboardInterrupt:
            interrupted = True
    total = {"topic": topic.address, "ros": topic.ros, **rate.summary(),
             "seconds": round(time.monotonic() - start, 3)}  # fmt: skip
    if args.json:
        print(json.dumps(total))
    else:
        print(
            f"{name}: {total['messages']} messages in {total['seconds']:.1f} s: "
            f"{_hz_text(total['hz'])} on the graph clock, {_hz_text(total['wall_hz'])} of wall time"
        )
    return 130 if interrupted and not rate.count else (0 if rate.count else 1)


def _hz_text(value: float | None) -> str:
    return "-" if value is None else f"{value:.2f} Hz"


def twist_of(type_name: str, text: str) -> tuple[float, float]:
    """(v, omega) of a message given as YAML, as ``ros2 topic pub`` takes it."""
    import yaml

    kind = type_name if "/msg/" in type_name else type_name.replace("/", "/msg/")
    if "/" not in kind:
        kind = f"geometry_msgs/msg/{kind}"
    if kind not in TWIST_TYPES:
        raise ImaError(
            f"'{type_name}' cannot be published into the graph",
            key="type",
            hint=f"the teleop input takes {' or '.join(TWIST_TYPES)}",
        )
    try:
        doc = yaml.safe_load(text) if text.strip() else {}
    except yaml.YAMLError as exc:
        raise ImaError(f"the message is not YAML: {exc}", key="values") from None
    if kind.endswith("TwistStamped") and isinstance(doc, dict):
        doc = doc.get("twist", {})
    if not isinstance(doc, dict):
        raise ImaError("the message must be a mapping such as {linear: {x: 0.2}}", key="values")
    try:
        v = float((doc.get("linear") or {}).get("x", 0.0))
        omega = float((doc.get("angular") or {}).get("z", 0.0))
    except (TypeError, ValueError, AttributeError):
        raise ImaError("linear.x and angular.z must be numbers", key="values") from None
    if not (math.isfinite(v) and math.isfinite(omega)):
        raise ImaError("linear.x and angular.z must be finite", key="values")
    return v, omega


def _pub(args: argparse.Namespace) -> int:
    import struct

    from websockets.sync.client import connect

    v, omega = twist_of(args.type, args.values)
    run = pick(args.run)
    server = next(
        (e.get("params") or {} for e in run.agents.values()
         if e.get("kind") == "foxglove" and (e.get("params") or {}).get("teleop")),
        None,
    )  # fmt: skip
    if server is None:
        raise ImaError(
            f"graph '{run.name}' takes no outside commands",
            hint="launch it with --foxglove --foxglove-teleop: what is published then drives "
            "through the drive's teleop layer and its deadman",
        )
    teleop_topic = args.topic or "/teleop"
    url = f"ws://{server.get('host', '127.0.0.1')}:{server.get('port', 8765)}"
    payload = json.dumps({"linear": {"x": v, "y": 0.0, "z": 0.0},
                          "angular": {"x": 0.0, "y": 0.0, "z": omega}}).encode()  # fmt: skip
    stop = json.dumps({"linear": {"x": 0.0}, "angular": {"z": 0.0}}).encode()
    times = 1 if args.once else args.times
    sent = 0
    try:
        protocols: Any = ["foxglove.websocket.v1"]
        with connect(url, subprotocols=protocols, open_timeout=5) as ws:
            ws.recv(timeout=5)  # serverInfo
            ws.send(json.dumps({"op": "advertise", "channels": [
                {"id": 1, "topic": teleop_topic, "encoding": "json",
                 "schemaName": "geometry_msgs/msg/Twist"}]}))  # fmt: skip
            frame = b"\x01" + struct.pack("<I", 1)
            try:
                while not times or sent < times:
                    ws.send(frame + payload)
                    sent += 1
                    print(f"publishing #{sent}: linear.x {v:g} angular.z {omega:g}", flush=True)
                    if not times or sent < times:
                        time.sleep(1.0 / args.rate)
            except KeyboardInterrupt:
                pass
            if not args.once:
                ws.send(frame + stop)  # stop at once rather than at the deadman
    except OSError as exc:
        raise ImaError(f"cannot reach the graph's Foxglove server at {url}: {exc}") from None
    return 0


def _show(args: argparse.Namespace) -> int:
    run = pick(args.run).running()
    status = run.status().get("agents", {})
    doc = []
    for name in run.graph.order:
        spec = run.graph.agents[name]
        state = status.get(name, {})
        doc.append(
            {
                "agent": name,
                "kind": spec.kind,
                "rate": spec.rate,
                "inputs": {i: c.address for i, c in spec.inputs.items()},
                "pid": state.get("pid"),
                "running": state.get("running"),
                "restarts": state.get("restarts", 0),
                "gaps": state.get("gaps", {}),
            }
        )
    if args.json:
        print(json.dumps({"graph": run.name, "folder": str(run.folder), "agents": doc}))
        return 0
    print(f"graph {run.name} ({run.folder})")
    for a in doc:
        rate = f"{a['rate']:g} Hz" if a["rate"] else "on input"
        up = "running" if a["running"] else "down"
        print(f"  {a['agent']:<14} {a['kind']:<18} {rate:<9} {up:<8} pid {a['pid']}, "
              f"{a['restarts']} restart(s)")  # fmt: skip
        for i, src in a["inputs"].items():
            missed = a["gaps"].get(i, 0)
            print(f"      {i} <- {src}" + (f"  ({missed} missed)" if missed else ""))
    return 0


def register(subparsers: Any) -> None:
    p = subparsers.add_parser("topic", help="look at a running graph's topics, as ros2 topic does")
    sub = p.add_subparsers(dest="topic_command", metavar="list|echo|hz|pub", required=True)
    lst = sub.add_parser("list", help="every topic: the framework's name and type, the robot's")
    lst.add_argument("ref", nargs="?", help="the graph's name or run folder (default: latest)")
    lst.add_argument("--run", default=None, help="the graph's name or run folder")
    lst.add_argument("--json", action="store_true")
    lst.set_defaults(func=_list)
    echo = sub.add_parser("echo", help="print a topic's messages as they come")
    echo.add_argument("names", nargs="+", metavar="[RUN] TOPIC", help="agent/output or /ros_topic")
    echo.add_argument("--run", default=None, help="the graph's name or run folder")
    echo.add_argument("--once", action="store_true", help="print one message and stop")
    echo.add_argument("--count", type=int, default=0, help="stop after this many")
    echo.add_argument("--timeout", type=float, default=None, help="stop after this many s")
    echo.add_argument("--full", action="store_true", help="arrays in full")
    echo.add_argument("--json", action="store_true", help="one JSON object a line")
    echo.set_defaults(func=_echo)
    hz = sub.add_parser("hz", help="a topic's rate, every second, until Ctrl-C")
    hz.add_argument("names", nargs="+", metavar="[RUN] TOPIC", help="agent/output or /ros_topic")
    hz.add_argument("--run", default=None, help="the graph's name or run folder")
    hz.add_argument("--window", type=int, default=100, help="messages in the rolling window")
    hz.add_argument("--duration", type=float, default=None, help="stop after this many s")
    hz.add_argument("--json", action="store_true", help="one JSON summary at the end")
    hz.set_defaults(func=_hz)
    pub = sub.add_parser(
        "pub", help="drive: a Twist to the robot's teleop topic, under the deadman"
    )
    pub.add_argument("type", help="geometry_msgs/msg/Twist (or TwistStamped)")
    pub.add_argument("values", nargs="?", default="", help="YAML, e.g. '{linear: {x: 0.2}}'")
    pub.add_argument("--run", default=None, help="the graph's name or run folder")
    pub.add_argument("--topic", default=None, help="the teleop topic (default /teleop)")
    pub.add_argument("--rate", type=float, default=10.0, help="messages per second (default 10)")
    pub.add_argument("--once", action="store_true", help="one message, then stop")
    pub.add_argument("--times", type=int, default=0, help="this many, then a stop (0: Ctrl-C)")
    pub.set_defaults(func=_pub)


def register_graph(subparsers: Any) -> None:
    p = subparsers.add_parser("graph", help="a running graph's agents")
    sub = p.add_subparsers(dest="graph_command", metavar="show", required=True)
    show = sub.add_parser("show", help="agents, inputs, rates, processes, restarts, gaps")
    show.add_argument("run", nargs="?", help="the graph's name or run folder")
    show.add_argument("--json", action="store_true")
    show.set_defaults(func=_show)
