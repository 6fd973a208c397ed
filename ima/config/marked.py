"""Safe YAML that remembers lines, and typed reads that say where a value went wrong.

Every mapping and sequence is built with the line of each entry, so a reader can report
``file:line, key 'routes.route1.waypoints[2]'`` for any bad value. Only plain YAML is read
(a :class:`yaml.SafeLoader`); nothing in a file is executed.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from ima.errors import ImaError


class MarkedDict(dict):
    line: int = 0
    lines: dict[Any, int]


class MarkedList(list):
    line: int = 0
    lines: list[int]


class _Loader(yaml.SafeLoader):
    pass


def _construct_mapping(loader: _Loader, node: yaml.MappingNode) -> MarkedDict:
    loader.flatten_mapping(node)
    out = MarkedDict()
    out.line = node.start_mark.line + 1
    out.lines = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        if key in out:
            raise ImaError(
                f"duplicate key '{key}'", line=key_node.start_mark.line + 1, key=str(key)
            )
        out[key] = loader.construct_object(value_node, deep=True)
        out.lines[key] = key_node.start_mark.line + 1
    return out


def _construct_sequence(loader: _Loader, node: yaml.SequenceNode) -> MarkedList:
    out = MarkedList(loader.construct_object(child, deep=True) for child in node.value)
    out.line = node.start_mark.line + 1
    out.lines = [child.start_mark.line + 1 for child in node.value]
    return out


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)
_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_SEQUENCE_TAG, _construct_sequence)


class Reader:
    """Typed access to one file's values; every failure names file, line and dotted key."""

    def __init__(self, file: Path) -> None:
        self.file = file

    def fail(self, what: str, line: int | None, key: str, hint: str | None = None) -> ImaError:
        return ImaError(what, file=self.file, line=line, key=key, hint=hint)

    def mapping(self, value: Any, key: str, line: int | None, allowed: set[str]) -> MarkedDict:
        if not isinstance(value, MarkedDict):
            raise self.fail(f"expected a mapping, got {type(value).__name__}", line, key)
        for k in value:
            if k not in allowed:
                raise self.fail(
                    f"unknown key '{k}'",
                    value.lines[k],
                    f"{key}.{k}" if key else str(k),
                    hint=f"known keys here: {', '.join(sorted(allowed))}",
                )
        return value

    def items(self, value: Any, key: str, line: int | None) -> list[tuple[Any, int, str]]:
        """Entries of a sequence as (value, line, key[i])."""
        if value is None:
            return []
        if not isinstance(value, MarkedList):
            raise self.fail(f"expected a list, got {type(value).__name__}", line, key)
        return [
            (v, ln, f"{key}[{i}]") for i, (v, ln) in enumerate(zip(value, value.lines, strict=True))
        ]

    def number(
        self,
        d: MarkedDict,
        name: str,
        key: str,
        default: float | None = None,
        lo: float | None = None,
        hi: float | None = None,
    ) -> float:
        if name not in d:
            if default is None:
                raise self.fail(f"missing '{name}'", d.line, f"{key}.{name}")
            return default
        return self.as_number(d[name], d.lines[name], f"{key}.{name}", lo, hi)

    def as_number(
        self,
        value: Any,
        line: int | None,
        key: str,
        lo: float | None = None,
        hi: float | None = None,
    ) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(f"'{value}' is not a number", line, key)
        x = float(value)
        if not math.isfinite(x) or (lo is not None and x < lo) or (hi is not None and x > hi):
            raise self.fail(f"{value} is out of range [{lo}, {hi}]", line, key)
        return x

    def vector(self, value: Any, line: int | None, key: str, n: int) -> list[float]:
        if not isinstance(value, MarkedList) or len(value) != n:
            raise self.fail(f"expected a list of {n} numbers, got {value!r}", line, key)
        return [
            self.as_number(v, ln, f"{key}[{i}]")
            for i, (v, ln) in enumerate(zip(value, value.lines, strict=False))
        ]

    def points(
        self,
        value: Any,
        line: int | None,
        key: str,
        min_len: int = 2,
        places: dict[str, tuple[float, float]] | None = None,
    ) -> np.ndarray:
        pts = []
        for v, ln, k in self.items(value, key, line):
            if isinstance(v, str) and places is not None:
                if v not in places:
                    raise self.fail(
                        f"unknown place '{v}'", ln, k, hint=f"known places: {', '.join(places)}"
                    )
                pts.append(places[v])
            else:
                pts.append(self.vector(v, ln, k, 2))
        if len(pts) < min_len:
            raise self.fail(f"needs at least {min_len} points, has {len(pts)}", line, key)
        return np.array(pts, dtype=float)

    def colour(
        self, d: MarkedDict, name: str, key: str, default: tuple[int, int, int]
    ) -> tuple[int, int, int]:
        if name not in d:
            return default
        rgb = self.vector(d[name], d.lines[name], f"{key}.{name}", 3)
        if any(c < 0 or c > 255 for c in rgb):
            raise self.fail("colour components must be in 0..255", d.lines[name], f"{key}.{name}")
        return (int(rgb[0]), int(rgb[1]), int(rgb[2]))

    def text(self, d: MarkedDict, name: str, key: str, default: str | None = None) -> str:
        if name not in d:
            if default is None:
                raise self.fail(f"missing '{name}'", d.line, f"{key}.{name}")
            return default
        if not isinstance(d[name], str):
            raise self.fail(f"expected text, got {d[name]!r}", d.lines[name], f"{key}.{name}")
        return d[name]

    def flag(self, d: MarkedDict, name: str, key: str, default: bool) -> bool:
        if name not in d:
            return default
        if not isinstance(d[name], bool):
            raise self.fail(
                f"expected true or false, got {d[name]!r}", d.lines[name], f"{key}.{name}"
            )
        return d[name]


def load_marked(text: str, file: Path) -> Any:
    """Parse ``text``; YAML errors become :class:`ImaError` with the file and line."""
    try:
        return yaml.load(text, Loader=_Loader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        raise ImaError(
            f"not valid YAML: {exc.problem}", file=file, line=mark.line + 1 if mark else None
        ) from None
    except ImaError as exc:
        raise ImaError(exc.what, file=file, line=exc.line, key=exc.key) from None
