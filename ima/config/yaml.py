"""The one YAML reader of the project: safe, bounded, and with the line of every key.

Graphs, worlds, robot descriptions and FSM files are all written by people and read before a
robot moves, so a mistake must be reported where it was written and a hostile file must not
hang or exhaust the machine:

* only plain data is read (mappings, lists, scalars; no tags that build objects); YAML's
  timestamps stay strings, so a date is never silently a ``datetime``;
* a duplicate key is an error (PyYAML would keep the last one without a word);
* the file's size and the number of values it expands to are bounded, so an alias bomb
  (``a: &a [*b, *b, ...]``) or a recursive alias is refused instead of eating memory;
* non-UTF-8 or binary input is refused with what it is.

Composing the node tree first keeps the marks, so later validation can name the line of any
value by its key path (:class:`Located`).
"""

from __future__ import annotations

import re
import stat
from pathlib import Path
from typing import Any

import yaml

from ima.errors import ImaError

KeyPath = tuple[str | int, ...]
MAX_BYTES = 1024 * 1024  # a graph, world or FSM file is kilobytes; recordings are not YAML
MAX_VALUES = 200_000  # values after alias expansion: a 50 MB bomb stops here at once
_MERGE = "tag:yaml.org,2002:merge"
_PLAIN_TAGS = {
    "tag:yaml.org,2002:map",
    "tag:yaml.org,2002:seq",
    "tag:yaml.org,2002:str",
    "tag:yaml.org,2002:int",
    "tag:yaml.org,2002:float",
    "tag:yaml.org,2002:bool",
    "tag:yaml.org,2002:null",
    "tag:yaml.org,2002:merge",
}


_Base = getattr(yaml, "CSafeLoader", yaml.SafeLoader)  # libyaml's parser is 3x faster


class _Loader(_Base):  # type: ignore[valid-type, misc]
    """The safe loader without the implicit timestamp type."""


_Loader.yaml_implicit_resolvers = {
    first: [(tag, rx) for tag, rx in resolvers if tag != "tag:yaml.org,2002:timestamp"]
    for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
}


class Located:
    """Values read from YAML plus ``key path -> line`` for every key and item."""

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
        return self.lines.get(())

    def error(self, what: str, path: KeyPath, hint: str | None = None) -> ImaError:
        """An error located at ``path``: this file, the path's line and its dotted key."""
        return ImaError(what, file=self.file, line=self.line(path), key=dotted(path), hint=hint)

    def at(self, path: KeyPath) -> Located:
        """The part of the document under ``path``, keeping its lines (paths made relative)."""
        value: Any = self.value
        for p in path:
            value = value[p]
        n = len(path)
        lines = {k[n:]: v for k, v in self.lines.items() if k[:n] == path}
        return _Sub(value, lines, self.file, path)


class _Sub(Located):
    """A part of a document: its errors still name the whole document's keys."""

    def __init__(
        self, value: Any, lines: dict[KeyPath, int], file: str | None, prefix: KeyPath
    ) -> None:
        super().__init__(value, lines, file)
        self.prefix = prefix

    def error(self, what: str, path: KeyPath, hint: str | None = None) -> ImaError:
        line = self.line(path)
        return ImaError(
            what, file=self.file, line=line, key=dotted((*self.prefix, *path)), hint=hint
        )


def dotted(path: KeyPath) -> str | None:
    """``("agents", "drive", "layers", 0)`` as ``agents.drive.layers[0]``."""
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out or None


def read_text(path: str | Path, what: str = "file", max_bytes: int = MAX_BYTES) -> str:
    """A text file's contents, refused with a clear error when it is not a regular file (a
    device such as ``/dev/zero`` never ends, a named pipe blocks), too big, binary or not UTF-8
    (type and size are checked before anything is read, and no more than the limit is read)."""
    path = Path(path)
    try:
        st = path.stat()
        if not stat.S_ISREG(st.st_mode):
            kind = "a directory" if stat.S_ISDIR(st.st_mode) else "not a regular file"
            raise ImaError(
                f"{what} is {kind} (a device, a pipe or a socket is never read)",
                file=path,
                hint="give the path of a file",
            )
        size = st.st_size
        if size > max_bytes:
            raise ImaError(
                f"{what} is {size / 1e6:.1f} MB, more than the {max_bytes / 1e6:.0f} MB a "
                f"{what} may have",
                file=path,
                hint="is this the right file?",
            )
        with path.open("rb") as f:
            raw = f.read(max_bytes + 1)
        if len(raw) > max_bytes:  # it grew since the stat
            raise ImaError(f"{what} is more than {max_bytes / 1e6:.0f} MB", file=path)
    except OSError as exc:
        raise ImaError(f"cannot read {what}: {exc.strerror}", file=path) from None
    return decode_text(raw, path, what)


def decode_text(raw: bytes, file: str | Path | None, what: str = "file") -> str:
    if b"\x00" in raw[:65536]:
        raise ImaError(f"{what} is binary, not YAML text", file=file, hint="give a .yaml file")
    try:
        return raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise ImaError(
            f"{what} is not UTF-8 text (byte {exc.start})", file=file, line=line
        ) from None


_LINE = re.compile(r"line (\d+)")
MAX_DEPTH = 64  # levels of nesting a data file may have


def read_yaml(
    source: str | Path,
    file: str | Path | None = None,
    *,
    what: str = "file",
    max_bytes: int = MAX_BYTES,
    max_values: int = MAX_VALUES,
) -> Located:
    """Parse YAML from a path (``Path``) or from text (``str``); every error names the file
    and line."""
    if isinstance(source, Path):
        file = source
        text = read_text(source, what, max_bytes)
    else:
        text = source
        if len(text) > max_bytes:
            raise ImaError(f"{what} is longer than {max_bytes} characters", file=file)
    name = str(file) if file is not None else None
    try:
        node = yaml.compose(text, Loader=_Loader)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        raise ImaError(f"malformed YAML: {exc.problem or exc}", file=name, line=line) from None
    except yaml.YAMLError as exc:
        match = _LINE.search(str(exc))
        line = int(match.group(1)) if match else None
        raise ImaError(f"malformed YAML: {exc}", file=name, line=line) from None
    lines: dict[KeyPath, int] = {}
    if node is None:
        return Located(None, lines, name)
    lines[()] = node.start_mark.line + 1
    reader = _Reader(name, max_values)
    value = reader.convert(node, (), lines)
    return Located(value, lines, name)


class _Reader:
    """Turns a node tree into plain values, counting every value it makes."""

    def __init__(self, file: str | None, budget: int) -> None:
        self.file = file
        self.budget = budget
        self.made = 0
        self.open: set[int] = set()  # nodes being converted: an alias back to one is a loop
        self.ctor = _Loader("")

    def fail(self, what: str, node: yaml.Node, hint: str | None = None) -> ImaError:
        return ImaError(what, file=self.file, line=node.start_mark.line + 1, hint=hint)

    def convert(self, node: yaml.Node, path: KeyPath, lines: dict[KeyPath, int]) -> Any:
        self.made += 1
        if self.made > self.budget:
            raise self.fail(
                f"the document expands to more than {self.budget} values",
                node,
                hint="an alias repeated many times? write the values out",
            )
        if node.tag not in _PLAIN_TAGS:
            raise self.fail(
                f"YAML tag '{node.tag}' is not allowed",
                node,
                hint="these files are data: plain mappings, lists and values",
            )
        if isinstance(node, yaml.ScalarNode):
            return self.scalar(node)
        if len(path) > MAX_DEPTH:
            raise self.fail(
                f"the document nests deeper than {MAX_DEPTH} levels",
                node,
                hint="these files are a few levels deep: a mapping of lists of mappings",
            )
        if id(node) in self.open:
            raise self.fail("an alias refers to a value that contains it", node)
        self.open.add(id(node))
        try:
            if isinstance(node, yaml.MappingNode):
                return self.mapping(node, path, lines)
            items = []
            for i, item in enumerate(node.value):
                lines[(*path, i)] = item.start_mark.line + 1
                items.append(self.convert(item, (*path, i), lines))
            return items
        finally:
            self.open.discard(id(node))

    def mapping(
        self, node: yaml.MappingNode, path: KeyPath, lines: dict[KeyPath, int]
    ) -> dict[Any, Any]:
        out: dict[Any, Any] = {}
        merged: list[tuple[yaml.Node, yaml.Node]] = []
        for key_node, value_node in node.value:
            if key_node.tag == _MERGE:
                merged += self.merge_sources(value_node)
                continue
            if not isinstance(key_node, yaml.ScalarNode):
                raise self.fail("a mapping key must be a plain value", key_node)
            key = self.scalar(key_node)
            where = key_node.start_mark.line + 1
            if key in out:
                raise ImaError(
                    f"duplicate key '{key}' (first on line {lines[(*path, key)]})",
                    file=self.file,
                    line=where,
                    key=dotted((*path, key)),
                    hint="each name may appear once in a mapping",
                )
            lines[(*path, key)] = where
            out[key] = self.convert(value_node, (*path, key), lines)
        for key_node, value_node in merged:  # merged-in keys: the mapping's own ones win
            key = self.scalar(key_node)
            if key not in out:
                lines[(*path, key)] = key_node.start_mark.line + 1
                out[key] = self.convert(value_node, (*path, key), lines)
        return out

    def merge_sources(self, node: yaml.Node) -> list[tuple[yaml.Node, yaml.Node]]:
        sources = node.value if isinstance(node, yaml.SequenceNode) else [node]
        pairs: list[tuple[yaml.Node, yaml.Node]] = []
        for src in sources:
            if not isinstance(src, yaml.MappingNode):
                raise self.fail("a merge key ('<<') takes a mapping or a list of them", node)
            self.made += len(src.value)
            if self.made > self.budget:
                raise self.fail(f"the document expands to more than {self.budget} values", node)
            pairs += src.value
        return pairs

    def scalar(self, node: yaml.Node) -> Any:
        try:
            return self.ctor.construct_object(node, deep=True)
        except yaml.YAMLError as exc:
            raise self.fail(f"bad value: {exc}", node) from None
