"""Operator dependence (the thesis's limitation 2): does who drives change what is learned?

fgh3 route 1 is taught by each scripted style (careful, hasty, jerky: five trials each), learned
and evaluated from the same perturbed starts. Reported per style: the salient features per
boundary (by sensor), the guards, the success rate, and how far the salient sets overlap with
the careful operator's (Jaccard over (boundary, feature) pairs).
"""

from __future__ import annotations

from typing import Any

from commands.experiments.analysis import salient_lines
from commands.experiments.routes import route_model
from commands.experiments.workspace import Workspace
from commands.harness.evaluation import plot_trajectories
from sims.operator_styles import OPERATOR_STYLES

WORLD, ROUTE = "fgh3", "route1"


def _pairs(result: Any) -> set[tuple[int, str]]:
    return {(k, n) for k, names in result.selection.salient.items() for n in names}


def run(ws: Workspace) -> dict[str, Any]:
    n = ws.n(10, 1)
    rows, notes, summary, results = [], [], {}, []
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
    return {
        "title": "Operator dependence: fgh3 route 1 taught by each scripted style",
        "rows": rows,
        "figures": [ws.relative(fig)],
        "notes": notes,
        "summary": summary,
    }
