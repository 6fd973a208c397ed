"""Planning over a network: the cheapest sequence of taught routes from one place to another.

The network is a directed graph of places whose edges are routes, weighed by their demonstrated
distance; scipy's Dijkstra finds the way. A route is an edge one way only: taught from A to B, it
is never driven from B to A. Where there is no way, the error says so before the robot moves and
names what to teach.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_array
from scipy.sparse.csgraph import dijkstra

from ima.errors import ImaError
from sequencer.network.network_file import Network, NetworkRoute


def _edges(network: Network) -> tuple[list[str], dict[tuple[int, int], NetworkRoute]]:
    names = list(network.places)
    index = {p: i for i, p in enumerate(names)}
    best: dict[tuple[int, int], NetworkRoute] = {}
    for r in network.routes:
        key = (index[r.origin], index[r.destination])
        if key not in best or r.length < best[key].length:
            best[key] = r
    return names, best


def distances(network: Network, origin: str) -> dict[str, float]:
    """The demonstrated distance (m) of the cheapest way from ``origin`` to every place
    (``inf`` where there is none)."""
    names, best = _edges(network)
    dist, _ = _search(names, best, names.index(origin))
    return {p: float(d) for p, d in zip(names, dist, strict=True)}


def _search(
    names: list[str], best: dict[tuple[int, int], NetworkRoute], source: int
) -> tuple[np.ndarray, np.ndarray]:
    n = len(names)
    rows = [i for i, _ in best]
    cols = [j for _, j in best]
    # a zero-length route would read as no edge in a sparse matrix: give it a hair of length
    weights = [max(r.length, 1e-6) for r in best.values()]
    graph = csr_array((weights, (rows, cols)), shape=(n, n))
    dist, pred = dijkstra(graph, directed=True, indices=source, return_predecessors=True)
    return np.asarray(dist), np.asarray(pred)


def plan(network: Network, origin: str, goal: str) -> list[NetworkRoute]:
    """The routes to drive, in order, from place ``origin`` to place ``goal`` (none when the
    robot is there already).

    Args:
        network: the places and routes.
        origin: where the robot is (a place of the network).
        goal: where it is to go.

    Returns:
        The cheapest sequence of routes by demonstrated distance.

    Raises:
        ImaError: a place is unknown, or no taught way leads there; the message says what to
            teach.
    """
    network.check_place(origin, "from")
    network.check_place(goal, "place")
    if origin == goal:
        return []
    names, best = _edges(network)
    dist, pred = _search(names, best, names.index(origin))
    j = names.index(goal)
    if not np.isfinite(dist[j]):
        raise no_way(network, origin, goal)
    legs: list[NetworkRoute] = []
    while j != names.index(origin):
        i = int(pred[j])
        legs.append(best[(i, j)])
        j = i
    return legs[::-1]


def no_way(network: Network, origin: str, goal: str) -> ImaError:
    """The error for a place no taught way reaches, naming what to teach."""
    reach = distances(network, origin)
    reached = [p for p, d in reach.items() if np.isfinite(d)]
    back = [r.name for r in network.routes if r.origin == goal and r.destination == origin]
    what = f"no taught way from '{origin}' to '{goal}' in the network '{network.name}'"
    if back:
        what += f" (route {back[0]} goes the other way, and a route is driven only as taught)"
    feeders = sorted({r.origin for r in network.reaching(goal)})
    hint = f"teach one: ima teach --from {origin} --to {goal}"
    if feeders:
        hint += f" (or from '{origin}' to one of {', '.join(feeders)}, which reach '{goal}')"
    others = ", ".join(p for p in reached if p != origin) or "nothing"
    hint += f"; from '{origin}' the robot can reach: {others}"
    return ImaError(what, file=network.file, key="routes", hint=hint)


__all__ = ["distances", "no_way", "plan"]
