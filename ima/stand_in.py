"""Stand-ins for the agent classes a worker process does not run.

A worker rebuilds the whole graph (its order, its connections, who feeds whom) but runs one
agent. Importing every kind's module for that (a simulator's physics, a sequencer's learner)
made each of a large graph's processes pay for all of them: 61 processes of the real kinds never
started on 2 cores. The launcher, which loaded the real classes, writes what the graph needs of
each kind (inputs, outputs and their message types, the base input and the safety output) into
the run's spec; a worker stands a class built from that in for every kind but its own. The
graph it builds is the launcher's (same order, same connections); only the other agents'
parameters are taken as the launcher already validated them.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from ima import registry
from ima.agent import Agent, Input
from ima.graph import Graph
from ima.messages import Message, message_type


def declarations(graph: Graph) -> dict[str, dict[str, Any]]:
    """What the graph needs of each kind, as plain values, by kind.

    Args:
        graph: a graph loaded with its real agent classes.

    Returns:
        For each kind: its inputs (name -> policy, depth), its outputs (name -> message type
        name), its ``base_input`` and ``safety_output``.
    """
    out: dict[str, dict[str, Any]] = {}
    for spec in graph.agents.values():
        cls = spec.cls
        out[spec.kind] = {
            "inputs": {n: [i.policy, i.depth] for n, i in cls.inputs.items()},
            "outputs": {n: t.type_name for n, t in cls.outputs.items()},
            "base_input": cls.base_input,
            "safety_output": cls.safety_output,
        }
    return out


def stand_in(kind: str, declared: dict[str, Any], params: set[str]) -> type[Agent] | None:
    """A class with ``kind``'s declarations and a parameter record holding ``params`` as given;
    None if one of its message types is not known in this process (a plug-in's own type: then
    the real class is imported after all)."""
    try:
        # "": any message (an output declared as the base Message)
        outputs = {n: message_type(t) if t else Message for n, t in declared["outputs"].items()}
    except Exception:
        return None
    inputs = {n: Input(Message, p, d) for n, (p, d) in declared["inputs"].items()}
    record = dataclasses.make_dataclass(
        "Params", [(p, Any, dataclasses.field(default=None)) for p in sorted(params)]
    )
    attrs = {
        "inputs": inputs,
        "outputs": outputs,
        "services": {},
        "base_input": declared["base_input"],
        "safety_output": declared["safety_output"],
        "Params": record,
        "__module__": __name__,
    }
    return type(f"StandIn[{kind}]", (Agent,), attrs)


@contextmanager
def standing_in(data: dict[str, Any], kinds: dict[str, dict[str, Any]], own: str) -> Iterator[None]:
    """While open, every kind of the graph ``data`` but ``own`` resolves to its stand-in.

    Args:
        data: the graph as plain values (``Graph.to_dict``).
        kinds: :func:`declarations` of the launcher's graph.
        own: the kind whose real class is imported.
    """
    params: dict[str, set[str]] = {}
    for entry in data.get("agents", {}).values():
        params.setdefault(entry["kind"], set()).update((entry.get("params") or {}).keys())
    classes: dict[str, type[Agent]] = {}
    for kind, declared in kinds.items():
        if kind != own and (cls := stand_in(kind, declared, params.get(kind, set()))):
            classes[kind] = cls
    with registry.overriding(classes):
        yield
