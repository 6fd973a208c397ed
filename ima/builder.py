"""Graphs assembled in code: a typed builder that ends in the same validated :class:`Graph`.

The commands that run a trial, teach a route or watch a graph start from a graph file and change
it (the trial's world and seed on the simulator, a judge added, the robot set, a Foxglove server
attached). :class:`GraphBuilder` is where that is done, by name and by type, as dora's
``DataflowBuilder`` does it: agents are added and wired, parameters set, and :meth:`build`
checks the whole as a graph file is checked (:meth:`Graph.from_dict`), so a builder can make
nothing a file could not say. The robot is set once, at graph level (the file's ``robot:``), and
reaches every agent whose parameters take one, known from the agent's class, not from what a
file happened to list.

An agent kind may offer an ``attach(builder, **options)`` class method that adds itself to a
graph wired to what is there (the Foxglove server does); :meth:`GraphBuilder.attach` calls it.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from pathlib import Path
from typing import Any, Protocol, Self, cast

from ima.agent import Agent, Policy
from ima.config import fields_of
from ima.errors import ImaError
from ima.graph import Graph, load_graph
from ima.registry import resolve_kind


class Attachable(Protocol):
    """An agent class that can add itself to a graph being built."""

    @classmethod
    def attach(cls, graph: GraphBuilder, /, **options: Any) -> GraphBuilder: ...


class GraphBuilder:
    """A graph being assembled; :meth:`build` validates it into a :class:`Graph`.

    Every method that changes the graph returns the builder, so that changes chain::

        graph = (
            GraphBuilder.load("sim-repeat")
            .set_params("simulator", world="fgh3", seed=4)
            .add("judge", "judge", rate=2.0, inputs={"pose": "simulator/pose"})
            .set_robot("turtlebot3")
            .build()
        )

    Args:
        name: the graph's name (its runs are filed under it).
        clock: ``"wall"`` or ``"sim"`` (then ``clock_owner`` names the simulator).
        clock_owner: the agent whose ``clock`` output is the graph's time.
        robot: the robot of every agent that takes one (None: each agent's own).
        settings: any other top-level key of a graph file (``lockstep``, ``transport``...).
    """

    def __init__(
        self,
        name: str = "graph",
        *,
        clock: str = "wall",
        clock_owner: str | None = None,
        robot: str | None = None,
        **settings: Any,
    ) -> None:
        self._data: dict[str, Any] = {"graph": name, "clock": clock, **settings, "agents": {}}
        if clock_owner is not None:
            self._data["clock_owner"] = clock_owner
        if robot is not None:
            self._data["robot"] = robot
        self._classes: dict[str, type[Agent]] = {}

    # --- where a graph starts ---------------------------------------------------------------

    @classmethod
    def from_graph(cls, graph: Graph) -> GraphBuilder:
        """A builder holding a validated graph, every agent's parameters in full.

        Args:
            graph: the graph to start from (it is not changed).

        Returns:
            A builder that :meth:`build` s an equal graph until it is changed.
        """
        return cls.from_dict(graph.to_dict())

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> GraphBuilder:
        """A builder holding a graph given as plain values, shaped as a graph file.

        Args:
            data: the mapping a graph file holds (copied: later changes do not reach it).

        Returns:
            The builder; the values are checked when it is built.
        """
        builder = cls()
        builder._data = copy.deepcopy(dict(data))
        builder._data.setdefault("agents", {})
        return builder

    @classmethod
    def load(
        cls, source: str | Path, overrides: dict[str, dict[str, Any]] | None = None
    ) -> GraphBuilder:
        """A builder holding a graph read as :func:`~ima.graph.load_graph` reads it.

        Args:
            source: a built-in graph's name, a file path or YAML text.
            overrides: per agent, parameters that win over the file's.

        Returns:
            The builder.

        Raises:
            ImaError: for a graph that does not validate, with its file and line.
        """
        return cls.from_graph(load_graph(source, overrides))

    # --- what is there ----------------------------------------------------------------------

    @property
    def name(self) -> str:
        """The graph's name."""
        return str(self._data.get("graph") or "graph")

    @property
    def agents(self) -> tuple[str, ...]:
        """The agents' names, in the order they were added."""
        return tuple(self._agents())

    @property
    def clock_owner(self) -> str | None:
        """The agent whose clock the graph runs on (None: the wall clock)."""
        owner = self._data.get("clock_owner")
        return str(owner) if owner is not None else None

    @property
    def robot(self) -> str | None:
        """The graph's robot, if one is set at graph level."""
        robot = self._data.get("robot")
        return str(robot) if robot is not None else None

    def kind_of(self, agent: str) -> str:
        """The kind an agent was added as (``simulator``, ``drive``, ``pkg.mod:Class``...)."""
        return str(self._entry(agent)["kind"])

    def class_of(self, agent: str) -> type[Agent]:
        """The class an agent's kind resolves to.

        Raises:
            ImaError: for an unknown agent, or a kind that resolves to no agent class.
        """
        if agent not in self._classes:
            kind = self.kind_of(agent)
            try:
                self._classes[agent] = resolve_kind(kind)
            except Exception as exc:  # a KindError, or a broken plug-in
                raise ImaError(str(exc), key=f"agents.{agent}.kind") from None
        return self._classes[agent]

    def params_of(self, agent: str) -> dict[str, Any]:
        """A copy of the parameters an agent has been given so far."""
        return copy.deepcopy(dict(self._entry(agent).get("params") or {}))

    def inputs_of(self, agent: str) -> dict[str, str]:
        """Each connected input of an agent and the ``agent/output`` that feeds it."""
        out = {}
        for name, source in (self._entry(agent).get("inputs") or {}).items():
            out[name] = source if isinstance(source, str) else str(source["from"])
        return out

    def takes(self, agent: str, param: str) -> bool:
        """Whether an agent's parameter class has a field ``param``."""
        return param in fields_of(self.class_of(agent).Params)

    # --- changing it ------------------------------------------------------------------------

    def rename(self, name: str) -> Self:
        """Give the graph another name."""
        self._data["graph"] = name
        return self

    def add(
        self,
        name: str,
        kind: str,
        *,
        rate: float | None = None,
        params: Mapping[str, Any] | None = None,
        inputs: Mapping[str, str] | None = None,
        restart: str | None = None,
        host: str | None = None,
    ) -> Self:
        """Add an agent.

        Args:
            name: its name in the graph (letters, digits, ``_`` and ``-``).
            kind: a registered kind or ``package.module:Class``.
            rate: its tick rate, Hz (None: it only reacts to its inputs).
            params: its parameters (the rest are its class's defaults).
            inputs: each input and the ``agent/output`` that feeds it.
            restart: its restart policy (``never``, ``on-failure``, ``always``).
            host: the machine it runs on, in a graph with ``hosts``.

        Returns:
            The builder.

        Raises:
            ImaError: if the graph already has an agent of that name.
        """
        agents = self._agents()
        if name in agents:
            raise ImaError(f"the graph already has an agent '{name}'", key=f"agents.{name}")
        entry: dict[str, Any] = {"kind": kind, "params": dict(params or {})}
        if rate is not None:
            entry["rate"] = float(rate)
        entry["inputs"] = dict(inputs or {})
        if restart is not None:
            entry["restart"] = restart
        if host is not None:
            entry["host"] = host
        agents[name] = entry
        return self

    def remove(self, agent: str) -> Self:
        """Take an agent out (and every input it fed), as if the file never named it."""
        self._entry(agent)
        del self._agents()[agent]
        self._classes.pop(agent, None)
        for other in self._agents().values():
            wired = other.get("inputs") or {}
            for input_name, source in list(wired.items()):
                address = source if isinstance(source, str) else source.get("from", "")
                if str(address).split("/")[0] == agent:
                    del wired[input_name]
        return self

    def set_params(self, agent: str, **values: Any) -> Self:
        """Set some of an agent's parameters (checked against its class when built)."""
        self._entry(agent).setdefault("params", {}).update(values)
        return self

    def unset_params(self, agent: str, *names: str) -> Self:
        """Return some of an agent's parameters to their class's defaults."""
        params = self._entry(agent).get("params") or {}
        for n in names:
            params.pop(n, None)
        return self

    def set_rate(self, agent: str, rate: float) -> Self:
        """Set an agent's tick rate, Hz (also where its parameters carry the rate)."""
        entry = self._entry(agent)
        entry["rate"] = float(rate)
        (entry.get("params") or {}).pop("rate", None)
        return self

    def connect(
        self,
        agent: str,
        input: str,
        source: str,
        *,
        policy: Policy | None = None,
        depth: int | None = None,
    ) -> Self:
        """Feed an agent's input from ``source``, an ``agent/output``.

        Args:
            agent: the agent whose input it is.
            input: the input's name, as its class declares it.
            source: ``agent/output``.
            policy: ``latest`` or ``queue`` (None: as the input declares).
            depth: the queue's depth (None: as the policy gives).

        Returns:
            The builder (types are matched when it is built).
        """
        wire: str | dict[str, Any] = source
        if policy is not None or depth is not None:
            wire = {"from": source}
            if policy is not None:
                wire["policy"] = policy
            if depth is not None:
                wire["depth"] = depth
        self._entry(agent).setdefault("inputs", {})[input] = wire
        return self

    def rewire(self, source: str, to: str) -> Self:
        """Feed every input that ``source`` (an ``agent/output``) feeds from ``to`` instead,
        keeping each input's policy and depth and its place among the agent's inputs."""
        for entry in self._agents().values():
            wired = entry.get("inputs") or {}
            for input_name, wire in wired.items():
                if wire == source:
                    wired[input_name] = to
                elif isinstance(wire, dict) and wire.get("from") == source:
                    wire["from"] = to
        return self

    def disconnect(self, agent: str, input: str) -> Self:
        """Leave an agent's input unconnected (it must not be a required one)."""
        (self._entry(agent).get("inputs") or {}).pop(input, None)
        return self

    def set_robot(self, robot: str) -> Self:
        """The robot of the whole graph: every agent that takes a ``robot`` parameter gets it.

        Args:
            robot: a robot's name (``robots/<name>.yaml``) or a robot file.

        Returns:
            The builder.
        """
        self._data["robot"] = robot
        for agent in self._agents():
            if self.takes(agent, "robot"):
                self.unset_params(agent, "robot")
        return self

    def pace(self) -> bool:
        """Pace the simulated clock to the wall clock (someone watches), where the clock's owner
        takes ``realtime``.

        Returns:
            Whether it was paced: False on the wall clock or an owner with no such parameter.
        """
        owner = self.clock_owner
        if self._data.get("clock") != "sim" or owner is None or not self.takes(owner, "realtime"):
            return False
        self.set_params(owner, realtime=True)
        return True

    def attach(self, kind: str, **options: Any) -> Self:
        """Add an agent of ``kind`` wired to the graph by its class's ``attach`` method.

        Args:
            kind: the agent's kind (``foxglove``).
            options: what its ``attach`` takes (the Foxglove server: ``port``, ``teleop``...).

        Returns:
            The builder.

        Raises:
            ImaError: if that kind cannot attach itself.
        """
        cls = resolve_kind(kind)
        if not callable(getattr(cls, "attach", None)):
            raise ImaError(f"agents of kind '{kind}' cannot attach themselves to a graph")
        cast(Attachable, cls).attach(self, **options)
        return self

    def build(self, overrides: dict[str, dict[str, Any]] | None = None) -> Graph:
        """The validated graph.

        Args:
            overrides: per agent, parameters that win over the builder's.

        Returns:
            The graph, checked as a graph file is (kinds, parameters, wiring, clock).

        Raises:
            ImaError: for whatever a graph file would be refused for.
        """
        return Graph.from_dict(copy.deepcopy(self._data), overrides)

    def to_dict(self) -> dict[str, Any]:
        """A copy of the graph as a graph file's plain values."""
        return copy.deepcopy(self._data)

    # --- inside -----------------------------------------------------------------------------

    def _agents(self) -> dict[str, Any]:
        return cast(dict[str, Any], self._data["agents"])

    def _entry(self, agent: str) -> dict[str, Any]:
        agents = self._agents()
        if agent not in agents:
            raise ImaError(
                f"the graph has no agent '{agent}'",
                key=f"agents.{agent}",
                hint=f"agents: {', '.join(agents) or 'none'}",
            )
        return cast(dict[str, Any], agents[agent])


__all__ = ["Attachable", "GraphBuilder"]
