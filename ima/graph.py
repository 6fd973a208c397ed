"""The graph file: agents, their kinds, parameters, rates, connections and restart policies.

A graph is validated as a whole before anything starts, from YAML (with file and line in every
error) or from a plain dict (the same checks, for commands that assemble graphs in code). The
file's shape is declared once (:class:`GraphFile`) and checked by the config layer; what needs
the whole graph (kinds that resolve, connections whose types match, the clock's owner) is
checked here.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field

from ima.agent import Agent, Policy
from ima.config import KeyPath, Located, fields_of, read_yaml, to_plain, validate
from ima.config.types import Count, Hz, PositiveCount, PositiveSeconds, Seconds
from ima.errors import ImaError
from ima.messages import Clock, Message
from ima.registry import GRAPH_GROUP, KindError, group, resolve_kind
from ima.wiring import Node, bypasses

RestartKind = Literal["never", "on-failure", "always"]
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_-]*$")


# --- the file's shape ------------------------------------------------------------------------


@dataclass
class InputEntry:
    """``{from: agent/output, policy: latest|queue, depth: N}``."""

    source: Annotated[str, Field(alias="from")]
    policy: Policy | None = None
    depth: PositiveCount | None = None


@dataclass
class RestartEntry:
    policy: RestartKind = "on-failure"
    max_restarts: Count = 3
    window: PositiveSeconds = 30.0
    backoff: Seconds = 0.5


@dataclass
class AgentEntry:
    kind: str
    rate: Hz | None = None
    params: dict[str, Any] | None = None
    inputs: dict[str, str | InputEntry] | None = None
    restart: RestartKind | RestartEntry | None = None
    description: str = ""
    host: str | None = None  # the machine it runs on, one of ``hosts``
    grace: PositiveSeconds = 3.0  # seconds its teardown may take before it is killed


@dataclass
class SecurityEntry:
    """CURVE on every link: ``keys`` holds this host's ``<key>.key_secret`` and the others'
    ``<name>.key`` (made by ``ima keys``); ``clients`` names the keys that may connect."""

    keys: str
    key: str | None = None
    clients: list[str] | None = None


@dataclass
class HostEntry:
    """One machine of a graph that spans several: where its outputs bind (``address``, ports
    from ``port`` up in graph order) and the name of its key pair."""

    address: str
    port: Annotated[int, Field(ge=1024, le=65000)]
    key: str | None = None


@dataclass
class GraphFile:
    """A graph file as written: see the README's "Agent graphs" for each key."""

    agents: dict[str, AgentEntry]
    graph: str | None = None
    clock: Literal["wall", "sim"] = "wall"
    clock_owner: str | None = None
    lockstep: bool = False
    lockstep_timeout: PositiveSeconds = 5.0
    start_timeout: PositiveSeconds | None = None  # s for every agent to be ready
    transport: Literal["ipc", "tcp"] = "ipc"
    host: str = "127.0.0.1"
    security: SecurityEntry | None = None
    insecure: bool = False
    hosts: dict[str, HostEntry] | None = None
    unsafe_wiring: bool = False
    safety_agents: list[str] | None = None
    robot: str | None = None  # the robot of every agent that takes one


@dataclass
class _Rate:
    rate: Hz


# --- the validated graph ---------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Connection:
    """Input ``input`` of an agent fed by ``agent/output``, with its backlog policy."""

    input: str
    agent: str
    output: str
    policy: Policy
    depth: int

    @property
    def address(self) -> str:
        return f"{self.agent}/{self.output}"


@dataclass(frozen=True, slots=True)
class RestartPolicy:
    """When a crashed agent comes back: at most ``max_restarts`` within ``window`` seconds."""

    policy: RestartKind = "never"
    max_restarts: int = 3
    window: float = 30.0
    backoff: float = 0.5


@dataclass(slots=True)
class AgentSpec:
    name: str
    kind: str
    cls: type[Agent]
    rate: float | None
    params: Any
    inputs: dict[str, Connection]
    restart: RestartPolicy
    host: str | None = None
    grace: float = 3.0


@dataclass(frozen=True, slots=True)
class Security:
    """The graph's ``security:`` section (see :mod:`ima.security`)."""

    keys: str
    key: str | None = None
    clients: tuple[str, ...] | None = None


@dataclass(frozen=True, slots=True)
class Host:
    """One machine of a multi-host graph."""

    name: str
    address: str
    port: int
    key: str


@dataclass(slots=True)
class Graph:
    """A validated graph; ``order`` is the fixed agent order both runners use."""

    name: str
    agents: dict[str, AgentSpec]
    clock: Literal["wall", "sim"] = "wall"
    clock_owner: str | None = None
    lockstep: bool = False
    lockstep_timeout: float = 5.0
    start_timeout: float | None = None  # None: the launcher's default for the graph's size
    transport: Literal["ipc", "tcp"] = "ipc"
    host: str = "127.0.0.1"
    file: str | None = None
    order: list[str] = field(default_factory=list)
    security: Security | None = None
    insecure: bool = False
    hosts: dict[str, Host] = field(default_factory=dict)
    unsafe_wiring: bool = False
    safety_agents: tuple[str, ...] = ()
    robot: str | None = None  # the graph's ``robot:``, given to every agent that takes one

    @classmethod
    def from_dict(
        cls, data: dict[str, Any], overrides: dict[str, dict[str, Any]] | None = None
    ) -> Graph:
        """A graph from plain values, validated exactly like a file."""
        return _build(Located(data, {}, None), overrides)

    def subscribers(self, address: str) -> list[tuple[str, Connection]]:
        """Every (agent, connection) fed by ``agent/output``, in graph order."""
        return [
            (name, conn)
            for name in self.order
            for conn in self.agents[name].inputs.values()
            if conn.address == address
        ]

    def to_dict(self) -> dict[str, Any]:
        """Plain values that :meth:`from_dict` turns back into this graph."""
        agents: dict[str, dict[str, Any]] = {}
        for name, spec in self.agents.items():
            agents[name] = {
                "kind": spec.kind,
                "params": to_plain(spec.params),
                "inputs": {
                    c.input: {"from": c.address, "policy": c.policy, "depth": c.depth}
                    for c in spec.inputs.values()
                },
                "restart": {
                    "policy": spec.restart.policy,
                    "max_restarts": spec.restart.max_restarts,
                    "window": spec.restart.window,
                    "backoff": spec.restart.backoff,
                },
            }
            if spec.rate is not None:
                agents[name]["rate"] = spec.rate
            if spec.host is not None:
                agents[name]["host"] = spec.host
            agents[name]["grace"] = spec.grace
        out: dict[str, Any] = {
            "graph": self.name,
            "clock": self.clock,
            "lockstep": self.lockstep,
            "lockstep_timeout": self.lockstep_timeout,
            "start_timeout": self.start_timeout,
            "transport": self.transport,
            "host": self.host,
            "agents": agents,
        }
        if self.clock_owner is not None:
            out["clock_owner"] = self.clock_owner
        if self.security is not None:
            sec = self.security
            out["security"] = {"keys": sec.keys, "key": sec.key, "clients": sec.clients}
        if self.insecure:
            out["insecure"] = True
        if self.unsafe_wiring:
            out["unsafe_wiring"] = True
        if self.safety_agents:
            out["safety_agents"] = list(self.safety_agents)
        if self.robot is not None:
            out["robot"] = self.robot
        if self.hosts:
            out["hosts"] = {
                h.name: {"address": h.address, "port": h.port, "key": h.key}
                for h in self.hosts.values()
            }
        return out


def load_graph(
    path_or_text: str | Path, overrides: dict[str, dict[str, Any]] | None = None
) -> Graph:
    """Read and validate a graph from a built-in graph's name, a file path or YAML text."""
    if isinstance(path_or_text, str) and _NAME.match(path_or_text):
        path_or_text = builtin_graph(path_or_text)
    if isinstance(path_or_text, Path) or (
        "\n" not in path_or_text and path_or_text.endswith((".yaml", ".yml"))
    ):
        located = read_yaml(Path(path_or_text), what="graph file")
    else:
        located = read_yaml(path_or_text)
    return _build(located, overrides)


def builtin_graphs() -> dict[str, Path]:
    """Graph files shipped by installed packages (entry-point group ``ima.graphs``: each entry
    names a package whose ``*.yaml`` files are graphs), by their stem."""
    out: dict[str, Path] = {}
    for ep in group(GRAPH_GROUP).values():
        folder = resources.files(ep.value)
        for item in sorted(folder.iterdir(), key=lambda i: i.name):
            if item.name.endswith(".yaml"):
                out.setdefault(item.name.removesuffix(".yaml"), Path(str(item)))
    return out


def builtin_graph(name: str) -> Path:
    """The built-in graph file called ``name``; a clear error listing the known ones."""
    known = builtin_graphs()
    if name not in known:
        raise ImaError(
            f"no built-in graph '{name}'",
            hint=f"built-in graphs: {', '.join(sorted(known)) or 'none'}; or give a .yaml path",
        )
    return known[name]


def _build(doc: Located, overrides: dict[str, dict[str, Any]] | None) -> Graph:
    if not isinstance(doc.value, dict):
        raise doc.error("a graph must be a mapping with an 'agents' section", ())
    top = validate(GraphFile, doc.value, doc)
    name = top.graph or (Path(doc.file).stem if doc.file else "graph")
    if top.lockstep and top.clock != "sim":
        raise doc.error("lockstep needs clock: sim", ("lockstep",), hint="set clock: sim")
    if not top.agents:
        raise doc.error("the graph needs a non-empty 'agents' mapping", ("agents",))
    overrides = dict(overrides or {})
    for agent in overrides:
        if agent not in top.agents:
            raise ImaError(
                f"override names unknown agent '{agent}'",
                key=agent,
                hint=f"agents: {', '.join(top.agents)}",
            )

    specs: dict[str, AgentSpec] = {}
    for agent_name, entry in top.agents.items():
        path: KeyPath = ("agents", agent_name)
        if not isinstance(agent_name, str) or not _NAME.match(agent_name):
            raise doc.error(
                f"bad agent name {agent_name!r}", path, hint="letters, digits, '_' and '-'"
            )
        try:
            cls = resolve_kind(entry.kind)
        except KindError as exc:
            raise doc.error(str(exc), (*path, "kind")) from None
        specs[agent_name] = _agent_spec(
            doc, agent_name, cls, entry, overrides.get(agent_name, {}), top.robot
        )
    for agent_name, entry in top.agents.items():
        specs[agent_name].inputs = _connections(doc, agent_name, specs, entry.inputs or {})

    owner = top.clock_owner
    if top.clock == "sim":
        if owner is None:
            raise doc.error("clock: sim needs clock_owner", ("clock",), hint="name the simulator")
        if owner not in specs:
            raise doc.error(f"clock_owner '{owner}' is not an agent of the graph", ("clock_owner",))
        if specs[owner].cls.outputs.get("clock") is not Clock:
            raise doc.error(
                f"clock_owner '{owner}' must declare an output 'clock' of type ima/Clock",
                ("clock_owner",),
            )
        if specs[owner].rate is None:
            raise doc.error(f"clock_owner '{owner}' needs a rate", ("agents", owner))
    elif owner is not None:
        raise doc.error("clock_owner only applies with clock: sim", ("clock_owner",))

    hosts = {n: Host(n, h.address, h.port, h.key or n) for n, h in (top.hosts or {}).items()}
    for agent_name, entry in top.agents.items():
        if hosts and entry.host not in hosts:
            raise doc.error(
                f"agent '{agent_name}' runs on no known host (host: {entry.host!r})",
                ("agents", agent_name, "host"),
                hint=f"name one of the graph's hosts: {', '.join(hosts)}",
            )
        if not hosts and entry.host is not None:
            raise doc.error(
                f"agent '{agent_name}' names host '{entry.host}' but the graph has no hosts:",
                ("agents", agent_name, "host"),
                hint="declare hosts: {name: {address: ..., port: ...}} or drop the host",
            )
    if hosts and top.lockstep:
        raise doc.error(
            "lockstep across hosts is not supported",
            ("lockstep",),
            hint="run a lockstep graph on one machine; across hosts use lockstep: false",
        )
    security = None
    if top.security is not None:
        sec = top.security
        keys = Path(sec.keys).expanduser()
        if not keys.is_absolute() and doc.file is not None:
            keys = Path(doc.file).parent / keys
        clients = tuple(sec.clients) if sec.clients is not None else None
        security = Security(str(keys), sec.key, clients)
    graph = Graph(
        name=name,
        agents=specs,
        clock=top.clock,
        clock_owner=owner,
        lockstep=top.lockstep,
        lockstep_timeout=top.lockstep_timeout,
        start_timeout=top.start_timeout,
        transport=top.transport,
        host=top.host,
        file=doc.file,
        security=security,
        insecure=top.insecure,
        hosts=hosts,
        unsafe_wiring=top.unsafe_wiring,
        safety_agents=tuple(top.safety_agents or ()),
        robot=top.robot,
    )
    _check_wiring(doc, graph)
    for agent_name, entry in top.agents.items():
        specs[agent_name].host = entry.host
        specs[agent_name].grace = entry.grace
    graph.order = _order(graph, list(top.agents))
    return graph


def _agent_spec(
    doc: Located,
    name: str,
    cls: type[Agent],
    entry: AgentEntry,
    override: dict[str, Any],
    robot: str | None = None,
) -> AgentSpec:
    path: KeyPath = ("agents", name)
    values = dict(entry.params or {})
    if robot is not None and "robot" in fields_of(cls.Params):
        if values.get("robot", robot) != robot:
            raise doc.error(
                f"agent '{name}' says robot '{values['robot']}', the graph robot '{robot}'",
                (*path, "params", "robot"),
                hint="give the robot once, at the graph's robot:",
            )
        values["robot"] = robot
    override = dict(override)
    rate = entry.rate
    if "rate" in override:  # an override wins over both places a file can give the rate
        rate = validate(_Rate, {"rate": override.pop("rate")}, doc, path).rate
        values.pop("rate", None)
    values.update(override)
    has_rate_param = "rate" in fields_of(cls.Params)
    if has_rate_param and rate is not None:
        if "rate" in values and values["rate"] != rate:
            raise doc.error(
                f"agent '{name}': rate {rate:g} and params.rate {values['rate']} disagree",
                (*path, "rate"),
                hint="give the rate once",
            )
        values["rate"] = rate
    params = validate(cls.Params, values, doc, (*path, "params"))
    declared_rate = getattr(params, "rate", None)
    if has_rate_param and declared_rate is not None:
        rate = validate(_Rate, {"rate": declared_rate}, doc, (*path, "params")).rate
    for service, method in cls.services.items():
        if not callable(getattr(cls, method, None)):
            what = f"{cls.__name__} declares service '{service}' but has no method '{method}'"
            raise doc.error(what, path)
    restart = entry.restart
    if restart is None:
        policy = RestartPolicy()
    else:
        if isinstance(restart, str):
            restart = RestartEntry(policy=restart)
        policy = RestartPolicy(
            restart.policy, restart.max_restarts, restart.window, restart.backoff
        )
    return AgentSpec(name, entry.kind, cls, rate, params, {}, policy)


def _check_wiring(doc: Located, graph: Graph) -> None:
    """Refuse a graph with a path to a base's command input that avoids every safety agent
    (:mod:`ima.wiring`), unless it says ``unsafe_wiring: true``."""
    for i, name in enumerate(graph.safety_agents):
        if name not in graph.agents:
            raise doc.error(f"safety agent '{name}' is not an agent", ("safety_agents", i))
    nodes = {
        name: Node(
            sources={c.input: c.agent for c in spec.inputs.values()},
            base_input=spec.cls.base_input,
            gate=spec.cls.safety_output is not None or name in graph.safety_agents,
            gate_output=spec.cls.safety_output,
            feeds={c.input: c.output for c in spec.inputs.values()},
        )
        for name, spec in graph.agents.items()
    }
    found = bypasses(nodes)
    if found and not graph.unsafe_wiring:
        raise doc.error(
            "unsafe wiring: " + "; ".join(found),
            ("agents",),
            hint="connect the base's command input to the drive's cmd (or name your own "
            "safety agent in safety_agents), or say unsafe_wiring: true",
        )


def _connections(
    doc: Located, name: str, specs: dict[str, AgentSpec], raw_inputs: dict[str, str | InputEntry]
) -> dict[str, Connection]:
    cls = specs[name].cls
    out: dict[str, Connection] = {}
    for input_name, raw in raw_inputs.items():
        path: KeyPath = ("agents", name, "inputs", input_name)
        declared = cls.inputs.get(input_name)
        if declared is None:
            known = ", ".join(cls.inputs) or "none"
            raise doc.error(f"{cls.__name__} has no input '{input_name}' (inputs: {known})", path)
        policy, depth = declared.policy, declared.depth
        if isinstance(raw, InputEntry):
            source = raw.source
            if raw.policy is not None:
                policy = raw.policy
                if raw.depth is None:
                    depth = 1 if policy == "latest" else max(declared.depth, 1000)
            if raw.depth is not None:
                depth = raw.depth
        else:
            source = raw
        if source.count("/") != 1:
            raise doc.error(f"input '{input_name}' must name 'agent/output', got {source!r}", path)
        src_agent, src_output = source.split("/")
        if src_agent not in specs:
            raise doc.error(f"input '{input_name}' names unknown agent '{src_agent}'", path)
        src_cls = specs[src_agent].cls
        out_type = src_cls.outputs.get(src_output)
        if out_type is None:
            known = ", ".join(src_cls.outputs) or "none"
            raise doc.error(
                f"agent '{src_agent}' has no output '{src_output}' (outputs: {known})", path
            )
        if declared.type is not Message and out_type is not declared.type:
            raise doc.error(
                f"type mismatch: '{source}' carries {out_type.type_name or out_type.__name__}, "
                f"input '{input_name}' takes {declared.type.type_name}",
                path,
            )
        out[input_name] = Connection(input_name, src_agent, src_output, policy, depth)
    for input_name, declared in cls.inputs.items():
        if declared.required and input_name not in out:
            raise doc.error(
                f"required input '{input_name}' of agent '{name}' is not connected",
                ("agents", name),
                hint=f"add inputs: {{{input_name}: agent/output}}",
            )
    return out


def _order(graph: Graph, yaml_order: list[str]) -> list[str]:
    """Upstream first, the clock owner before all; cycles broken in file order."""
    order: list[str] = []
    remaining = list(yaml_order)
    if graph.clock_owner is not None:
        order.append(graph.clock_owner)
        remaining.remove(graph.clock_owner)
    while remaining:
        placed = set(order)
        for name in remaining:
            producers = {c.agent for c in graph.agents[name].inputs.values()} - {name}
            if all(p in placed or p not in remaining for p in producers):
                break
        else:
            name = remaining[0]
        order.append(name)
        remaining.remove(name)
    return order
