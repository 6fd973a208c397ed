"""The docs say what is true: every YAML block in README.md and docs/*.md is loaded by the loader
of what it is (graph, robot description, world, FSM; plain YAML otherwise), and every ``ima``
command in their shell blocks is parsed by the CLI's own argparse (nothing is run).

Other commands are checked as far as they can be without running them: a ``python`` script
exists, ``pip install`` names an extra of this project that exists.
"""

from __future__ import annotations

import re
import shlex
import tomllib
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml

from commands.go import NETWORKS_DIR
from ima.cli import build_parser
from ima.graph import load_graph
from ima.robot import load_robot
from sequencer.fsm.spec import read_fsm
from sequencer.network.network_file import read_network
from sims.world_file import load_world

ROOT = Path(__file__).resolve().parents[2]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^([ \t]*)```(\w*)[^\n]*\n(.*?)^\1```", re.M | re.S)
SHELL = {"bash", "sh", "console", "shell", ""}
# programs the docs name that are not this project's: checked to be named, never run
OTHERS = {"ros2", "zenoh-bridge-ros2dds", "ruff", "lint-imports", "mypy", "dask", "scp", "."}


@dataclass(frozen=True)
class Block:
    file: Path
    line: int
    lang: str
    text: str

    def __str__(self) -> str:
        return f"{self.file.relative_to(ROOT)}:{self.line}"


def blocks() -> list[Block]:
    out = []
    for path in DOCS:
        text = path.read_text()
        for m in FENCE.finditer(text):
            indent, lang, body = m.groups()
            body = "\n".join(line[len(indent) :] for line in body.splitlines())
            out.append(Block(path, text[: m.start()].count("\n") + 1, lang, body))
    return out


YAML = [b for b in blocks() if b.lang == "yaml"]
COMMANDS = [
    (b, n, line)
    for b in blocks()
    if b.lang in SHELL
    for n, line in enumerate(b.text.splitlines())
    if line.strip() and not line.lstrip().startswith("#")
]


def kind_of(doc: object) -> str:
    if not isinstance(doc, dict):
        return "plain"
    if "ima_fsm" in doc:
        return "fsm"
    if "ima_network" in doc:
        return "network"
    if "agents" in doc:
        return "graph"
    if "base" in doc and "sensors" in doc:
        return "robot"
    if "walls" in doc:
        return "world"
    return "plain"


@pytest.mark.parametrize("block", YAML, ids=str)
def test_every_yaml_block_is_accepted_by_its_loader(block: Block, tmp_path: Path) -> None:
    doc = yaml.safe_load(block.text)
    path = tmp_path / "doc.yaml"
    path.write_text(block.text)
    loaders = {"graph": load_graph, "robot": load_robot, "world": load_world, "fsm": read_fsm}
    kind = kind_of(doc)
    if kind == "network":  # its models: the built-in office's, where the block's paths say
        for i, route in enumerate(doc["routes"]):
            built_in = sorted((NETWORKS_DIR / "office" / "careful").iterdir())[i]
            (tmp_path / route["model"]).parent.mkdir(parents=True, exist_ok=True)
            (tmp_path / route["model"]).symlink_to(built_in)
        read_network(path)
    elif kind in loaders:
        loaders[kind](path)  # raises an ImaError naming what is wrong
    else:
        assert doc is not None, f"{block}: an empty YAML block"


def test_the_docs_hold_a_graph_and_a_robot() -> None:
    kinds = [kind_of(yaml.safe_load(b.text)) for b in YAML]
    assert kinds.count("graph") >= 2 and "robot" in kinds


def words(line: str) -> list[list[str]]:
    """The commands of one shell line: comments dropped, split at ``&&`` and ``;``, optional
    ``[...]`` parts kept (their brackets dropped)."""
    tokens = shlex.split(line.replace("[", " ").replace("]", " "), comments=True)
    out: list[list[str]] = [[]]
    for t in tokens:
        if t in ("&&", ";", "||"):
            out.append([])
        else:
            out[-1].append(t)
    return [c for c in out if c]


def check_command(argv: list[str]) -> str | None:
    """None when ``argv`` is as the docs' reader may type it; else what is wrong."""
    prog, args = argv[0], argv[1:]
    if prog == "ima":
        try:
            build_parser(args).parse_args(args)
        except SystemExit as exc:
            return f"the CLI refuses it (exit {exc.code})"
        return None
    if prog in ("python", "python3"):
        if args[:1] == ["-m"]:
            return None if args[1] in ("pytest", "venv", "pip") else f"module {args[1]}?"
        return None if (ROOT / args[0]).exists() else f"no script {args[0]}"
    if prog == "pip":
        extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"][
            "optional-dependencies"
        ]
        for arg in args[1:]:
            m = re.fullmatch(r"(?:ima-scooter|\.|-e)?\[([\w,]+)\]", arg.strip('"').lstrip("-e"))
            if m is not None:
                unknown = set(m.group(1).split(",")) - set(extras)
                if unknown:
                    return f"no extra {', '.join(sorted(unknown))}"
        return None
    return None if prog in OTHERS else f"unknown program {prog}"


@pytest.mark.parametrize(("block", "n", "line"), COMMANDS, ids=[f"{b}+{n}" for b, n, _ in COMMANDS])
def test_every_command_in_the_docs_parses(
    block: Block, n: int, line: str, capsys: pytest.CaptureFixture[str]
) -> None:
    for argv in words(line):
        fault = check_command(argv)
        assert fault is None, f"{block}+{n}: {shlex.join(argv)}: {fault}\n{capsys.readouterr().err}"


def test_the_command_check_can_fail(capsys: pytest.CaptureFixture[str]) -> None:
    assert check_command(["ima", "launch", "g.yaml", "--robot", "scooter"]) is not None
    assert check_command(["ima", "teach", "--trials", "five"]) is not None
    assert check_command(["pip", "install", "ima-scooter[browser]"]) == "no extra browser"
    assert check_command(["python", "benchmarks/none.py"]) == "no script benchmarks/none.py"
    assert check_command(["ima", "learn", "data/x", "--out", "models/x"]) is None
