"""Where agent classes come from: installed entry points, or an explicit ``module:Class``.

Nothing in a graph file is executed; a kind names code that is already installed (entry-point
group ``ima.agents``) or importable, which keeps graph files data.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from importlib.metadata import EntryPoint, entry_points
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ima.agent import Agent

AGENT_GROUP = "ima.agents"
COMMAND_GROUP = "ima.commands"
GRAPH_GROUP = "ima.graphs"
ROBOT_GROUP = "ima.robots"

_cache: dict[tuple[str, tuple[str, ...]], dict[str, EntryPoint]] = {}
_overrides: dict[str, type[Agent]] = {}  # kind -> class, while :func:`overriding` is open


class KindError(Exception):
    """A kind that names no agent class; the graph loader adds the file and line."""


def group(name: str) -> dict[str, EntryPoint]:
    """Entry points of ``name`` by their names, cached per import path."""
    key = (name, tuple(sys.path))
    if key not in _cache:
        _cache[key] = {ep.name: ep for ep in entry_points(group=name)}
    return _cache[key]


@contextmanager
def overriding(classes: dict[str, type[Agent]]) -> Iterator[None]:
    """While open, :func:`resolve_kind` answers ``classes`` for their kinds (a worker's
    stand-ins, :mod:`ima.stand_in`) without importing anything."""
    _overrides.update(classes)
    try:
        yield
    finally:
        for kind in classes:
            _overrides.pop(kind, None)


def resolve_kind(kind: str) -> type[Agent]:
    """The agent class for ``kind``; raises :class:`KindError` saying what is known."""
    if kind in _overrides:
        return _overrides[kind]
    if ":" in kind:
        module_name, _, attr = kind.partition(":")
        try:
            module = importlib.import_module(module_name)
        except ImportError as exc:
            raise KindError(
                f"cannot import module '{module_name}' for kind '{kind}': {exc}"
            ) from None
        obj: Any = module
        for part in attr.split("."):
            obj = getattr(obj, part, None)
            if obj is None:
                raise KindError(f"module '{module_name}' has no '{attr}'")
    else:
        eps = group(AGENT_GROUP)
        if kind not in eps:
            known = ", ".join(sorted(eps)) or "none installed"
            raise KindError(
                f"unknown agent kind '{kind}' (entry points in '{AGENT_GROUP}': {known}; "
                "or write 'package.module:Class')"
            )
        try:
            obj = eps[kind].load()
        except Exception as exc:
            raise KindError(f"agent kind '{kind}' failed to load: {exc}") from None
    from ima.agent import Agent  # here: listing commands or graphs needs no numpy

    if not (isinstance(obj, type) and issubclass(obj, Agent)):
        raise KindError(f"kind '{kind}' names {obj!r}, which is not an ima.agent.Agent")
    return obj
