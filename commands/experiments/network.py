"""``ima experiment network``: errands and a patrol over a network of taught routes, measured.

For each condition (a network's models, taught by one operator, and a wheel slip):

- **errands**: ``errands`` seeded random ones. The robot is put down on a random route of the
  network, part way along, and sent to a random place whose plan (from the truth) is 2 to 5
  legs; success is ending within 1.5 m of the place;
- **legs**: every leg of every errand, scored where it ended (a handover, or the arrival)
  against its place, beside the same route driven alone (``alone`` trials per route);
- **handovers without a stop**: the robot's speed about each handover;
- **a patrol**: ``loops`` rounds of three places, one run, with the error at each round's
  end, so that drift from the first round to the last shows.

``summary.json`` holds every condition's figures and, over all of them, ``errands.success``,
``legs.success``, ``handovers_without_stop``, ``replans``, ``patrol.loops_completed`` and
``final_error_m``; ``report.md`` the tables and ``network.svg`` the floor with the routes
and the patrol's path. Every trial is one of the trial harness's, run by the same pool as
``ima evaluate``'s.
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from commands.harness.errand import (
    Errand,
    ErrandOutcome,
    errand_spec,
    place_positions,
    score_errand,
)
from commands.harness.pool import TrialPool
from commands.harness.trial import SUCCESS_RADIUS, TrialRun, TrialSpec, run_trial
from ima.errors import ImaError
from sequencer.network.network_file import Network, read_network
from sims.world import World
from sims.world_file import load_world

PATROL = ("kitchen", "printer", "library")  # the built-in office's east inner loop
MIN_LEGS, MAX_LEGS = 2, 5


@dataclass(frozen=True)
class Condition:
    """Which network's models, and how much the wheels slip."""

    name: str
    network: str
    slip: float = 0.0


CONDITIONS = {
    "careful": Condition("careful", "office"),
    "joystick": Condition("joystick", "office-joystick"),
    "careful-slip": Condition("careful-slip", "office", 0.15),
    "joystick-slip": Condition("joystick-slip", "office-joystick", 0.15),
}


def draw_errands(network: Network, n: int, seed: int) -> list[Errand]:
    """``n`` errands, each put down on a random route part way along (within its first 80 %)
    and sent to a random place 2 to 5 legs away by the plan."""
    rng = np.random.default_rng(seed)
    out: list[Errand] = []
    while len(out) < n:
        r = network.routes[int(rng.integers(len(network.routes)))]
        distance = float(rng.uniform(0.0, 0.8 * r.length))
        goal = str(rng.choice(list(network.places)))
        e = Errand(r.name, distance, (goal,), 1, seed + len(out))
        try:
            legs = e.legs(network)
        except ImaError:
            continue
        if MIN_LEGS <= len(legs) <= MAX_LEGS:
            out.append(e)
    return out


def _alone_specs(network: Network, network_file: Path, trials: int, slip: float, seed: int):
    specs = []
    for r in network.routes:
        for i in range(trials):
            specs.append(
                TrialSpec(
                    fsm=r.fsm_path,
                    world=r.spec.world,
                    route=r.spec.route,
                    seed=seed + i,
                    slip=slip,
                )
            )
    return specs


def run_condition(
    cond: Condition,
    pool: TrialPool,
    errands: int,
    loops: int,
    alone: int,
    seed: int,
    say: Any,
    networks_dir: Path,
) -> dict[str, Any]:
    """One condition's errands, legs alone and patrol, scored."""
    file = (
        networks_dir / f"{cond.network}.yaml"
        if not Path(cond.network).is_file()
        else Path(cond.network)
    )
    network = read_network(file)
    world = load_world(network.routes[0].spec.world)
    places = place_positions(network, world)
    drawn = draw_errands(network, errands, seed)
    extra = {"slip": cond.slip}
    specs = [errand_spec(network, file, world, e, "scooter", **extra) for e in drawn]
    patrol = Errand(_patrol_start(network), 0.0, PATROL, loops, seed + 1000)
    patrol_spec = errand_spec(network, file, world, patrol, "scooter", **extra)
    alone_specs = _alone_specs(network, file, alone, cond.slip, seed + 2000)
    say(f"{cond.name}: {len(specs)} errands, {len(alone_specs)} routes alone, a patrol of {loops}")
    t0 = time.monotonic()
    runs: list[TrialRun] = pool.map([*specs, patrol_spec, *alone_specs], task=run_trial)
    errand_runs, patrol_run, alone_runs = (
        runs[: len(specs)],
        runs[len(specs)],
        runs[len(specs) + 1 :],
    )
    outcomes = [
        score_errand(run, e, network, places) for run, e in zip(errand_runs, drawn, strict=True)
    ]
    patrol_out = score_errand(patrol_run, patrol, network, places)
    by_route_alone: dict[str, list[bool]] = {}
    for spec, run in zip(alone_specs, alone_runs, strict=True):
        name = next(r.name for r in network.routes if r.fsm_path == spec.fsm)
        by_route_alone.setdefault(name, []).append(run.success)
    result = _figures(outcomes, patrol_out, by_route_alone, places, PATROL[-1])
    result.update(
        condition=cond.name,
        network=str(file),
        slip=cond.slip,
        seconds=round(time.monotonic() - t0, 1),
        errand_runs=[o.as_dict() for o in outcomes],
        patrol_run=patrol_out.as_dict(),
    )
    result["_patrol_path"] = patrol_run.trajectory[:, :2].round(3).tolist()
    return result


def _patrol_start(network: Network) -> str:
    """The route the patrol is put down on: the one leaving its last place for its first."""
    for r in network.leaving(PATROL[-1]):
        if r.destination == PATROL[0]:
            return r.name
    return network.leaving(PATROL[-1])[0].name


def _figures(
    outcomes: Sequence[ErrandOutcome],
    patrol: ErrandOutcome,
    alone: dict[str, list[bool]],
    places: dict[str, tuple[float, float]],
    patrol_end: str,
) -> dict[str, Any]:
    legs = [leg for o in outcomes for leg in o.legs]
    by_route: dict[str, list[bool]] = {}
    for leg in legs:
        by_route.setdefault(leg.route, []).append(leg.success)
    handovers = [leg for o in outcomes for leg in o.legs[:-1]]
    loop_errors = [e for p, _, e in patrol.arrivals if p == patrol_end]
    finals = [o.final_error for o in outcomes]
    return {
        "errands": {
            "success": sum(o.success for o in outcomes),
            "total": len(outcomes),
        },
        "legs": {
            "success": sum(leg.success for leg in legs),
            "total": len(legs),
            "by_route": {r: _rate(v) for r, v in sorted(by_route.items())},
            "alone": {r: _rate(v) for r, v in sorted(alone.items())},
            "below_alone": sorted(
                r for r, v in by_route.items() if r in alone and _frac(v) < _frac(alone[r])
            ),
        },
        "handovers_without_stop": {
            "count": sum(leg.moving for leg in handovers),
            "total": len(handovers),
        },
        "replans": sum(o.replans for o in outcomes),
        "patrol": {
            "loops_completed": len(loop_errors),
            "loop_errors_m": [round(e, 3) for e in loop_errors],
            "drift_m": round(loop_errors[-1] - loop_errors[0], 3) if len(loop_errors) > 1 else None,
            "ending": patrol.ending,
            "replans": patrol.replans,
        },
        "final_error_m": round(float(np.median(finals)), 3) if finals else None,
        "places": {p: list(xy) for p, xy in places.items()},
    }


def _frac(v: list[bool]) -> float:
    return sum(v) / len(v) if v else math.nan


def _rate(v: list[bool]) -> dict[str, int]:
    return {"success": int(sum(v)), "total": len(v)}


def run_network(
    out: Path,
    conditions: Sequence[str] = tuple(CONDITIONS),
    errands: int = 20,
    loops: int = 10,
    alone: int = 3,
    seed: int = 0,
    workers: int = 1,
    scheduler: str | None = None,
    quick: bool = False,
    networks_dir: Path | None = None,
) -> dict[str, Any]:
    """Every condition into ``out``: ``summary.json``, ``report.md`` and ``network.svg``."""
    from commands.go import NETWORKS_DIR

    unknown = [c for c in conditions if c not in CONDITIONS]
    if unknown:
        raise ImaError(
            f"unknown condition(s) {', '.join(unknown)}",
            key="--conditions",
            hint=f"choose from {', '.join(CONDITIONS)}",
        )
    if quick:
        errands, loops, alone = min(errands, 3), min(loops, 2), min(alone, 1)
    out.mkdir(parents=True, exist_ok=True)

    def say(text: str) -> None:
        print(text, file=sys.stderr, flush=True)

    results: dict[str, Any] = {}
    with TrialPool(workers, scheduler) as pool:
        for name in conditions:
            results[name] = run_condition(
                CONDITIONS[name],
                pool,
                errands,
                loops,
                alone,
                seed,
                say,
                networks_dir or NETWORKS_DIR,
            )
            say(_line(name, results[name]))
    summary = _summary(results)
    paths = {name: r.pop("_patrol_path") for name, r in results.items()}
    summary["conditions"] = results
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    (out / "report.md").write_text(report(summary))
    first = next(iter(results.values()))
    world = load_world(read_network(first["network"]).routes[0].spec.world)
    (out / "network.svg").write_text(network_svg(world, read_network(first["network"]), paths))
    return summary


def _line(name: str, r: dict[str, Any]) -> str:
    e, legs, h = r["errands"], r["legs"], r["handovers_without_stop"]
    return (
        f"{name}: errands {e['success']}/{e['total']}, legs {legs['success']}/{legs['total']}, "
        f"handovers without a stop {h['count']}/{h['total']}, replans {r['replans']}, patrol "
        f"loops {r['patrol']['loops_completed']}, median final error {r['final_error_m']} m"
    )


def _summary(results: dict[str, Any]) -> dict[str, Any]:
    def total(key: str, part: str) -> dict[str, int]:
        return {
            part: sum(r[key][part] for r in results.values()),
            "total": sum(r[key]["total"] for r in results.values()),
        }

    finals = [o["final_error_m"] for r in results.values() for o in r["errand_runs"]]
    return {
        "errands": total("errands", "success"),
        "legs": total("legs", "success"),
        "handovers_without_stop": total("handovers_without_stop", "count"),
        "replans": sum(r["replans"] for r in results.values()),
        "patrol": {
            "loops_completed": {n: r["patrol"]["loops_completed"] for n, r in results.items()},
            "drift_m": {n: r["patrol"]["drift_m"] for n, r in results.items()},
        },
        "final_error_m": round(float(np.median(finals)), 3) if finals else None,
        "success_radius_m": SUCCESS_RADIUS,
    }


def report(summary: dict[str, Any]) -> str:
    """The experiment's tables, as Markdown."""
    lines = [
        "# A network of taught routes",
        "",
        "Errands: put down part way along a random route, sent to a random place 2-5 legs away.",
        f"Success: ending within {SUCCESS_RADIUS} m of the place. ![the floor](network.svg)",
        "",
        "| condition | errands | legs | handovers without a stop | replans | patrol loops | "
        "patrol drift | median final error |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for name, r in summary["conditions"].items():
        e, legs, h, p = r["errands"], r["legs"], r["handovers_without_stop"], r["patrol"]
        lines.append(
            f"| {name} | {e['success']}/{e['total']} | {legs['success']}/{legs['total']} | "
            f"{h['count']}/{h['total']} | {r['replans']} | {p['loops_completed']} | "
            f"{p['drift_m']} m | {r['final_error_m']} m |"
        )
    lines += ["", "## Each route: as a leg of an errand, and alone", ""]
    lines += ["| condition | route | as a leg | alone |", "| --- | --- | --- | --- |"]
    for name, r in summary["conditions"].items():
        for route, alone in r["legs"]["alone"].items():
            leg = r["legs"]["by_route"].get(route, {"success": 0, "total": 0})
            lines.append(
                f"| {name} | {route} | {leg['success']}/{leg['total']} | "
                f"{alone['success']}/{alone['total']} |"
            )
    lines += ["", "## The patrol's error at each round's end (m)", ""]
    for name, r in summary["conditions"].items():
        lines.append(f"- {name}: {r['patrol']['loop_errors_m']} ({r['patrol']['ending']})")
    return "\n".join(lines) + "\n"


def network_svg(world: World, network: Network, paths: dict[str, list[list[float]]]) -> str:
    """The floor: walls, the network's routes (arrows), its places, and each patrol's path."""
    xs = [v for w in world.walls for v in (w.x0, w.x1)]
    ys = [v for w in world.walls for v in (w.y0, w.y1)]
    x0, x1, y0, y1 = min(xs) - 1, max(xs) + 1, min(ys) - 1, max(ys) + 1
    scale = 30.0

    def xy(x: float, y: float) -> str:
        return f"{(x - x0) * scale:.1f},{(y1 - y) * scale:.1f}"

    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{(x1 - x0) * scale:.0f}" '
        f'height="{(y1 - y0) * scale:.0f}" font-family="sans-serif" font-size="11">',
        '<defs><marker id="a" markerWidth="8" markerHeight="8" refX="6" refY="3" '
        'orient="auto"><path d="M0,0 L6,3 L0,6 z" fill="#3465a4"/></marker></defs>',
    ]
    for w in world.walls:
        p = f"{xy(w.x0, w.y0)} {xy(w.x1, w.y1)}"
        out.append(f'<polyline points="{p}" fill="none" stroke="#555" stroke-width="2"/>')
    for r in network.routes:
        route = world.route(r.spec.route)
        p = " ".join(xy(float(a), float(b)) for a, b in route.waypoints)
        out.append(
            f'<polyline points="{p}" fill="none" stroke="#3465a4" stroke-width="1.5" '
            f'stroke-dasharray="4 3" marker-end="url(#a)"><title>{r.name}</title></polyline>'
        )
    colours = ["#cc0000", "#4e9a06", "#c4a000", "#75507b"]
    for i, (name, path) in enumerate(paths.items()):
        if path:
            p = " ".join(xy(a, b) for a, b in path[::5])
            colour = colours[i % len(colours)]
            out.append(
                f'<polyline points="{p}" fill="none" stroke="{colour}" stroke-width="1" '
                f'opacity="0.7"><title>patrol, {name}</title></polyline>'
            )
    for name, (px, py) in place_positions(network, world).items():
        cx, cy = xy(px, py).split(",")
        out.append(f'<circle cx="{cx}" cy="{cy}" r="5" fill="#000"/>')
        out.append(f'<text x="{float(cx) + 6}" y="{float(cy) - 6}">{name}</text>')
    out.append("</svg>")
    return "\n".join(out) + "\n"


__all__ = ["CONDITIONS", "Condition", "draw_errands", "network_svg", "report", "run_network"]
