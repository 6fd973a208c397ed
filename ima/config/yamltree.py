"""YAML read safely, with the line of every key, and duplicate keys refused.

PyYAML's loaders keep the last of two equal mapping keys without a word, which would silently
drop one of two agents with the same name. Composing the node tree first keeps the marks, so
later validation can say on which line a bad value sits.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from ima.errors import ImaError

KeyPath = tuple[str | int, ...]
_PLAIN_TAGS = {"tag:yaml.org,2002:map", "tag:yaml.org,2002:seq", "tag:yaml.org,2002:omap"}


class Located:
    """Values read from YAML plus ``path -> line`` for every key and item."""

    def __init__(self, value: Any, lines: dict[KeyPath, int], file: str | None) -> None:
        self.value = value
        self.lines = lines
        self.file = file

    def line(self, path: KeyPath) -> int | None:
        """The line of ``path``, or of its nearest ancestor that has one."""
        while path:
            if path in self.lines:
                return self.lines[path]
            path = path[:-1]
        return self.lines.get((), None)


def read_yaml(text: str, file: str | Path | None = None) -> Located:
    """Parse ``text`` with the safe loader; errors name the file and line."""
    name = str(file) if file is not None else None
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        raise ImaError(f"malformed YAML: {exc.problem or exc}", file=name, line=line) from None
    except yaml.YAMLError as exc:
        raise ImaError(f"malformed YAML: {exc}", file=name) from None
    lines: dict[KeyPath, int] = {}
    if node is None:
        return Located(None, lines, name)
    lines[()] = node.start_mark.line + 1
    constructor = yaml.SafeLoader("")
    value = _convert(node, (), lines, constructor, name)
    return Located(value, lines, name)


def _convert(
    node: yaml.Node,
    path: KeyPath,
    lines: dict[KeyPath, int],
    ctor: yaml.SafeLoader,
    file: str | None,
) -> Any:
    if isinstance(node, yaml.MappingNode | yaml.SequenceNode) and node.tag not in _PLAIN_TAGS:
        raise ImaError(
            f"YAML tag '{node.tag}' is not allowed",
            file=file,
            line=node.start_mark.line + 1,
            hint="graph files are data: plain mappings, lists and values",
        )
    if isinstance(node, yaml.MappingNode):
        out: dict[Any, Any] = {}
        for key_node, value_node in node.value:
            key = _scalar(key_node, ctor, file)
            where = key_node.start_mark.line + 1
            if key in out:
                first = lines.get((*path, key))
                raise ImaError(
                    f"duplicate key '{key}' (first on line {first})",
                    file=file,
                    line=where,
                    key=".".join(str(p) for p in (*path, key)),
                    hint="each name may appear once in a mapping",
                )
            lines[(*path, key)] = where
            out[key] = _convert(value_node, (*path, key), lines, ctor, file)
        return out
    if isinstance(node, yaml.SequenceNode):
        items = []
        for i, item in enumerate(node.value):
            lines[(*path, i)] = item.start_mark.line + 1
            items.append(_convert(item, (*path, i), lines, ctor, file))
        return items
    return _scalar(node, ctor, file)


def _scalar(node: yaml.Node, ctor: yaml.SafeLoader, file: str | None) -> Any:
    if not isinstance(node, yaml.ScalarNode):
        raise ImaError(
            "a mapping key must be a plain value", file=file, line=node.start_mark.line + 1
        )
    try:
        return ctor.construct_object(node, deep=True)
    except yaml.YAMLError as exc:
        raise ImaError(f"bad value: {exc}", file=file, line=node.start_mark.line + 1) from None
