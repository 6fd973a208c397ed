"""A network with a known answer, built in memory: three places on a loop (A -> B -> C -> A)
and a long way from A to C across it, each route a chain of straights whose profile is two
features that trace a circle round the loop (so every place on it looks different, and the
end of one route looks like the start of the next); the way across runs outside it."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from sequencer.fsm.spec import BehaviorRef, FsmSpec, ProfileSpec, StateSpec
from sequencer.network.network_file import Network, NetworkRoute
from tests.sequencer.test_filter import chain

AT = tuple(np.linspace(0.0, 1.0, 11))
LOOP = {"A_to_B": (0.0, 6.0), "B_to_C": (6.0, 14.0), "C_to_A": (14.0, 19.0)}  # loop s, m
LENGTH = 19.0
ACROSS = 16.0  # m, A to C across the loop (longer than A -> B -> C, 14 m)
NOISE = 0.1


def loop_features(s: float) -> dict[str, float]:
    """What the robot sees at loop coordinate ``s`` (m from A)."""
    a = 2 * math.pi * (s % LENGTH) / LENGTH
    return {"laser.front": 3.0 + 2.0 * math.cos(a), "laser.left": 3.0 + 2.0 * math.sin(a)}


def across_features(d: float) -> dict[str, float]:
    """What the robot sees ``d`` m along the way across, from A's view to C's: out beyond the
    loop's circle of views within 2 m of A, round it the other way, and back in at C's."""
    f = min(max(d / ACROSS, 0.0), 1.0)
    a = f * (2 * math.pi * 14.0 / LENGTH - 2 * math.pi)  # from A's angle to C's, clockwise
    r = 2.0 + 3.0 * min(1.0, d / 2.0, (ACROSS - d) / 2.0)
    return {"laser.front": 3.0 + r * math.cos(a), "laser.left": 3.0 + r * math.sin(a)}


def seen(route: str, d: float) -> dict[str, float]:
    """The features ``d`` m along ``route``."""
    if route == "A_to_C":
        return across_features(d)
    return loop_features(LOOP[route][0] + d)


def _straights(route: str, length: float, parts: int) -> list[StateSpec]:
    out = []
    step = length / parts
    for k in range(parts):
        rows = [seen(route, k * step + a * step) for a in AT]
        feats = {f: tuple(r[f] for r in rows) for f in rows[0]}
        out.append(
            StateSpec(
                f"e{k + 1}",
                BehaviorRef("move_forward", {"v": 0.3}),
                {"mean": step / 0.3, "max": 1.2 * step / 0.3},
                {"mean": step, "max": 1.1 * step, "std": 0.05 * step},
                {f: float(np.mean(v)) for f, v in feats.items()},
                profile=ProfileSpec(
                    AT, feats, {f: (NOISE,) * len(AT) for f in feats}, (0.0,) * len(AT)
                ),
                rotation={"mean": 0.0, "std": 0.01},
            )
        )
    return out


def route_fsm(route: str, length: float, parts: int = 2) -> FsmSpec:
    return replace(chain(*_straights(route, length, parts)), route=route)


def network() -> Network:
    """A, B and C round the loop, and the long way across from A to C."""
    routes = [
        NetworkRoute(name, name[0], name[-1], Path(f"{name}/fsm.yaml"), route_fsm(name, s1 - s0))
        for name, (s0, s1) in LOOP.items()
    ]
    across = route_fsm("A_to_C", ACROSS)
    routes.append(NetworkRoute("A_to_C", "A", "C", Path("A_to_C/fsm.yaml"), across))
    return Network("test", {"A": "", "B": "", "C": ""}, tuple(routes), Path("network.yaml"))
