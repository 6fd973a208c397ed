"""Behaviours by name, as graphs and FSM files refer to them.

IMA's distinction: a *behavior* has its parameters fixed where it is declared (a turn's rate in
the FSM state, the centring gains in the graph); a *skill* takes them at run time from the
sequencer (follow heading theta, go to a goal). Every entry's step has the same shape,
``step(perception, params, state) -> (command, state)``, with ``state=None`` on the first call.
The names are entry points (group ``ima.behaviors``): the built-in ones in
:mod:`behaviors.builtin`, and any an installed package declares, as agents are plugged in.
"""

from __future__ import annotations

import enum
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any, Literal

from behaviors.command import Command
from behaviors.perception import Perception
from ima.config import KeyPath, Located, dotted, validate
from ima.errors import ImaError
from ima.registry import group

BEHAVIOR_GROUP = "ima.behaviors"

Kind = Literal["behavior", "skill"]


class Builtin(enum.StrEnum):
    """The names of the behaviours that come with the framework (:mod:`behaviors.builtin`), for
    code that acts on one of them by name (a ``stop`` state is timed, not measured; a
    ``move_forward`` is the leg a heading is held on). A plug-in's names are plain strings."""

    MOVE_FORWARD = "move_forward"
    TURN = "turn"
    STOP = "stop"
    FOLLOW_HEADING = "follow_heading"
    POTENTIAL_FIELD = "potential_field"


Step = Callable[[Perception, Any, Any], tuple[Command, Any]]


@dataclass(frozen=True)
class BehaviorSpec:
    """A named behaviour: its step function, its parameter class and its IMA kind.

    A package makes one known to FSM files by an entry point in the ``ima.behaviors`` group,
    named as the spec is, whose object is the spec::

        [project.entry-points."ima.behaviors"]
        creep = "my_package.behaviors:CREEP"

    Args:
        name: the name FSM files give (``behavior: {name: creep}``).
        step: ``step(perception, params, state) -> (command, state)``, ``state`` None at first.
        params: the parameter dataclass; an FSM state's ``params`` are validated against it.
        kind: ``"behavior"`` (parameters fixed where declared) or ``"skill"`` (set at run time).
    """

    name: str
    step: Step
    params: type
    kind: Kind

    def make_params(
        self,
        mapping: Mapping[str, Any] | None = None,
        doc: Located | None = None,
        path: KeyPath = (),
    ) -> Any:
        """This behaviour's parameters from plain values.

        Args:
            mapping: the parameters as read from a file (None: every default).
            doc: the YAML they came from, for errors that name the file and line.
            path: where in ``doc`` they are.

        Returns:
            An instance of :attr:`params`.

        Raises:
            ImaError: for an unknown key or a bad value, located in ``doc`` when given.
        """
        return validate(self.params, mapping, doc, path)


class _Registry(Mapping[str, BehaviorSpec]):
    """The installed behaviours by name; each entry point is loaded when first looked up, so a
    broken plug-in fails only where it is named."""

    def __getitem__(self, name: str) -> BehaviorSpec:
        ep = group(BEHAVIOR_GROUP)[name]
        key = (ep.name, ep.value)
        if key not in _loaded:
            _loaded[key] = _load(ep)
        return _loaded[key]

    def __iter__(self) -> Iterator[str]:
        return iter(group(BEHAVIOR_GROUP))

    def __len__(self) -> int:
        return len(group(BEHAVIOR_GROUP))


_loaded: dict[tuple[str, str], BehaviorSpec] = {}

BEHAVIORS: Mapping[str, BehaviorSpec] = _Registry()
"""Every installed behaviour by name (entry-point group ``ima.behaviors``)."""


def _load(ep: Any) -> BehaviorSpec:
    where = f"entry point '{ep.name} = {ep.value}' in '{BEHAVIOR_GROUP}'"
    try:
        spec = ep.load()
    except Exception as exc:
        raise ImaError(
            f"behaviour '{ep.name}' failed to load: {exc}",
            hint=f"fix or uninstall the package that declares the {where}",
        ) from None
    if not isinstance(spec, BehaviorSpec):
        raise ImaError(
            f"{where} names {spec!r}, not a behaviors.registry.BehaviorSpec",
            hint="point the entry point at a BehaviorSpec(name, step, params, kind)",
        )
    if spec.name != ep.name:
        raise ImaError(
            f"{where} loads the behaviour '{spec.name}'",
            hint="name the entry point as its BehaviorSpec is named",
        )
    return spec


def get_behavior(name: str, doc: Located | None = None, path: KeyPath = ()) -> BehaviorSpec:
    """The installed behaviour called ``name``.

    Args:
        name: a behaviour's name, as an FSM file gives it.
        doc: the YAML file the name came from, if any.
        path: where in ``doc`` the name is.

    Returns:
        The behaviour's spec.

    Raises:
        ImaError: for an unknown name, listing the known ones (located at ``path`` of ``doc``
            when the name came from a file), or for a plug-in that fails to load.
    """
    try:
        return BEHAVIORS[name]
    except (KeyError, TypeError):
        what = f"unknown behaviour {name!r}"
        hint = f"known behaviours: {', '.join(sorted(BEHAVIORS))}"
        if doc is not None:
            raise doc.error(what, path, hint=hint) from None
        raise ImaError(what, key=dotted(path), hint=hint) from None
