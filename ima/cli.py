"""The ``ima`` command: ``launch`` and ``keys`` here, every other subcommand from entry-point group
``ima.commands`` (a ``register(subparsers)`` function that adds a parser and sets ``func``).

Only the entry point named on the command line is imported, so ``ima launch`` does not pay for
the others; ``ima --help`` imports none: it reads each command's one-line help from its source.
A user's mistake (:class:`ImaError`) prints one line and exits 2; Ctrl-C exits 130.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from importlib.metadata import EntryPoint
from pathlib import Path
from typing import Any

from ima.errors import ImaError


def _parse_set(items: Sequence[str]) -> dict[str, dict[str, Any]]:
    import yaml

    out: dict[str, dict[str, Any]] = {}
    for item in items:
        key, eq, raw = item.partition("=")
        agent, dot, param = key.partition(".")
        if not eq or not dot or not agent or not param:
            raise ImaError(f"--set expects agent.param=value, got '{item}'", key="--set")
        try:
            value = yaml.safe_load(raw) if raw else ""
        except yaml.YAMLError:
            value = raw
        out.setdefault(agent, {})[param] = value
    return out


def _launch(args: argparse.Namespace) -> int:
    from ima.graph import load_graph

    graph = load_graph(args.graph, overrides=_parse_set(args.set))
    if args.foxglove is not None:
        graph = _with_foxglove(graph, args.foxglove, args.foxglove_teleop)
    realtime = args.realtime if args.realtime is not None else args.foxglove is not None
    if realtime:
        graph = _paced(graph)
    if args.inline:
        import logging

        from ima.inline import InlineRunner

        logging.basicConfig(level=logging.INFO, format="[%(name)s] %(levelname)s %(message)s")
        with InlineRunner(graph) as runner:
            stop = runner.run(max_time=args.timeout)
        print(f"[ima] {stop}")
        return 0
    from ima.launcher import run_graph

    result = run_graph(graph, timeout=args.timeout, as_host=args.as_host, keys=args.keys)
    print(f"[ima] {result.reason}", file=sys.stderr if result.exit_code else sys.stdout)
    return result.exit_code


def _with_foxglove(graph: Any, port: int, teleop: bool) -> Any:
    """The graph with a Foxglove server agent (kind ``foxglove``) watching it."""
    from ima.builder import GraphBuilder

    return GraphBuilder.from_graph(graph).attach("foxglove", port=port, teleop=teleop).build()


def _paced(graph: Any) -> Any:
    """The graph with its simulated clock's owner paced to the wall clock (``realtime``), when
    it has a simulated clock and its owner takes that parameter."""
    from ima.builder import GraphBuilder

    if graph.clock != "sim" or graph.clock_owner is None:
        return graph
    builder = GraphBuilder.from_graph(graph)
    return builder.build() if builder.pace() else graph


def _register_launch(sub: Any) -> None:
    p = sub.add_parser("launch", help="run a graph: one process per agent, or --inline")
    p.add_argument("graph", help="graph file (YAML)")
    p.add_argument("--inline", action="store_true", help="all agents in one process")
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="AGENT.PARAM=VALUE",
        help="override a parameter (value read as YAML); repeatable",
    )
    p.add_argument("--timeout", type=float, default=None, help="stop after this many seconds")
    p.add_argument(
        "--as",
        dest="as_host",
        metavar="HOST",
        default=None,
        help="in a graph that spans hosts, run this host's agents only",
    )
    p.add_argument(
        "--keys", metavar="DIR", default=None, help="key directory (overrides security.keys)"
    )
    p.add_argument(
        "--foxglove",
        nargs="?",
        type=int,
        const=8765,
        default=None,
        metavar="PORT",
        help="serve the graph's topics on a Foxglove WebSocket server, ws://127.0.0.1:PORT",
    )
    p.add_argument(
        "--foxglove-teleop",
        action="store_true",
        help="with --foxglove: the app's Teleop panel may drive, through the drive's arbiter",
    )
    p.add_argument(
        "--realtime",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="pace a simulated clock to the wall clock (default: on with --foxglove)",
    )
    p.set_defaults(func=_launch)


def _keys(args: argparse.Namespace) -> int:
    from pathlib import Path

    from ima.security import make_keys

    public, secret = make_keys(Path(args.folder), args.name)
    print(f"public key {public}  (copy it to every host that talks to this one)")
    print(f"secret key {secret}  (keep it on this host only)")
    return 0


def _register_keys(sub: Any) -> None:
    p = sub.add_parser("keys", help="make a CURVE key pair for authenticated links")
    p.add_argument("folder", help="key directory (made if missing)")
    p.add_argument("--name", default="ima", help="key pair name, such as the host's (default ima)")
    p.set_defaults(func=_keys)


def summary(ep: EntryPoint) -> str:
    """A command's one-line help, read from its module's source without importing it: the
    ``help=`` of the ``add_parser`` call that names it, else the module docstring's first line.
    """
    import importlib.util
    import re

    module, _, _ = ep.value.partition(":")
    try:
        spec = importlib.util.find_spec(module)
        origin = spec.origin if spec is not None else None
        source = Path(origin).read_text(encoding="utf-8") if origin else ""
    except (ImportError, OSError, ValueError):
        source = ""
    call = re.search(
        r"add_parser\(\s*[\"']" + re.escape(ep.name) + r"[\"'][^)]*?\bhelp\s*=\s*\"([^\"\n]*)\"",
        source,
    )
    if call:
        return call.group(1)
    doc = re.match(r'\s*(?:#[^\n]*\n\s*)*[rRuU]?"""\s*([^\n]*)', source)
    return doc.group(1).strip() if doc and doc.group(1).strip() else f"(from {ep.value})"


def build_parser(argv: Sequence[str]) -> argparse.ArgumentParser:
    from ima.registry import COMMAND_GROUP, group

    parser = argparse.ArgumentParser(prog="ima", description="IMA agent graphs for Scooter.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    _register_launch(sub)
    _register_keys(sub)
    eps = group(COMMAND_GROUP)
    wanted = next((a for a in argv if not a.startswith("-")), None)
    if wanted in ("launch", "keys"):
        return parser
    if wanted not in eps:  # the listing (``ima --help``, a typo): names and summaries only
        for ep in eps.values():
            sub.add_parser(ep.name, help=summary(ep))
        return parser
    try:
        eps[wanted].load()(sub)
    except Exception as exc:  # a broken plug-in says so and the others still list
        print(f"warning: command '{wanted}' failed to load: {exc}", file=sys.stderr)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        parser = build_parser(argv)
        args = parser.parse_args(argv)
        if getattr(args, "func", None) is None:
            parser.print_help()
            return 2
        return int(args.func(args) or 0)
    except ImaError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
