"""The graphs running now, and what they are doing: the public way to find and watch them.

A launcher keeps its run folder (:mod:`ima.run_folder`) while its graph runs: the graph and its
endpoint table in ``graph.json``, its agents' state (process, restarts, missed messages) in
``status.json``. :func:`running` lists them, :func:`find` picks one by the graph's name or the
folder, and :meth:`RunningGraph.tap` gives a :class:`~ima.tap.Tap` of its outputs (a CURVE
client with this host's keys when the graph has ``security:``). ``ima topic`` and ``ima graph
show`` are built on these; so can a test or a user's script be.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ima import run_folder
from ima.errors import ImaError
from ima.graph import Graph
from ima.launcher import STATUS_FILE
from ima.messages import Message
from ima.security import load_curve
from ima.tap import Tap


@dataclass(frozen=True)
class RunningGraph:
    """One running graph, as its launcher's run folder describes it."""

    folder: Path
    graph: Graph
    endpoints: dict[str, str]
    as_host: str | None = None
    keys: str | None = None

    @property
    def name(self) -> str:
        return self.graph.name

    def outputs(self) -> dict[str, type[Message]]:
        """Every output address (``agent/output``) and its message type, in graph order."""
        return {
            f"{a}/{o}": t
            for a in self.graph.order
            for o, t in self.graph.agents[a].cls.outputs.items()
            if f"{a}/{o}" in self.endpoints
        }

    def status(self) -> dict[str, Any]:
        """The launcher's last word on its agents (rewritten every second)."""
        try:
            return dict(json.loads((self.folder / STATUS_FILE).read_text()))
        except (OSError, ValueError):
            return {}

    def tap(self) -> Tap:
        """A tap of this graph's outputs (subscribe, then start it)."""
        curve = load_curve(self.graph, self.as_host, self.keys)
        return Tap(self.endpoints, curve=curve, graph=self.graph if curve else None)


def read(folder: Path) -> RunningGraph:
    """The running graph of one run folder."""
    try:
        spec = json.loads((folder / "graph.json").read_text())
    except (OSError, ValueError) as exc:
        raise ImaError(f"not a run folder of a running graph: {exc}", file=folder) from None
    return RunningGraph(
        folder=folder,
        graph=Graph.from_dict(spec["graph"]),
        endpoints=dict(spec["endpoints"]),
        as_host=spec.get("as_host"),
        keys=spec.get("keys"),
    )


def running(base: Path | None = None) -> list[RunningGraph]:
    """The graphs this user's launchers are running, newest first."""
    out = []
    for folder in run_folder.live(base):
        try:
            out.append(read(folder))
        except ImaError:
            continue  # a launcher still writing its spec
    return out


def find(ref: str | None = None, base: Path | None = None) -> RunningGraph:
    """The running graph named ``ref`` (or in run folder ``ref``); with no ``ref``, the only
    one running. A clear error lists what runs when it is not found or not unique."""
    if ref is not None and Path(ref).is_dir():
        return read(Path(ref))
    graphs = running(base)
    matches = [g for g in graphs if ref is None or g.name == ref]
    listing = ", ".join(f"{g.name} ({g.folder})" for g in graphs) or "none"
    if not matches:
        raise ImaError(
            f"no running graph called '{ref}'" if ref else "no graph is running",
            hint=f"running: {listing}",
        )
    if len(matches) > 1:
        raise ImaError(
            f"{len(matches)} graphs are running{f' called {ref!r}' if ref else ''}",
            hint=f"name one by its run folder: {listing}",
        )
    return matches[0]
