"""The network file: places and the taught routes between them, as data (``ima_network: 1``).

A building is taught as routes: the lab to the elevator, the elevator to the kitchen, a patrol
loop. Each route is a model folder (``fsm.yaml`` and ``exemplar.npz``, as ``ima learn`` writes
it); the network file says which place each one leaves from and which it reaches. A place that
several routes share is a junction: the end of one route is the start of the next, recognised
there by the learned features at both, never by a coordinate. Schema, version 1::

    ima_network: 1
    name: <str>
    description: <str, optional>
    places:                        # every place a route leaves from or reaches
      <place>: <description, may be empty>
    routes:
      - from: <place>
        to: <place>
        model: <folder with fsm.yaml, relative to this file>
        name: <str, optional; default <from>_to_<to>>

A route is driven only the way it was taught. Every problem is an :class:`~ima.errors.ImaError`
naming the file, the line and the key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

from pydantic import Field

from ima.config import Located, read_yaml, validate
from ima.errors import ImaError
from sequencer.fsm.spec import FsmSpec, read_fsm

VERSION = 1
FSM_FILE = "fsm.yaml"


@dataclass(frozen=True)
class NetworkRoute:
    """One taught route of a network: where it leaves from and goes to, and its model."""

    name: str
    origin: str  # the place it leaves from (``from`` in the file)
    destination: str  # the place it reaches (``to``)
    fsm_path: Path
    spec: FsmSpec

    @property
    def length(self) -> float:
        """The demonstrated distance, m: the sum of its states' mean distances."""
        return float(sum(s.distance["mean"] for s in self.spec.states))


@dataclass(frozen=True)
class Network:
    """Places and the routes between them, read from ``file``."""

    name: str
    places: dict[str, str]  # name -> description
    routes: tuple[NetworkRoute, ...]
    file: Path
    description: str = ""

    def route(self, name: str) -> NetworkRoute:
        """The route called ``name``.

        Raises:
            ImaError: there is no such route (the known ones are named).
        """
        for r in self.routes:
            if r.name == name:
                return r
        raise ImaError(
            f"no route '{name}' in the network",
            file=self.file,
            hint=f"routes: {', '.join(r.name for r in self.routes)}",
        )

    def leaving(self, place: str) -> list[NetworkRoute]:
        """The routes that leave ``place``."""
        return [r for r in self.routes if r.origin == place]

    def reaching(self, place: str) -> list[NetworkRoute]:
        """The routes that reach ``place``."""
        return [r for r in self.routes if r.destination == place]

    def check_place(self, place: str, key: str = "place") -> str:
        """``place`` if the network has it.

        Raises:
            ImaError: it has not (its places are named).
        """
        if place not in self.places:
            raise ImaError(
                f"no place '{place}' in the network '{self.name}'",
                file=self.file,
                key=key,
                hint=f"places: {', '.join(self.places)}",
            )
        return place


@dataclass
class _Route:
    model: str
    name: str | None = None


@dataclass
class NetworkFile:
    """A network file as written (the schema in the module doc); ``from`` and ``to`` are read
    beside it, being Python keywords."""

    ima_network: int
    name: str
    places: Annotated[dict[str, str | None], Field(min_length=1)]
    routes: Annotated[list[dict[str, str]], Field(min_length=1)]
    description: str = ""


def read_network(path: str | Path) -> Network:
    """Read and validate a network file.

    Args:
        path: the network YAML file.

    Returns:
        The network, every route's FSM file read and validated.

    Raises:
        ImaError: the file is missing or wrong; the error names the file, line and key.
    """
    file = Path(path)
    if not file.is_file():
        raise ImaError(
            f"no network file at {file}", key="--network", hint="give a network YAML file"
        )
    file = file.resolve()
    return _build(read_yaml(file, what="network file"), file)


_ROUTE_KEYS = ("from", "to", "model", "name")


def _build(doc: Located, file: Path) -> Network:
    if not isinstance(doc.value, dict):
        raise doc.error(
            "a network file is a mapping (ima_network: 1, places: ..., routes: ...)", ()
        )
    if doc.value.get("ima_network") != VERSION:
        raise doc.error(
            f"unsupported network file version {doc.value.get('ima_network')!r}",
            ("ima_network",),
            hint=f"this reader knows version {VERSION}: begin the file with 'ima_network: 1'",
        )
    raw = validate(NetworkFile, doc.value, doc)
    places = {name: (text or "") for name, text in raw.places.items()}
    routes: list[NetworkRoute] = []
    for i, entry in enumerate(raw.routes):
        path = ("routes", i)
        for key in entry:
            if key not in _ROUTE_KEYS:
                raise doc.error(
                    f"unknown key '{key}' in a route",
                    (*path, key),
                    hint="keys: from, to, model, name",
                )
        ends = []
        for key in ("from", "to"):
            place = entry.get(key)
            if not place:
                raise doc.error(f"a route needs '{key}': the place it {_VERB[key]}", path)
            if place not in places:
                raise doc.error(
                    f"unknown place '{place}'",
                    (*path, key),
                    hint=f"declare it under places:, or use one of {', '.join(places)}",
                )
            ends.append(place)
        origin, destination = ends
        if origin == destination:
            raise doc.error(
                f"route from '{origin}' to itself",
                (*path, "to"),
                hint="a loop is several routes through other places",
            )
        r = validate(_Route, {k: v for k, v in entry.items() if k in ("model", "name")}, doc, path)
        name = r.name or f"{origin}_to_{destination}"
        if any(x.name == name for x in routes):
            raise doc.error(f"route '{name}' is named twice", (*path, "name" if r.name else "to"))
        folder = (file.parent / r.model).resolve()
        fsm_path = folder / FSM_FILE if folder.is_dir() else folder
        if not fsm_path.is_file():
            raise doc.error(
                f"no model at {folder} (no {FSM_FILE})",
                (*path, "model"),
                hint=f"teach it (ima teach --from {origin} --to {destination}), then ima learn",
            )
        spec = read_fsm(fsm_path)
        if not math.isfinite(sum(s.distance["mean"] for s in spec.states)):
            raise doc.error(f"the model of route '{name}' has no finite length", (*path, "model"))
        routes.append(NetworkRoute(name, origin, destination, fsm_path, spec))
    taus = {round(r.spec.tau, 9) for r in routes}
    if len(taus) > 1:
        raise doc.error(
            f"the routes' models sample at different periods ({sorted(taus)} s)",
            ("routes",),
            hint="learn every route of a network from recordings of one robot, at one tau",
        )
    return Network(raw.name, places, tuple(routes), file, raw.description)


_VERB = {"from": "leaves from", "to": "reaches"}

__all__ = ["Network", "NetworkRoute", "read_network"]
