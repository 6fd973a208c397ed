"""Where on a network the robot stands: one look, weighed on every route's states at once.

Every route's learned profile is an observation model of the places it passes. Spread evenly
over all of them (each state weighed by its demonstrated duration, as the filter spreads over one
route), one features sample gives a belief over (route, state, progress): the routes that pass
the place the robot sees share it. The routes' models learned different features, so a feature a
state does not expect counts as an ordinary match (one noise s.d.), not a perfect one: a route is
not preferred for knowing less. The yaw is left out: the odometry frame says nothing of the
network's frames until the robot is placed.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np

from sequencer.features.candidates import period_of
from sequencer.fsm.belief import ChainBelief, Unit
from sequencer.fsm.filter import (
    Observation,
    build_legs,
    evidence_features,
    shared_likelihood,
)
from sequencer.fsm.spec import EndSpec, FsmSpec
from sequencer.network.join import split_name, state_name
from sequencer.network.network_file import Network


@dataclass(frozen=True)
class Location:
    """One look's answer: the likeliest route, its state and how far along it, with the
    belief's share of every route."""

    route: str
    state: str
    fraction: float  # of the state behind the robot
    metres: float  # into the state, in its unit (m for a straight)
    p_route: dict[str, float]

    @property
    def sure(self) -> float:
        return self.p_route.get(self.route, 0.0)


class Locator:
    """The belief over every state of every route of ``network``, from one sample at a time.

    Args:
        network: the places and routes.
    """

    def __init__(self, network: Network) -> None:
        self.network = network
        chains = []
        for r in network.routes:
            states = tuple(
                replace(
                    s,
                    name=state_name(r.name, s.name),
                    profile=None if s.profile is None else replace(s.profile, heading=None),
                )
                for s in r.spec.states
            )
            chains.append(replace(r.spec, states=states, initial=states[0].name))
        every = tuple(s for c in chains for s in c.states)
        first = network.routes[0].spec
        self.spec = FsmSpec(
            world=first.world,
            route="network",
            tau=first.tau,
            initial=every[0].name,
            accepting=(every[-1].name,),
            states=every,
            transitions=(),
            end=EndSpec(every[-1].name, (), 0.0, 0.0),
        )
        self.names = evidence_features(self.spec)
        # each route's cells on its own grid and noise floors, as its own filter has them
        built = [build_legs(c, self.names) for c in chains]
        legs = [g for b in built for g in b[0]]
        self.directions = [d for b in built for d in b[1]]
        self.chains = chains
        # where a state does not expect a feature, it is as noisy there as the feature's
        # typical noise over the network (its density's height is weighed: normalised)
        self.legs, self._average = shared_likelihood(legs)
        self.leg_of = {g.name: g for g in self.legs}  # by joined state name
        self._periods = [period_of(f) for f in self.names]
        self._weights = [max(s.duration["mean"], 1e-3) for s in self.spec.states]
        self._route_of = [split_name(s.name)[0] for s in self.spec.states]

    def observation(self, spec: FsmSpec) -> Observation:
        """The observation model of a chain of the network's states (a plan): these cells, so
        that the plan's evidence and the network's compare."""
        return Observation(self.names, [self.leg_of[s.name] for s in spec.states], self._average)

    def _vector(self, features: Mapping[str, float]) -> np.ndarray:
        x = np.full(len(self.names), np.nan)
        for j, f in enumerate(self.names):
            v = features.get(f)
            if v is not None and np.isfinite(float(v)):
                x[j] = float(v)
        return x

    def belief(self, features: Mapping[str, float]) -> ChainBelief:
        """The belief one look gives, over every state of every route."""
        b = ChainBelief(self.legs, self._periods, average=self._average)
        b.spread_over(list(range(len(self.legs))), self._weights)
        b.observe(self._vector(features))
        return b

    def locate(self, features: Mapping[str, float]) -> Location:
        """The likeliest place on the network for ``features``."""
        b = self.belief(features)
        p = b.marginals()[:-1]
        by_route: dict[str, float] = {}
        for k, route in enumerate(self._route_of):
            by_route[route] = by_route.get(route, 0.0) + float(p[k])
        k = int(np.argmax(p))
        m = b.mass[k]
        cell = int(np.argmax(m)) if m.sum() > 0 else 0
        route, state = split_name(self.spec.states[k].name)
        g = self.legs[k]
        return Location(
            route=route,
            state=state,
            fraction=float(g.fraction()[cell]),
            metres=float(g.cells[cell]),
            p_route={r: round(v, 4) for r, v in by_route.items()},
        )


class NetworkBelief:
    """The belief over every route of the network, tracked: one
    :class:`~sequencer.fsm.belief.ChainBelief` per route, weighed against each other by how well
    each explains the samples (a mixture), moved by odometry along each, and passed on at a
    route's end to the start of every route that leaves the place it reaches.

    Args:
        locator: the network's states on their grids (what one look weighs).
    """

    def __init__(self, locator: Locator) -> None:
        self.locator = locator
        self.routes = [r.name for r in locator.network.routes]
        self._slices: list[slice] = []
        k = 0
        for c in locator.chains:
            self._slices.append(slice(k, k + len(c.states)))
            k += len(c.states)
        self.beliefs = [
            ChainBelief(locator.legs[sl], locator._periods, average=locator._average)
            for sl in self._slices
        ]
        self._leaving = {
            i: [j for j, s in enumerate(locator.network.routes) if s.origin == r.destination]
            for i, r in enumerate(locator.network.routes)
        }
        self.weights = np.full(len(self.beliefs), 1.0 / len(self.beliefs))

    def begin(self, features: Mapping[str, float]) -> None:
        """Spread over every state of every route (by duration), weighed by the first look."""
        durations = self.locator._weights
        prior = np.array([sum(durations[sl]) for sl in self._slices])
        x = self.locator._vector(features)
        logs = []
        for b, sl in zip(self.beliefs, self._slices, strict=True):
            b.spread_over(list(range(len(b.legs))), durations[sl])
            logs.append(b.observe(x))
        self._reweigh(np.log(prior / prior.sum()), np.array(logs))

    def _reweigh(self, base: np.ndarray, logs: np.ndarray) -> float:
        """Weights by ``base`` (log prior) plus each route's log evidence; returns the log
        evidence of the sample over the whole network."""
        ll = base + np.where(np.isfinite(logs), logs, -np.inf)
        if not np.isfinite(ll).any():
            return -math.inf  # nothing explains the sample: keep the weights as they were
        top = float(ll.max())
        w = np.exp(ll - top)
        self.weights = w / w.sum()
        return top + math.log(float(w.sum()))

    def update(
        self, features: Mapping[str, float], metres: float, seconds: float, radians: float
    ) -> float:
        """One sample: odometry's increments moved along every route, then the look weighed.

        Returns:
            The sample's log evidence over the whole network (what the plan's is compared with).
        """
        by_unit = {Unit.METRES: metres, Unit.SECONDS: seconds, Unit.RADIANS: radians}
        dirs = self.locator.directions
        for b, sl in zip(self.beliefs, self._slices, strict=True):
            b.predict([by_unit[g.unit] * d for g, d in zip(b.legs, dirs[sl], strict=True)])
        # what passed a route's end begins the routes that leave the place it reaches
        moved = np.zeros(len(self.beliefs))
        for i, b in enumerate(self.beliefs):
            if self._leaving[i] and b.done > 0:
                moved[i] = self.weights[i] * b.done
                b.done = 0.0
                b._normalise()
        w = self.weights - moved
        for i, share in enumerate(moved):
            out = self._leaving[i]
            for j in out:
                add = share / len(out)
                b = self.beliefs[j]
                total = w[j] + add
                if total <= 0:
                    continue
                b.mass = [m * (w[j] / total) for m in b.mass]
                b.done *= w[j] / total
                b.mass[0][0] += add / total
                w[j] = total
        self.weights = np.maximum(w, 0.0) / max(float(np.sum(np.maximum(w, 0.0))), 1e-300)
        x = self.locator._vector(features)
        logs = np.array([b.observe(x) for b in self.beliefs])
        return self._reweigh(np.log(np.maximum(self.weights, 1e-300)), logs)

    def location(self) -> Location:
        """The likeliest route, and its likeliest state and place."""
        i = int(np.argmax(self.weights))
        b = self.beliefs[i]
        p = b.marginals()[:-1]
        k = int(np.argmax(p))
        m = b.mass[k]
        cell = int(np.argmax(m)) if m.sum() > 0 else 0
        g = b.legs[k]
        route, state = split_name(self.locator.chains[i].states[k].name)
        return Location(
            route=route,
            state=state,
            fraction=float(g.fraction()[cell]),
            metres=float(g.cells[cell]),
            p_route={r: round(float(w), 4) for r, w in zip(self.routes, self.weights, strict=True)},
        )

    def share(self, region: Mapping[str, tuple[float, float]]) -> float:
        """The belief's share on ``region`` (joined state name -> stretch of it, in its unit)."""
        total = 0.0
        for i, b in enumerate(self.beliefs):
            for k, s in enumerate(self.locator.chains[i].states):
                if s.name in region:
                    lo, hi = region[s.name]
                    cells = b.legs[k].cells
                    total += self.weights[i] * float(b.mass[k][(cells >= lo) & (cells <= hi)].sum())
        return total


__all__ = ["Location", "Locator", "NetworkBelief"]
