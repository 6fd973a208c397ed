"""The repeat graphs an evaluation trial runs: the learned chain, or a baseline in its place.

Every policy drives through the same drive base (subsumption, deadman, emergency stop, limits)
on the same simulator; only the commanding layer changes. The learned chain runs the repeat
graph of the built-in ``sim-repeat`` graph with the trial's world, start, seed and FSM file;
the baselines run a graph built here, the policy agent on the drive's ``auto`` layer as the
sequencer is in the repeat graph. The
simulator's camera is left off where nothing watches it (it costs most of a step and changes no
other sensor's noise: every sensor has its own seeded stream).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ima.errors import ImaError
from ima.graph import Graph, builtin_graph, load_graph

REPEAT_GRAPH = builtin_graph("sim-repeat")
POLICIES = ("learned", "replay", "odometry")
BASELINE_KINDS = {"replay": "replay-baseline", "odometry": "odometry-repeat"}
SENSOR_RATES = {"laser": 10.0, "sonar": 10.0, "odom": 10.0, "pose": 10.0, "contact": 10.0}


def simulator_params(
    world: str,
    start: tuple[float, float, float],
    seed: int,
    lighting: str | None,
    people: bool,
    slip: float,
) -> dict[str, Any]:
    params: dict[str, Any] = {
        "world": world,
        "start": [float(v) for v in start],
        "seed": int(seed),
        "people": bool(people),
        "slip": float(slip),
    }
    if lighting is not None:
        params["lighting"] = lighting
    return params


def baseline_graph(
    policy: str,
    model: Path,
    sim: dict[str, Any],
) -> Graph:
    """Simulator -> baseline policy -> drive (``auto`` layer, under teleop) -> simulator."""
    inputs = {"odom": "simulator/odom"} if policy == "odometry" else {}
    data = {
        "graph": f"eval-{policy}",
        "clock": "sim",
        "clock_owner": "simulator",
        "lockstep": True,
        "agents": {
            "simulator": {
                "kind": "simulator",
                "rate": 30,
                "params": {
                    **sim,
                    "camera": False,
                    "rates": {**SENSOR_RATES, "dmu": 0.0, "compass": 0.0, "camera": 0.0},
                },
                "inputs": {"cmd": "drive/cmd"},
            },
            "policy": {
                "kind": BASELINE_KINDS[policy],
                "rate": 10,
                "params": {"exemplar": str(model)},
                "inputs": inputs,
            },
            "drive": {
                "kind": "drive",
                "rate": 20,
                "params": {
                    "robot": sim.get("robot", "scooter"),
                    "layers": ["teleop", "auto"],
                    "timeout": 0.5,
                },
                "inputs": {
                    "auto": "policy/cmd",
                    "laser": "simulator/laser",
                    "sonar": "simulator/sonar",
                },
            },
        },
    }
    return Graph.from_dict(data)


def learned_graph(fsm: Path, sim: dict[str, Any]) -> tuple[Graph, list[str]]:
    """The repeat graph with this trial's simulator settings and FSM file."""
    if not REPEAT_GRAPH.exists():
        raise ImaError(
            "the repeat graph is not in the tree",
            file=REPEAT_GRAPH,
            hint="evaluate a baseline with --policy replay|odometry",
        )
    graph = load_graph(REPEAT_GRAPH)
    overrides: dict[str, dict[str, Any]] = {"simulator": dict(sim)}
    watched = []
    for name, spec in graph.agents.items():
        fields = getattr(spec.params, "__dataclass_fields__", {})
        if "fsm" in fields:
            overrides[name] = {"fsm": str(fsm)}
            for out in ("state", "status", "events", "report"):
                if out in spec.cls.outputs:
                    watched.append(f"{name}/{out}")
    if len(overrides) == 1:
        raise ImaError("no agent of the repeat graph takes an 'fsm' parameter", file=REPEAT_GRAPH)
    return load_graph(REPEAT_GRAPH, overrides=overrides), watched


def policy_graph(
    policy: str,
    world: str,
    route: str,
    fsm: Path,
    start: tuple[float, float, float],
    seed: int,
    lighting: str | None,
    people: bool,
    slip: float,
) -> tuple[Graph, list[str]]:
    """One evaluation trial's graph and the addresses whose state/status messages to watch."""
    sim = simulator_params(world, start, seed, lighting, people, slip)
    if policy == "learned":
        return learned_graph(fsm, sim)
    return baseline_graph(policy, fsm.parent, sim), ["policy/status"]
