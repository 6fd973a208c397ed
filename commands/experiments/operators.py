"""Operator dependence (the thesis's limitation 2): does who drives change what is learned?

fgh3 route 1 is taught by each scripted style (careful, hasty, jerky: five trials each), learned
and evaluated from the same perturbed starts. Reported per style: the salient features per
boundary (by sensor), the guards, the success rate, and how far the salient sets overlap with
the careful operator's (Jaccard over (boundary, feature) pairs).

Then every built-in route is taught by the hasty and by the jerky operator, from two sets of
five teach seeds (0-4 and 10-14), and each model evaluated from ten starts: the goal is 9/10 or
better for every route, style and seed set. Learning cuts episodes at the operator's own
command (``teleop``), so a reflex that holds the base for a moment after a tight turn does not
make a stop the operator never made.
"""

from __future__ import annotations

from typing import Any

from commands.experiments.analysis import salient_lines
from commands.experiments.routes import route_model
from commands.experiments.workspace import Workspace
from commands.harness.evaluation import EvaluationResult, plot_trajectories
from sims.operator_styles import OPERATOR_STYLES

WORLD, ROUTE = "fgh3", "route1"
ROUTES = (
    ("fgh3", "route1"),
    ("fgh3", "route2"),
    ("fgh3", "route3"),
    ("fgh3", "route4"),
    ("fgh2", "route1"),
    ("campus", "sidewalk"),
    ("uniqueness", "route1"),
)
STYLES = ("hasty", "jerky")
SEED_SETS = (0, 10)
GOAL = 9  # of 10


def _pairs(result: Any) -> set[tuple[int, str]]:
    return {(k, n) for k, names in result.selection.salient.items() for n in names}


def run(ws: Workspace) -> dict[str, Any]:
    n = ws.n(10, 1)
    rows: list[list[str]] = []
    notes: list[str] = []
    summary: dict[str, Any] = {}
    results: list[EvaluationResult] = []
    models = {style: route_model(ws, WORLD, ROUTE, style) for style in OPERATOR_STYLES}
    reference = _pairs(models["careful"].result)
    for style, model in models.items():
        r = ws.evaluate(model.fsm, WORLD, ROUTE, n, seed=0)
        results.append(r)
        pairs = _pairs(model.result)
        union = pairs | reference
        jaccard = len(pairs & reference) / len(union) if union else 1.0
        lines = salient_lines(model.result)
        rows.append(
            [
                style,
                "-",
                f"{r.successes}/{n}; episodes {' -> '.join(model.result.alignment.labels)}; "
                f"{len(pairs)} salient, Jaccard vs careful {jaccard:.2f}",
            ]
        )
        notes.extend(f"{style}: {line}" for line in lines)
        summary[style] = {
            "evaluation": r.summary(),
            "salient": lines,
            "episodes": list(model.result.alignment.labels),
            "jaccard_vs_careful": round(jaccard, 3),
        }
    for r, style in zip(results, models, strict=True):
        r.policy = f"learned ({style})"
    fig = plot_trajectories(results, ws.out / "figures" / "operators_trajectories.png")
    every, short = every_route(ws, n, rows, notes)
    summary["routes"] = every
    summary["goal"] = f"hasty and jerky, every built-in route, each seed set: >= {GOAL}/10"
    summary["goal_met"] = not short if not ws.quick else None
    notes.insert(
        0,
        f"goal (>= {GOAL}/10 for every route, style and seed set): "
        + ("met" if not short else "missed: " + ", ".join(short)),
    )
    return {
        "title": "Operator dependence: fgh3 route 1 taught by each scripted style",
        "rows": rows,
        "figures": [ws.relative(fig)],
        "notes": notes,
        "summary": summary,
    }


def every_route(
    ws: Workspace, n: int, rows: list[list[str]], notes: list[str]
) -> tuple[dict[str, Any], list[str]]:
    """Hasty and jerky on every built-in route, from each seed set; the rows and the cases
    short of the goal."""
    out: dict[str, Any] = {}
    short: list[str] = []
    routes = ROUTES[:1] if ws.quick else ROUTES
    for world, route in routes:
        lighting = "sunny_morning" if world == "campus" else None
        for style in STYLES:
            cells = []
            for seed in SEED_SETS[:1] if ws.quick else SEED_SETS:
                trials = ws.trials(world, route, ws.n(5, 3), style, seed=seed, lighting=lighting)
                model = ws.learn(f"{world}_{route}_{style}_s{seed}", trials)
                r = ws.evaluate(model.fsm, world, route, n, seed=0, lighting=lighting)
                key = f"{world}/{route}"
                out.setdefault(key, {}).setdefault(style, {})[f"seeds {seed}-{seed + 4}"] = {
                    "success": r.successes,
                    "trials": len(r.trials),
                    "episodes": list(model.result.alignment.labels),
                    "excluded": sorted(model.result.alignment.excluded),
                }
                cells.append(f"seeds {seed}-{seed + 4}: {r.successes}/{len(r.trials)}")
                if r.successes < GOAL * len(r.trials) / 10:
                    short.append(f"{key} {style} seeds {seed}-{seed + 4}")
                if model.result.alignment.excluded:
                    notes.append(
                        f"{key} {style} seeds {seed}-{seed + 4}: excluded "
                        + "; ".join(f"{t}: {w}" for t, w in model.result.alignment.excluded.items())
                    )
            rows.append([f"{world}/{route}, {style}", "-", "; ".join(cells)])
    return out, short
