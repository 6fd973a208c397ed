"""The graph's safety wiring: every path to a base's command input passes a safety gate.

The drive (or whatever agent a graph names in ``safety_agents``) is where the deadman, the
emergency stop and the limits sit, so it must stand between every source of motion and the
wheels. An agent class says which input moves the wheels (``Agent.base_input``) and whether it
is such a gate (``Agent.safety_gate``); this module walks the connections back from each base's
command input, stopping at gates. What it reaches without passing one is a path that avoids the
gate: an agent that feeds itself from nothing (a joystick, a forger) or from the base's own
sensors (a sequencer wired straight to the wheels) is refused. Relays between the gate and the
base (a fault drill, a recorder's tap) pass, as long as everything they hear comes from a gate.
A gate fed its own output back through relays is refused too. A graph that means it says
``unsafe_wiring: true``; the launcher then warns at every start.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class Node:
    """What the check needs of one agent: its connected inputs and its role."""

    sources: Mapping[str, str]  # input -> producing agent
    base_input: str | None = None
    gate: bool = False
    gate_output: str | None = None  # the gate's output the base obeys
    feeds: Mapping[str, str] | None = None  # input -> producing agent's output


def bypasses(nodes: Mapping[str, Node]) -> list[str]:
    """Every way a command can reach a base without passing a gate, as sentences (empty: the
    wiring is safe)."""
    found: list[str] = []
    for name, node in nodes.items():
        if node.base_input is None or node.base_input not in node.sources:
            continue
        start = node.sources[node.base_input]
        if nodes[start].gate:
            continue
        seen: set[str] = set()
        todo = [start]
        while todo:
            agent = todo.pop()
            if agent in seen:
                continue
            seen.add(agent)
            here = nodes[agent]
            if agent == name:
                found.append(
                    f"'{start}' drives the command input '{node.base_input}' of '{name}' from "
                    f"that base's own outputs, past no safety agent"
                )
                break
            if not here.sources:
                found.append(
                    f"'{agent}' reaches the command input '{node.base_input}' of '{name}' "
                    "without passing a safety agent (the drive)"
                )
                break
            todo.extend(src for src in here.sources.values() if not nodes[src].gate)
    for name, node in nodes.items():
        if node.gate:
            found.extend(_loops(nodes, name))
    return found


def _loops(nodes: Mapping[str, Node], gate: str) -> list[str]:
    """A gate's inputs fed by its own command output, directly or through relays (agents with
    one connected input; a base is none: what it senses is the world, not the command)."""
    out = []
    want = nodes[gate].gate_output
    for inp, src in nodes[gate].sources.items():
        agent, output = src, (nodes[gate].feeds or {}).get(inp)
        hops: set[str] = set()
        while (
            agent != gate
            and agent not in hops
            and len(nodes[agent].sources) == 1
            and nodes[agent].base_input is None
        ):
            hops.add(agent)
            ((relay_in, producer),) = nodes[agent].sources.items()
            agent, output = producer, (nodes[agent].feeds or {}).get(relay_in)
        if agent == gate and (want is None or output == want):
            out.append(f"the safety agent '{gate}' is fed its own output on its input '{inp}'")
    return out
