"""``ima go`` and ``ima patrol``: send the robot to a place over a network of taught routes.

``ima go PLACE --network FILE`` locates the robot on every route of the network at once,
plans the cheapest way there by demonstrated distance, and drives the routes in turn, handing
over at each junction without stopping; it replans when a route fails or the robot is found
elsewhere. ``ima patrol PLACE PLACE ...`` goes round the places until stopped (``--loops N``:
N times). In the simulator the robot is put down ``--at`` a route of the network (its start by
default, or ``ROUTE:METRES`` along it); ``--link zenoh`` drives a real robot instead. A place no
taught way reaches is said before the robot moves, with what to teach.

The built-in network ``office`` (six places, eight routes round and between two blocks of
rooms, taught by the careful operator; ``office-joystick`` by the joystick operator) is used
when ``--network`` names it.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from commands.arguments import seed
from commands.harness.trial import SUCCESS_RADIUS, TrialSpec, run_trial
from commands.live_flags import add_live_flags
from ima.errors import ImaError
from sequencer.fsm.events import StateChange, describe
from sequencer.network.network_file import Network, read_network

NETWORKS_DIR = Path(__file__).with_name("networks")


def resolve_network(name: str | Path) -> Path:
    """The network file ``name`` stands for: a file, or a built-in network by name.

    Raises:
        ImaError: neither (the built-in networks are named).
    """
    p = Path(name)
    if p.suffix in (".yaml", ".yml") or p.exists():
        return p
    builtin = NETWORKS_DIR / f"{p.name}.yaml"
    if builtin.is_file():
        return builtin
    known = sorted(f.stem for f in NETWORKS_DIR.glob("*.yaml"))
    raise ImaError(
        f"no network '{name}'",
        key="--network",
        hint=f"give a network file, or a built-in network: {', '.join(known) or 'none'}",
    )


def _at(text: str | None, network: Network) -> tuple[str, float]:
    if text is None:
        return network.routes[0].name, 0.0
    route, _, metres = text.partition(":")
    network.route(route)
    try:
        distance = float(metres) if metres else 0.0
    except ValueError:
        raise ImaError(f"--at expects ROUTE[:METRES], got '{text}'", key="--at") from None
    if not distance >= 0:
        raise ImaError(f"--at: metres along the route must be >= 0, got {metres}", key="--at")
    return route, distance


def _go(args: argparse.Namespace, goals: list[str], loops: int) -> int:
    from commands.harness.errand import Errand, errand_spec, place_positions, score_errand
    from sims.world_file import load_world

    file = resolve_network(args.network)
    network = read_network(file)
    for i, g in enumerate(goals):
        network.check_place(g, f"places[{i}]")
        if not network.reaching(g):
            raise ImaError(
                f"no taught route reaches '{g}'",
                file=network.file,
                key="routes",
                hint=f"teach one: ima teach --from PLACE --to {g}",
            )
    extra: dict[str, Any] = {
        "slip": args.slip,
        "time_limit": args.time_limit,
        "foxglove": args.foxglove,
        "foxglove_teleop": args.foxglove_teleop,
    }
    if args.link is not None:
        first = network.routes[0].spec
        trial = TrialSpec(
            fsm=file,
            world=first.world,
            route=first.route,
            robot=args.robot or "scooter",
            network=file,
            goals=tuple(goals),
            loops=loops,
            link=args.link,
            connect=tuple(args.connect),
            truth=args.truth,
            **extra,
        )
        errand = None
    else:
        route, distance = _at(args.at, network)
        errand = Errand(route, distance, tuple(goals), loops, args.seed)
        world = load_world(args.world or network.route(route).spec.world)
        trial = errand_spec(network, file, world, errand, args.robot or "scooter", **extra)
        print(
            f"{network.name}: put down on {route}, {distance:.1f} m along; going to "
            f"{', '.join(goals)}" + (f" ({loops} times round)" if loops != 1 else ""),
            flush=True,
        )
        print(f"planned from the truth: {' -> '.join(errand.legs(network)) or 'already there'}")

    def say(change: StateChange) -> None:
        print(describe(change), flush=True)
        ev = change.evidence
        if "handover" in ev:
            print(f"  handover {ev['handover']['from']} -> {ev['handover']['to']}", flush=True)
        if "arrived" in ev:
            print(f"  arrived at {ev['arrived']}", flush=True)
        if "replan" in ev:
            legs = ev.get("network", {}).get("legs", [])
            print(f"  replanned ({ev['replan']}): {' -> '.join(x['route'] for x in legs)}")

    run = run_trial(trial, processes=not args.inline, on_change=say)
    print(f"[ima] {run.stop.sentence}")
    if errand is None or run.final is None:
        return 0 if run.ending.value == "finished" else 1
    places = place_positions(network, load_world(trial.world))
    outcome = score_errand(run, errand, network, places)
    for leg in outcome.legs:
        print(
            f"leg {leg.route}: {leg.error:.2f} m from {leg.destination} "
            f"({'reached' if leg.success else 'missed'})"
            + ("" if leg.moving else ", stopped at the handover")
        )
    verdict = "reached" if outcome.success else "missed"
    print(
        f"final error {outcome.final_error:.2f} m from {goals[-1]} ({verdict}, tolerance "
        f"{SUCCESS_RADIUS} m); {outcome.replans} replans"
    )
    return 0 if outcome.success and run.ending.value == "finished" else 1


def _add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--network", required=True, help="network file, or a built-in (office)")
    p.add_argument("--world", default=None, help="world to drive in (default: the routes')")
    p.add_argument("--robot", default=None, help="robot description (default scooter)")
    p.add_argument(
        "--at",
        default=None,
        metavar="ROUTE[:METRES]",
        help="in the simulator: put the robot down on this route of the network, METRES along "
        "it (default: the first route's start)",
    )
    p.add_argument("--seed", type=seed, default=0, help="simulator seed")
    p.add_argument("--slip", type=float, default=0.0, help="wheel slip fraction, [0, 0.5)")
    p.add_argument("--inline", action="store_true", help="all agents in one process")
    p.add_argument("--time-limit", type=float, default=None, help="seconds at most")
    add_live_flags(p)
    p.add_argument(
        "--truth",
        action="store_true",
        help="with --link: the robot publishes a ground-truth pose on /pose (else odometry)",
    )


def register(subparsers: Any) -> None:
    p = subparsers.add_parser("go", help="go to a place over a network of taught routes")
    p.add_argument("place", help="the place to go to")
    _add_common(p)
    p.set_defaults(func=lambda a: _go(a, [a.place], 1))


def register_patrol(subparsers: Any) -> None:
    p = subparsers.add_parser("patrol", help="go round places of a network until stopped")
    p.add_argument("places", nargs="+", help="the places, in the order to visit them")
    _add_common(p)
    p.add_argument("--loops", type=int, default=0, help="rounds (default 0: until stopped)")
    p.set_defaults(func=lambda a: _go(a, list(a.places), a.loops))


__all__ = ["register", "register_patrol", "resolve_network"]
