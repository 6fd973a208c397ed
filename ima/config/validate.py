"""Typed values from plain data, checked once by pydantic, with errors that say where.

Every file the project reads (a graph, a world, a robot description, an FSM file) and every
agent's or behaviour's parameters are declared as dataclasses whose field types carry their
ranges (:mod:`ima.config.types`). :func:`validate` turns the plain values a YAML file gave into
such a dataclass with pydantic, in its strict JSON mode: numbers stay numbers (``"3"`` is not a
rate, ``1`` is not ``true``), ints widen to floats, lists become tuples, strings become paths,
NaN and infinities are refused, unknown keys are refused. A failure is reported as one
:class:`~ima.errors.ImaError` naming the file, the line and the dotted key of the bad value.

Checks that span several fields live in the dataclass's ``__post_init__`` and raise
:class:`ParamError` naming the key they are about.
"""

from __future__ import annotations

import dataclasses
import json
import types
import typing
from functools import cache
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import pydantic
from pydantic import ConfigDict, TypeAdapter

from ima.config.yaml import KeyPath, Located, dotted
from ima.errors import ImaError

T = TypeVar("T")
CONFIG = ConfigDict(extra="forbid", allow_inf_nan=False, strict=True)


class ParamError(ImaError, ValueError):
    """A value that breaks a rule spanning several fields; ``key`` is the one to fix.

    Raised from a dataclass's ``__post_init__``: while validating, pydantic reports it at the
    key it names; built directly in code, it is an ordinary user-facing error."""

    def __init__(self, what: str, key: str) -> None:
        ImaError.__init__(self, what, key=key)


@cache
def _adapter(cls: Any) -> TypeAdapter[Any]:
    plain = isinstance(cls, type) and dataclasses.is_dataclass(cls)
    if plain and "__pydantic_config__" not in vars(cls):
        cls.__pydantic_config__ = CONFIG  # the project's rules for a plain dataclass
    return TypeAdapter(cls)


def validate(
    cls: type[T],
    value: Any,
    doc: Located | None = None,
    path: KeyPath = (),
    *,
    file: str | Path | None = None,
) -> T:
    """``value`` (plain data: mappings, lists, numbers, strings) as an instance of ``cls``.

    ``doc`` is the YAML document the value came from and ``path`` where in it, so an error
    names its line; without a document, ``file`` (if any) is named."""
    if value is None:
        value = {}
    try:
        text = json.dumps(value, allow_nan=True, default=_plain)
    except (TypeError, ValueError) as exc:
        raise _error(doc, path, file, f"cannot read the value: {exc}") from None
    try:
        return typing.cast(T, _adapter(typing.cast(Any, cls)).validate_json(text, strict=True))
    except pydantic.ValidationError as exc:
        where, what = _describe(exc, cls, value)
        raise _error(doc, (*path, *where), file, what) from None
    except ImaError as exc:  # a check that reads another file (a robot by name): place it here
        if exc.file is not None:
            raise
        where = (exc.key,) if exc.key else ()
        err = _error(doc, (*path, *where), file, exc.what)
        raise ImaError(err.what, file=err.file, line=err.line, key=err.key, hint=exc.hint) from None


def to_plain(obj: Any) -> dict[str, Any]:
    """The JSON-able values of a validated dataclass, which :func:`validate` reads back."""
    out = _adapter(typing.cast(Any, type(obj))).dump_python(obj, mode="json")
    return typing.cast(dict[str, Any], out)


def fields_of(cls: type) -> dict[str, Any]:
    """Field name -> resolved type of a dataclass."""
    hints = typing.get_type_hints(cls, include_extras=True)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls)}


def _plain(v: Any) -> Any:
    if isinstance(v, Path):
        return str(v)
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    if dataclasses.is_dataclass(v) and not isinstance(v, type):
        return to_plain(v)
    raise TypeError(f"{type(v).__name__} is not plain data")


def _error(doc: Located | None, path: KeyPath, file: str | Path | None, what: str) -> ImaError:
    if doc is not None:
        return doc.error(what, path)
    return ImaError(what, file=file, key=dotted(path))


_PREFER = {
    "unexpected_keyword_argument": 2,
    "extra_forbidden": 2,
    "union_tag_invalid": 0,
    "model_type": 0,
    "dataclass_type": 0,
}


def _describe(exc: pydantic.ValidationError, cls: Any, value: Any) -> tuple[KeyPath, str]:
    """The most specific of pydantic's errors, as (key path into ``value``, what is wrong)."""
    best: tuple[int, KeyPath, Any] | None = None
    for err in exc.errors():
        path = _resolve(value, err["loc"])
        # deeper is more specific; at one depth a typo'd key explains the missing one
        rank = 3 * len(path) + _PREFER.get(err["type"], 1)
        if best is None or rank > best[0]:
            best = (rank, path, err)
    assert best is not None
    _, path, err = best
    kind = err["type"]
    ctx = err.get("ctx") or {}
    if kind == "value_error" and isinstance(ctx.get("error"), ParamError):
        inner = ctx["error"]
        return (*path, *_split(inner.key)), inner.what
    if kind in ("unexpected_keyword_argument", "extra_forbidden"):
        known = ", ".join(sorted(_known_keys(cls, path[:-1]))) or "none"
        return path, f"unknown key '{path[-1]}' (known here: {known})"
    if kind in ("missing", "missing_argument", "missing_keyword_only_argument"):
        return path, f"missing required key '{err['loc'][-1]}'"
    got = err.get("input")
    msg = str(err["msg"])
    msg = msg.removeprefix("Value error, ")
    if msg.startswith("Input should be "):
        msg = "must be " + msg.removeprefix("Input should be ")
    if kind == "value_error":
        return path, msg
    if kind == "too_short":
        n = ctx.get("min_length", 1)
        return path, "must not be empty" if n == 1 else f"needs at least {n} items"
    return path, f"{msg}, got {_show(got)}"


def _show(v: Any) -> str:
    text = repr(v)
    return text if len(text) <= 60 else text[:57] + "..."


def _resolve(value: Any, loc: tuple[Any, ...]) -> KeyPath:
    """The parts of pydantic's ``loc`` that index into ``value`` (union tags dropped)."""
    out: list[str | int] = []
    node = value
    for part in loc:
        if (isinstance(node, dict) and part in node) or (
            isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node)
        ):
            out.append(part)
            node = node[part]
        elif isinstance(node, dict) and isinstance(part, str) and not _is_tag(part):
            out.append(part)  # a key that is not there (missing, or unknown deeper down)
            node = None
    return tuple(out)


def _is_tag(part: str) -> bool:
    return any(c in part for c in "[],") or part[:1].isupper() or part in (
        "str", "int", "float", "bool", "list", "dict", "tuple", "function-after",
    )  # fmt: skip


def _split(key: str) -> KeyPath:
    parts: list[str | int] = []
    for piece in key.replace("]", "").split("."):
        name, *indices = piece.split("[")
        if name:
            parts.append(name)
        parts += [int(i) for i in indices]
    return tuple(parts)


def _known_keys(cls: Any, path: KeyPath) -> list[str]:
    """The field names of the dataclass found at ``path`` inside ``cls``, if there is one."""
    tp: Any = cls
    for part in path:
        tp = _strip(tp)
        if isinstance(tp, type) and dataclasses.is_dataclass(tp) and isinstance(part, str):
            tp = fields_of(tp).get(part)
        elif typing.get_origin(tp) in (dict, list, tuple):
            args = typing.get_args(tp)
            tp = args[-1] if args else None
        else:
            return []
    tp = _strip(tp)
    if dataclasses.is_dataclass(tp):
        return [f.name for f in dataclasses.fields(tp)]
    return []


def _strip(tp: Any) -> Any:
    """``Annotated[X, ...]`` -> X; ``X | None`` (or a union with one dataclass) -> X."""
    while typing.get_origin(tp) is typing.Annotated:
        tp = typing.get_args(tp)[0]
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        members = [a for a in typing.get_args(tp) if a is not type(None)]
        classes = [m for m in members if dataclasses.is_dataclass(_strip(m))]
        if len(classes) == 1:
            return _strip(classes[0])
        if len(members) == 1:
            return _strip(members[0])
    return tp
