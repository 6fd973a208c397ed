"""Errands on a network in the simulator: where the robot is put down, where it is sent, and how
each leg went, read off one trial of the trial harness.

An errand is one :class:`~commands.harness.trial.TrialSpec` whose sequencer runs the network
(:mod:`sequencer.network.runtime`): put down ``at`` a route of the network, part way along, and
sent to ``goals`` in turn. The places are found in the world through the routes' models (each
model names its world route; a route's target is the place it reaches), never written twice.
Scoring reads the sequencer's typed state changes: a change between two routes' states is a
handover, one that carries ``arrived`` is a goal reached, one that carries ``replan`` a replan;
the ground-truth path says where the robot really was at each.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from commands.harness.trial import SUCCESS_RADIUS, TrialRun, TrialSpec
from ima.errors import ImaError
from sequencer.network.join import split_name
from sequencer.network.network_file import Network
from sequencer.network.plan import plan
from sequencer.network.runtime import AT_PLACE
from sims.world import World

MOVING = 0.05  # m/s: a robot slower than this about a handover stopped there
HANDOVER_WINDOW = 1.0  # s either side of a handover its speed is read over


def place_positions(network: Network, world: World) -> dict[str, tuple[float, float]]:
    """Every place of the network in the world: the target of a world route that reaches it
    (or the start of one that leaves it), as the routes' models name them.

    Raises:
        ImaError: a model names a route the world does not have, or a place no route touches.
    """
    out: dict[str, tuple[float, float]] = {}
    for r in network.routes:
        route = world.route(r.spec.route, key=f"routes.{r.name}")
        out.setdefault(r.destination, (float(route.target[0]), float(route.target[1])))
    for r in network.routes:
        if r.origin not in out:
            start = world.route(r.spec.route).start
            out[r.origin] = (float(start[0]), float(start[1]))
    return out


@dataclass(frozen=True)
class Errand:
    """Where the robot is put down (``at`` a network route, ``distance`` m along it) and where
    it is sent (``goals``, ``loops`` times round)."""

    at: str
    distance: float
    goals: tuple[str, ...]
    loops: int = 1
    seed: int = 0

    def origin(self, network: Network) -> str:
        """The place the plan starts from: the route's own start within :data:`AT_PLACE` m
        of it, else the place the route reaches (the robot finishes it first)."""
        r = network.route(self.at)
        return r.origin if self.distance <= AT_PLACE else r.destination

    def legs(self, network: Network) -> list[str]:
        """The routes the errand should drive for its first goal, as planned from the truth."""
        r = network.route(self.at)
        rest = [] if self.distance <= AT_PLACE else [r.name]
        return rest + [x.name for x in plan(network, self.origin(network), self.goals[0])]


def errand_spec(
    network: Network,
    network_file: Path,
    world: World,
    errand: Errand,
    robot: str,
    **extra: Any,
) -> TrialSpec:
    """The trial of ``errand``: the robot put down on its route, sent to its goals.

    Raises:
        ImaError: no taught way from where it is put down to the first goal (before it moves).
    """
    errand.legs(network)  # no way there: said now, before anything starts
    for g in errand.goals[1:]:
        if not network.reaching(g):
            raise ImaError(f"no taught route reaches '{g}'", key="goals")
    r = network.route(errand.at)
    world_route = world.route(r.spec.route)
    pose = world_route.pose_at(errand.distance)
    target = place_positions(network, world)[errand.goals[-1]]
    return TrialSpec(
        fsm=network_file,
        world=r.spec.world,
        route=r.spec.route,
        robot=robot,
        start=pose,
        seed=errand.seed,
        network=network_file,
        goals=errand.goals,
        loops=errand.loops,
        target=target,
        **extra,
    )


@dataclass
class LegOutcome:
    route: str
    destination: str
    ended: float  # simulated s
    error: float  # m from its place when it ended
    moving: bool  # the robot kept moving through the handover

    @property
    def success(self) -> bool:
        return self.error <= SUCCESS_RADIUS


@dataclass
class ErrandOutcome:
    """How an errand went: its legs, its arrivals, the replans, where it ended."""

    errand: Errand
    ending: str
    final_error: float
    legs: list[LegOutcome] = field(default_factory=list)
    arrivals: list[tuple[str, float, float]] = field(default_factory=list)  # place, t, error
    replans: int = 0
    planned: list[str] = field(default_factory=list)
    wall_seconds: float = 0.0

    @property
    def success(self) -> bool:
        return self.final_error <= SUCCESS_RADIUS

    def as_dict(self) -> dict[str, Any]:
        return {
            "at": self.errand.at,
            "distance": round(self.errand.distance, 3),
            "goals": list(self.errand.goals),
            "loops": self.errand.loops,
            "seed": self.errand.seed,
            "ending": self.ending,
            "success": self.success,
            "final_error_m": round(self.final_error, 3),
            "planned": self.planned,
            "legs": [
                {
                    "route": leg.route,
                    "to": leg.destination,
                    "ended": round(leg.ended, 2),
                    "error_m": round(leg.error, 3),
                    "success": leg.success,
                    "moving": leg.moving,
                }
                for leg in self.legs
            ],
            "arrivals": [
                {"place": p, "time": round(t, 2), "error_m": round(e, 3)}
                for p, t, e in self.arrivals
            ],
            "replans": self.replans,
            "wall_seconds": round(self.wall_seconds, 1),
        }


def _pose_at(run: TrialRun, t: float) -> tuple[float, float]:
    rows = run.stamped
    i = int(np.searchsorted(rows[:, 0], t))
    i = min(max(i, 0), len(rows) - 1)
    return float(rows[i, 1]), float(rows[i, 2])


def _speed_about(run: TrialRun, t: float) -> float:
    rows = run.stamped
    near = rows[(rows[:, 0] >= t - HANDOVER_WINDOW) & (rows[:, 0] <= t + HANDOVER_WINDOW)]
    if len(near) < 2:
        return 0.0
    steps = np.hypot(*np.diff(near[:, 1:3], axis=0).T)
    return float(steps.sum() / max(near[-1, 0] - near[0, 0], 1e-9))


def score_errand(
    run: TrialRun, errand: Errand, network: Network, places: dict[str, tuple[float, float]]
) -> ErrandOutcome:
    """Each leg's end (a handover or an arrival) against its place, from the true path."""
    out = ErrandOutcome(
        errand,
        str(run.ending),
        run.final_error,
        planned=errand.legs(network),
        wall_seconds=run.wall_seconds,
    )
    if not len(run.stamped):
        return out
    for change in run.changes:
        ev = change.evidence
        if "replan" in ev:
            out.replans += 1
            continue
        if not change.previous:
            continue
        src, _ = split_name(change.previous)
        dst, _ = split_name(change.state)
        ended = src != dst or "arrived" in ev
        if not ended or src not in {r.name for r in network.routes}:
            continue
        place = network.route(src).destination
        x, y = _pose_at(run, change.time)
        error = math.hypot(x - places[place][0], y - places[place][1])
        more = "arrived" not in ev or change.state != change.previous
        moving = _speed_about(run, change.time) >= MOVING if more else True
        out.legs.append(LegOutcome(src, place, change.time, error, moving))
        if "arrived" in ev:
            out.arrivals.append((str(ev["arrived"]), change.time, error))
    return out


__all__ = [
    "Errand",
    "ErrandOutcome",
    "LegOutcome",
    "errand_spec",
    "place_positions",
    "score_errand",
]
