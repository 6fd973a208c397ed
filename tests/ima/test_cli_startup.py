"""``ima --help`` lists every command without importing one, and says of each what its own
parser says; a command named on the line is the only one imported."""

from __future__ import annotations

import argparse
import ast
import subprocess
import sys

from ima.cli import build_parser, summary
from ima.registry import COMMAND_GROUP, group


def _helps(parser: argparse.ArgumentParser) -> dict[str, str]:
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return {c.dest: str(c.help) for c in sub._choices_actions}


def test_the_listing_says_what_each_command_says_of_itself():
    listed = _helps(build_parser(["--help"]))
    for name, ep in group(COMMAND_GROUP).items():
        loaded = argparse.ArgumentParser()
        ep.load()(loaded.add_subparsers())
        assert listed[name] == _helps(loaded)[name] == summary(ep), name


def test_help_imports_no_command_and_a_command_only_itself():
    code = (
        "import sys; from ima.cli import build_parser; build_parser(sys.argv[1:]);"
        "print(sorted(m for m in sys.modules if m.startswith('commands.')), 'numpy' in sys.modules)"
    )
    run = lambda *argv: subprocess.run(  # noqa: E731
        [sys.executable, "-c", code, *argv], capture_output=True, text=True, check=True
    ).stdout.strip()
    modules = {ep.value.partition(":")[0] for ep in group(COMMAND_GROUP).values()}
    listed, numpy = run("--help").rsplit(" ", 1)
    assert (
        not modules & set(ast.literal_eval(listed)) and numpy == "False"
    )  # a listing: nothing heavy
    learn = run("learn")
    assert "'commands.learn'" in learn and "commands.teach" not in learn
