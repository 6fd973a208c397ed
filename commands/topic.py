"""``ima topic list|echo|hz`` and ``ima graph show``: a running graph, looked at from outside.

The graph is found by its name or its run folder (:mod:`ima.runs`; with one graph running it
may be left out). ``list`` prints every output with its message type; ``echo`` prints the
messages of one output as they come (arrays summarised, ``--json`` for one JSON object a
line); ``hz`` measures an output's rate over a window; ``graph show`` prints each agent's kind,
rate, inputs, process, restarts and missed messages.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import threading
import time
from typing import Any

import numpy as np

from ima.errors import ImaError
from ima.messages import Message
from ima.runs import RunningGraph, find


def plain(msg: Message, full: bool = False) -> dict[str, Any]:
    """A message as plain values; arrays as their shape and range unless ``full``."""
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


def _topic_of(run: RunningGraph, topic: str) -> str:
    outputs = run.outputs()
    if topic not in outputs:
        raise ImaError(
            f"graph '{run.name}' has no output '{topic}'",
            hint=f"outputs: {', '.join(outputs)}",
        )
    return topic


def _list(args: argparse.Namespace) -> int:
    run = find(args.run)
    for address, tp in run.outputs().items():
        print(f"{address:<32} {tp.type_name}")
    return 0


def _echo(args: argparse.Namespace) -> int:
    run = find(args.run)
    topic = _topic_of(run, args.topic)
    done = threading.Event()
    seen = [0]

    def show(msg: Message) -> None:
        if done.is_set():
            return
        doc = plain(msg, args.full)
        line = json.dumps(doc, default=str) if args.json else _line(doc)
        print(line, flush=True)
        seen[0] += 1
        if args.count and seen[0] >= args.count:
            done.set()

    tap = run.tap()
    tap.subscribe(topic, show)
    with tap:
        done.wait(args.timeout)
    return 0 if seen[0] else 1


def _line(doc: dict[str, Any]) -> str:
    head = f"[{doc.pop('stamp'):.3f} #{doc.pop('seq')}] {doc.pop('type')}"
    return head + " " + " ".join(f"{k}={v}" for k, v in doc.items())


def _hz(args: argparse.Namespace) -> int:
    run = find(args.run)
    topic = _topic_of(run, args.topic)
    stamps: list[float] = []
    arrived: list[float] = []

    def note(msg: Message) -> None:
        stamps.append(msg.header.stamp)
        arrived.append(time.monotonic())

    tap = run.tap()
    tap.subscribe(topic, note)
    with tap:
        time.sleep(args.window)
    rate = rate_of(stamps)
    wall = rate_of(arrived)
    result = {"topic": topic, "messages": len(stamps), "hz": rate, "wall_hz": wall}
    if args.json:
        print(json.dumps(result))
    elif rate is None:
        print(f"{topic}: {len(stamps)} message(s) in {args.window:g} s: too few for a rate")
    else:
        print(f"{topic}: {rate:.2f} Hz on the graph clock ({wall or 0:.2f} Hz of wall time), "
              f"{len(stamps)} messages in {args.window:g} s")  # fmt: skip
    return 0 if stamps else 1


def rate_of(stamps: list[float]) -> float | None:
    """Messages per second from their stamps (the median interval); None for fewer than 3."""
    if len(stamps) < 3:
        return None
    gaps = np.diff(np.sort(np.asarray(stamps, dtype=float)))
    gaps = gaps[gaps > 0]
    return float(1.0 / np.median(gaps)) if gaps.size else None


def _show(args: argparse.Namespace) -> int:
    run = find(args.run)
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
    p = subparsers.add_parser("topic", help="look at a running graph's outputs")
    sub = p.add_subparsers(dest="topic_command", metavar="list|echo|hz", required=True)
    lst = sub.add_parser("list", help="every output and its message type")
    lst.add_argument("run", nargs="?", help="the graph's name or run folder")
    lst.set_defaults(func=_list)
    echo = sub.add_parser("echo", help="print an output's messages as they come")
    echo.add_argument("run", help="the graph's name or run folder")
    echo.add_argument("topic", help="agent/output")
    echo.add_argument("--count", type=int, default=0, help="stop after this many")
    echo.add_argument("--timeout", type=float, default=None, help="stop after this many s")
    echo.add_argument("--full", action="store_true", help="arrays in full")
    echo.add_argument("--json", action="store_true", help="one JSON object a line")
    echo.set_defaults(func=_echo)
    hz = sub.add_parser("hz", help="an output's rate")
    hz.add_argument("run", help="the graph's name or run folder")
    hz.add_argument("topic", help="agent/output")
    hz.add_argument("--window", type=float, default=3.0, help="seconds to listen")
    hz.add_argument("--json", action="store_true")
    hz.set_defaults(func=_hz)


def register_graph(subparsers: Any) -> None:
    p = subparsers.add_parser("graph", help="a running graph's agents")
    sub = p.add_subparsers(dest="graph_command", metavar="show", required=True)
    show = sub.add_parser("show", help="agents, inputs, rates, processes, restarts, gaps")
    show.add_argument("run", nargs="?", help="the graph's name or run folder")
    show.add_argument("--json", action="store_true")
    show.set_defaults(func=_show)
