"""The graph file: agents, their kinds, parameters, rates, connections and restart policies.

A graph is validated as a whole before anything starts, from YAML (with file and line in every
error) or from a plain dict (the same checks, for commands that assemble graphs in code).
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Literal

from ima.agent import Agent, Policy
from ima.config.yamltree import KeyPath, Located, read_yaml
from ima.errors import ImaError
from ima.messages import Clock, Message
from ima.params import ParamError, build_params, param_fields, params_to_plain
from ima.registry import GRAPH_GROUP, KindError, group, resolve_kind

RestartKind = Literal["never", "on-failure", "always"]
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_-]*$")
_TOP_KEYS = {
    "graph", "clock", "clock_owner", "lockstep", "lockstep_timeout", "transport", "host",
    "agents",
}  # fmt: skip
_AGENT_KEYS = {"kind", "rate", "params", "inputs", "restart", "description"}
_RESTART_KEYS = {"policy", "max_restarts", "window", "backoff"}
_INPUT_KEYS = {"from", "policy", "depth"}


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


@dataclass(slots=True)
class Graph:
    """A validated graph; ``order`` is the fixed agent order both runners use."""

    name: str
    agents: dict[str, AgentSpec]
    clock: Literal["wall", "sim"] = "wall"
    clock_owner: str | None = None
    lockstep: bool = False
    lockstep_timeout: float = 5.0
    transport: Literal["ipc", "tcp"] = "ipc"
    host: str = "127.0.0.1"
    file: str | None = None
    order: list[str] = field(default_factory=list)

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
        agents = {}
        for name, spec in self.agents.items():
            agents[name] = {
                "kind": spec.kind,
                "params": params_to_plain(spec.params),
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
        out: dict[str, Any] = {
            "graph": self.name,
            "clock": self.clock,
            "lockstep": self.lockstep,
            "lockstep_timeout": self.lockstep_timeout,
            "transport": self.transport,
            "host": self.host,
            "agents": agents,
        }
        if self.clock_owner is not None:
            out["clock_owner"] = self.clock_owner
        return out


def load_graph(
    path_or_text: str | Path, overrides: dict[str, dict[str, Any]] | None = None
) -> Graph:
    """Read and validate a graph from a built-in graph's name, a file path or YAML text."""
    if isinstance(path_or_text, str) and _NAME.match(path_or_text):
        path_or_text = builtin_graph(path_or_text)
    text, file = _source(path_or_text)
    located = read_yaml(text, file)
    graph = _build(located, overrides)
    return graph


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


def _source(path_or_text: str | Path) -> tuple[str, str | None]:
    if isinstance(path_or_text, Path) or (
        "\n" not in path_or_text and path_or_text.endswith((".yaml", ".yml"))
    ):
        path = Path(path_or_text)
        try:
            return path.read_text(), str(path)
        except OSError as exc:
            raise ImaError(f"cannot read graph file: {exc.strerror}", file=path) from None
    return str(path_or_text), None


class _Checker:
    """Raises errors located by key path, with the file and line when there are any."""

    def __init__(self, located: Located) -> None:
        self.loc = located

    def fail(self, what: str, path: KeyPath, hint: str | None = None) -> ImaError:
        return ImaError(
            what,
            file=self.loc.file,
            line=self.loc.line(path),
            key=".".join(str(p) for p in path) or None,
            hint=hint,
        )

    def mapping(self, value: Any, path: KeyPath, what: str) -> dict[str, Any]:
        if value is None:
            return {}
        if not isinstance(value, dict):
            raise self.fail(f"{what} must be a mapping, got {type(value).__name__}", path)
        return value

    def unknown_keys(self, value: dict[str, Any], allowed: set[str], path: KeyPath) -> None:
        for key in value:
            if key not in allowed:
                hint = f"allowed: {', '.join(sorted(allowed))}"
                raise self.fail(f"unknown key '{key}'", (*path, key), hint=hint)

    def choice(self, value: Any, options: tuple[str, ...], path: KeyPath) -> str:
        if value not in options:
            raise self.fail(f"expected one of {', '.join(options)}, got {value!r}", path)
        return value

    def number(self, value: Any, path: KeyPath, positive: bool = True) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(f"expected a number, got {value!r}", path)
        if positive and value <= 0:
            raise self.fail(f"expected a positive number, got {value!r}", path)
        return float(value)


def _build(located: Located, overrides: dict[str, dict[str, Any]] | None) -> Graph:
    ck = _Checker(located)
    top = located.value
    if not isinstance(top, dict):
        raise ck.fail("a graph must be a mapping with an 'agents' section", ())
    ck.unknown_keys(top, _TOP_KEYS, ())
    name = top.get("graph", Path(located.file).stem if located.file else "graph")
    if not isinstance(name, str):
        raise ck.fail("the graph name must be a string", ("graph",))
    clock = ck.choice(top.get("clock", "wall"), ("wall", "sim"), ("clock",))
    transport = ck.choice(top.get("transport", "ipc"), ("ipc", "tcp"), ("transport",))
    host = top.get("host", "127.0.0.1")
    if not isinstance(host, str):
        raise ck.fail("host must be a string such as 127.0.0.1", ("host",))
    lockstep = top.get("lockstep", False)
    if not isinstance(lockstep, bool):
        raise ck.fail("lockstep must be true or false", ("lockstep",))
    if lockstep and clock != "sim":
        raise ck.fail("lockstep needs clock: sim", ("lockstep",), hint="set clock: sim")
    timeout = ck.number(top.get("lockstep_timeout", 5.0), ("lockstep_timeout",))
    raw_agents = top.get("agents")
    if not isinstance(raw_agents, dict) or not raw_agents:
        raise ck.fail("the graph needs a non-empty 'agents' mapping", ("agents",))
    overrides = dict(overrides or {})
    for agent in overrides:
        if agent not in raw_agents:
            raise ImaError(
                f"override names unknown agent '{agent}'",
                key=agent,
                hint=f"agents: {', '.join(raw_agents)}",
            )

    specs: dict[str, AgentSpec] = {}
    pending_inputs: dict[str, dict[str, Any]] = {}
    for agent_name, raw in raw_agents.items():
        path: KeyPath = ("agents", agent_name)
        if not isinstance(agent_name, str) or not _NAME.match(agent_name):
            raise ck.fail(
                f"bad agent name {agent_name!r}", path, hint="letters, digits, '_' and '-'"
            )
        raw = ck.mapping(raw, path, f"agent '{agent_name}'")
        ck.unknown_keys(raw, _AGENT_KEYS, path)
        kind = raw.get("kind")
        if not isinstance(kind, str):
            raise ck.fail(f"agent '{agent_name}' needs a 'kind'", (*path, "kind"))
        try:
            cls = resolve_kind(kind)
        except KindError as exc:
            raise ck.fail(str(exc), (*path, "kind")) from None
        specs[agent_name] = _agent_spec(ck, agent_name, cls, raw, overrides.get(agent_name, {}))
        pending_inputs[agent_name] = ck.mapping(raw.get("inputs"), (*path, "inputs"), "inputs")

    for agent_name, raw_inputs in pending_inputs.items():
        specs[agent_name].inputs = _connections(ck, agent_name, specs, raw_inputs)

    owner = top.get("clock_owner")
    if clock == "sim":
        if owner is None:
            raise ck.fail("clock: sim needs clock_owner", ("clock",), hint="name the simulator")
        if owner not in specs:
            raise ck.fail(f"clock_owner '{owner}' is not an agent of the graph", ("clock_owner",))
        if specs[owner].cls.outputs.get("clock") is not Clock:
            raise ck.fail(
                f"clock_owner '{owner}' must declare an output 'clock' of type ima/Clock",
                ("clock_owner",),
            )
        if specs[owner].rate is None:
            raise ck.fail(f"clock_owner '{owner}' needs a rate", ("agents", owner))
    elif owner is not None:
        raise ck.fail("clock_owner only applies with clock: sim", ("clock_owner",))

    graph = Graph(
        name=name,
        agents=specs,
        clock=clock,  # type: ignore[arg-type]
        clock_owner=owner,
        lockstep=lockstep,
        lockstep_timeout=timeout,
        transport=transport,  # type: ignore[arg-type]
        host=host,
        file=located.file,
    )
    graph.order = _order(graph, list(raw_agents))
    return graph


def _agent_spec(
    ck: _Checker, name: str, cls: type[Agent], raw: dict[str, Any], override: dict[str, Any]
) -> AgentSpec:
    path: KeyPath = ("agents", name)
    values = dict(ck.mapping(raw.get("params"), (*path, "params"), "params"))
    override = dict(override)
    rate = raw.get("rate")
    if "rate" in override:  # an override wins over both places a file can give the rate
        rate = override.pop("rate")
        values.pop("rate", None)
    values.update(override)
    if rate is not None:
        rate = ck.number(rate, (*path, "rate"))
    has_rate_param = "rate" in param_fields(cls.Params)
    if has_rate_param and rate is not None:
        if "rate" in values and values["rate"] != rate:
            raise ck.fail(
                f"agent '{name}': rate {rate:g} and params.rate {values['rate']} disagree",
                (*path, "rate"),
                hint="give the rate once",
            )
        values["rate"] = rate
    try:
        params = build_params(cls.Params, values)
    except ParamError as exc:
        raise ck.fail(f"agent '{name}': {exc.what}", (*path, "params", exc.key)) from None
    if has_rate_param:
        rate = params.rate
        if rate is not None:
            rate = ck.number(rate, (*path, "params", "rate"))
    for service, method in cls.services.items():
        if not callable(getattr(cls, method, None)):
            what = f"{cls.__name__} declares service '{service}' but has no method '{method}'"
            raise ck.fail(what, path)
    restart = _restart(ck, raw.get("restart"), (*path, "restart"))
    return AgentSpec(name, raw["kind"], cls, rate, params, {}, restart)


def _restart(ck: _Checker, raw: Any, path: KeyPath) -> RestartPolicy:
    if raw is None:
        return RestartPolicy()
    if isinstance(raw, str):
        raw = {"policy": raw}
    raw = ck.mapping(raw, path, "restart")
    ck.unknown_keys(raw, _RESTART_KEYS, path)
    policy = ck.choice(raw.get("policy", "on-failure"), ("never", "on-failure", "always"), (
        *path, "policy"))  # fmt: skip
    count = raw.get("max_restarts", 3)
    if isinstance(count, bool) or not isinstance(count, int) or count < 0:
        raise ck.fail(f"max_restarts must be a whole number >= 0, got {count!r}", (
            *path, "max_restarts"))  # fmt: skip
    window = ck.number(raw.get("window", 30.0), (*path, "window"))
    backoff = ck.number(raw.get("backoff", 0.5), (*path, "backoff"), positive=False)
    return RestartPolicy(policy, count, window, backoff)  # type: ignore[arg-type]


def _connections(
    ck: _Checker, name: str, specs: dict[str, AgentSpec], raw_inputs: dict[str, Any]
) -> dict[str, Connection]:
    cls = specs[name].cls
    out: dict[str, Connection] = {}
    for input_name, raw in raw_inputs.items():
        path: KeyPath = ("agents", name, "inputs", input_name)
        declared = cls.inputs.get(input_name)
        if declared is None:
            known = ", ".join(cls.inputs) or "none"
            raise ck.fail(f"{cls.__name__} has no input '{input_name}' (inputs: {known})", path)
        policy, depth = declared.policy, declared.depth
        if isinstance(raw, dict):
            ck.unknown_keys(raw, _INPUT_KEYS, path)
            source = raw.get("from")
            if "policy" in raw:
                policy = ck.choice(raw["policy"], ("latest", "queue"), (*path, "policy"))
                if "depth" not in raw:
                    depth = 1 if policy == "latest" else max(declared.depth, 1000)
            if "depth" in raw:
                depth = raw["depth"]
                if isinstance(depth, bool) or not isinstance(depth, int) or depth < 1:
                    raise ck.fail(f"depth must be a whole number >= 1, got {depth!r}", (
                        *path, "depth"))  # fmt: skip
        else:
            source = raw
        if not isinstance(source, str) or source.count("/") != 1:
            raise ck.fail(f"input '{input_name}' must name 'agent/output', got {source!r}", path)
        src_agent, src_output = source.split("/")
        if src_agent not in specs:
            raise ck.fail(f"input '{input_name}' names unknown agent '{src_agent}'", path)
        src_cls = specs[src_agent].cls
        out_type = src_cls.outputs.get(src_output)
        if out_type is None:
            known = ", ".join(src_cls.outputs) or "none"
            raise ck.fail(
                f"agent '{src_agent}' has no output '{src_output}' (outputs: {known})", path
            )
        if declared.type is not Message and out_type is not declared.type:
            raise ck.fail(
                f"type mismatch: '{source}' carries {out_type.type_name or out_type.__name__}, "
                f"input '{input_name}' takes {declared.type.type_name}",
                path,
            )
        out[input_name] = Connection(input_name, src_agent, src_output, policy, depth)
    for input_name, declared in cls.inputs.items():
        if declared.required and input_name not in out:
            raise ck.fail(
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
