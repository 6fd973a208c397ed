"""The outdoor route (thesis Ch. VIII): campus sidewalk, five episodes, three lighting batches.

Five careful scripted trials are taught under the sunny morning only, as the thesis taught on
one day; the model is then evaluated in three batches with people walking: 6 sunny morning,
4 sunny afternoon, 5 cloudy (thesis: 12/15, every failure in episode 3). A failed trial is
explained by :func:`~commands.experiments.analysis.diagnose`.
"""

from __future__ import annotations

from typing import Any

from commands.experiments.analysis import failures, salient_lines
from commands.experiments.workspace import Workspace, read_exemplar, summary_of
from commands.harness.evaluation import plot_trajectories

WORLD, ROUTE, TAUGHT_IN = "campus", "sidewalk", "sunny_morning"
BATCHES = (("sunny_morning", 6), ("sunny_afternoon", 4), ("cloudy", 5))
THESIS_SALIENT = (
    "boundary 1: laser, DMU, hue 1",
    "boundary 2: laser, compass, DMU, hue 3",
    "boundary 3: compass, DMU, hue 1, hue 10",
    "boundary 4: laser, compass, DMU",
)


def campus_model(ws: Workspace):
    """The campus model: shared with the CI/VI experiment."""
    trials = ws.trials(WORLD, ROUTE, ws.n(5, 2), lighting=TAUGHT_IN)
    return ws.learn("campus_sidewalk", trials)


def run(ws: Workspace) -> dict[str, Any]:
    model = campus_model(ws)
    offsets = read_exemplar(model.folder).offsets
    batches = [(light, ws.n(n, 1)) for light, n in BATCHES]
    results, rows, failed = [], [], []
    seed = 0
    for light, n in batches:
        r = ws.evaluate(model.fsm, WORLD, ROUTE, n, seed=seed, lighting=light, people=True)
        seed += n
        results.append(r)
        rows.append([f"batch {light}", f"{dict(BATCHES)[light]} trials", f"{r.successes}/{n}"])
        for f in failures(r, offsets):
            failed.append({"lighting": light, **f})
    total = summary_of(results)
    episodes = sorted({str(f["episode"]) for f in failed})
    fig = plot_trajectories(results, ws.out / "figures" / "outdoor_trajectories.png")
    salient = salient_lines(model.result)
    rows.insert(
        0,
        [
            "success (within 1.5 m)",
            "12/15 (80%)",
            f"{total['successes']}/{total['trials']} ({100 * total['rate']:.0f}%)",
        ],
    )
    rows.append(["failures in episode", "3 (all three)", ", ".join(episodes) or "none"])
    for i, line in enumerate(salient):
        rows.append(
            [
                f"salient, boundary {i + 1}",
                THESIS_SALIENT[i].split(": ", 1)[1] if i < len(THESIS_SALIENT) else "",
                line.split(": ", 1)[1],
            ]
        )
    goal = 14 / 15
    return {
        "title": "Outdoor route: campus sidewalk, three lighting batches",
        "rows": rows,
        "figures": [ws.relative(fig)],
        "notes": [
            f"taught: 5 careful trials under {TAUGHT_IN}; episodes "
            f"{' -> '.join(model.result.alignment.labels)}"
        ]
        + [f"failed trial {f['trial']} ({f['lighting']}): {f['why']}" for f in failed],
        "summary": {
            **total,
            "batches": {light: r.summary() for (light, _), r in zip(batches, results, strict=True)},
            "failures": failed,
            "salient": salient,
            "goal": ">= 14/15",
            "goal_met": total["rate"] >= goal - 1e-9 if not ws.quick else None,
        },
    }
