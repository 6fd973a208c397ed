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

from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np

from sequencer.features.candidates import period_of
from sequencer.fsm.belief import ChainBelief
from sequencer.fsm.filter import build_legs, evidence_features
from sequencer.fsm.spec import EndSpec, FsmSpec
from sequencer.network.join import split_name, state_name
from sequencer.network.network_file import Network

UNKNOWN = 1.0  # noise s.d.: how well a feature a state does not expect is taken to match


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
        legs = [g for c in chains for g in build_legs(c, self.names)[0]]
        # where a state does not expect a feature, it is as noisy there as the feature's
        # typical noise over the network (its density's height is weighed: normalised)
        expected = np.concatenate([g.expected for g in legs])
        noise = np.concatenate([g.noise for g in legs])
        typical = np.array(
            [
                float(np.median(noise[np.isfinite(expected[:, j]), j]))
                if np.isfinite(expected[:, j]).any()
                else 1.0
                for j in range(len(self.names))
            ]
        )
        self.legs = [
            replace(g, noise=np.where(np.isfinite(g.expected), g.noise, typical[None, :]))
            for g in legs
        ]
        self._periods = [period_of(f) for f in self.names]
        self._weights = [max(s.duration["mean"], 1e-3) for s in self.spec.states]
        self._route_of = [split_name(s.name)[0] for s in self.spec.states]

    def _vector(self, features: Mapping[str, float]) -> np.ndarray:
        x = np.full(len(self.names), np.nan)
        for j, f in enumerate(self.names):
            v = features.get(f)
            if v is not None and np.isfinite(float(v)):
                x[j] = float(v)
        return x

    def belief(self, features: Mapping[str, float]) -> ChainBelief:
        """The belief one look gives, over every state of every route."""
        b = ChainBelief(self.legs, self._periods, unknown=UNKNOWN, normalised=True)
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

    def share(
        self, features: Mapping[str, float], region: Mapping[str, tuple[float, float]]
    ) -> float:
        """The belief's share, from one look, on ``region``: joined state name -> the stretch
        of it (from, to; in its unit) that counts."""
        b = self.belief(features)
        total = 0.0
        for k, s in enumerate(self.spec.states):
            if s.name in region:
                lo, hi = region[s.name]
                cells = self.legs[k].cells
                total += float(b.mass[k][(cells >= lo) & (cells <= hi)].sum())
        return total


__all__ = ["Location", "Locator"]
