"""What a newcomer extends is documented Google-style, checked from the source's syntax tree.

The scope is the public API one builds on: the agent and its port, the test port, the behaviour
registry, and the ``@candidate`` feature decorator with its registry. Every public function,
class and method there has a docstring; one that takes arguments has ``Args:`` naming each, one
that returns a value has ``Returns:``, one that raises has ``Raises:``. A second case shows the
check can fail.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
# file -> the names checked there (None: every public name)
SCOPE: dict[str, set[str] | None] = {
    "ima/agent.py": None,
    "ima/testing.py": None,
    "behaviors/registry.py": None,
    "sequencer/features/candidates.py": {
        "candidate", "family", "lookup", "candidates", "is_candidate", "period_of",
        "is_relative", "Candidate", "Family",
    },
}  # fmt: skip


def _raises(fn: ast.FunctionDef) -> bool:
    """A ``raise`` in the function's own body (not in a function nested in it, not a re-raise)."""
    todo: list[ast.AST] = list(fn.body)
    while todo:
        node = todo.pop()
        if isinstance(node, ast.Raise) and node.exc is not None:
            return True
        if not isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda):
            todo.extend(ast.iter_child_nodes(node))
    return False


def _params(fn: ast.FunctionDef) -> list[str]:
    a = fn.args
    names = [p.arg for p in (*a.posonlyargs, *a.args, *a.kwonlyargs)]
    names += [p.arg for p in (a.vararg, a.kwarg) if p is not None]
    return [n for n in names if n not in ("self", "cls")]


def _returns_value(fn: ast.FunctionDef) -> bool:
    r = fn.returns
    return not (r is None or (isinstance(r, ast.Constant) and r.value is None)) and not (
        isinstance(r, ast.Name) and r.id == "None"
    )


def _section_names(doc: str, section: str) -> set[str]:
    """The names listed under ``section:`` (``name: what``, indented one step)."""
    lines = doc.splitlines()
    out: set[str] = set()
    for i, line in enumerate(lines):
        if line.strip() == f"{section}:":
            indent = len(line) - len(line.lstrip())
            for item in lines[i + 1 :]:
                if item.strip() and len(item) - len(item.lstrip()) <= indent:
                    break
                text = item.strip()
                if ":" in text and len(item) - len(item.lstrip()) == indent + 4:
                    out.add(text.split(":", 1)[0].lstrip("*").split(" ")[0])
    return out


def _check_function(fn: ast.FunctionDef, where: str, is_property: bool) -> list[str]:
    doc = ast.get_docstring(fn)
    if doc is None:
        return [f"{where}: no docstring"]
    faults = []
    params = _params(fn)
    if params and not is_property:
        listed = _section_names(doc, "Args")
        missing = [p for p in params if p not in listed]
        if missing:
            faults.append(f"{where}: Args: does not name {', '.join(missing)}")
    if _returns_value(fn) and not is_property and "Returns:" not in doc and "Yields:" not in doc:
        faults.append(f"{where}: returns a value but has no Returns:")
    if _raises(fn) and "Raises:" not in doc:
        faults.append(f"{where}: raises but has no Raises:")
    return faults


def check_source(source: str, path: str, names: set[str] | None = None) -> list[str]:
    """Every fault of the public API in ``source``, as ``path:line name: what``."""
    tree = ast.parse(source)
    faults: list[str] = []
    for node in tree.body:
        if not isinstance(node, ast.FunctionDef | ast.ClassDef) or node.name.startswith("_"):
            continue
        if names is not None and node.name not in names:
            continue
        where = f"{path}:{node.lineno} {node.name}"
        if isinstance(node, ast.FunctionDef):
            faults += _check_function(node, where, is_property=False)
            continue
        doc = ast.get_docstring(node)
        if doc is None:
            faults.append(f"{where}: no docstring")
        for item in node.body:
            if not isinstance(item, ast.FunctionDef):
                continue
            if item.name == "__init__" and doc is not None:  # Args: in the class's docstring
                missing = [p for p in _params(item) if p not in _section_names(doc, "Args")]
                if missing and ast.get_docstring(item) is None:
                    faults.append(f"{where}: Args: does not name {', '.join(missing)}")
            if item.name.startswith("_"):
                continue
            decorators = {ast.unparse(d) for d in item.decorator_list}
            is_property = bool(decorators & {"property", "functools.cached_property"})
            faults += _check_function(item, f"{path}:{item.lineno} {node.name}.{item.name}",
                                      is_property)  # fmt: skip
    return faults


@pytest.mark.parametrize("path", sorted(SCOPE))
def test_the_public_api_is_documented(path: str) -> None:
    assert check_source((ROOT / path).read_text(), path, SCOPE[path]) == []


def test_the_check_finds_what_is_missing() -> None:
    source = '''
def spin(rate: float, times: int) -> float:
    """Spin.

    Args:
        rate: how fast.
    """
    if rate < 0:
        raise ValueError(rate)
    return rate * times


class Wheel:
    def __init__(self, radius: float) -> None:
        self.radius = radius

    def roll(self, far: float) -> None:
        """Roll ``far``.

        Args:
            far: metres.
        """


def _private(x):
    pass
'''
    faults = check_source(source, "w.py")
    assert faults == [
        "w.py:2 spin: Args: does not name times",
        "w.py:2 spin: returns a value but has no Returns:",
        "w.py:2 spin: raises but has no Raises:",
        "w.py:13 Wheel: no docstring",
    ]
    documented = source.replace("class Wheel:\n", 'class Wheel:\n    """A wheel."""\n')
    assert check_source(documented, "w.py")[-1] == "w.py:13 Wheel: Args: does not name radius"
