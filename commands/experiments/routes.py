"""The indoor routes (thesis Ch. VIII): four routes of fgh3 and route 1 on the similar fgh2.

Each fgh3 route is taught with five careful trials and evaluated with ten from perturbed starts
(thesis: 40/40); the route-1 model is then taken to the second floor, fgh2, whose route 1 has
the same shape (thesis: 10/10). The two baselines of the harness (open-loop replay of the mean
commands, odometry teach-and-repeat) run from the same starts, fewer of them, for scale.
"""

from __future__ import annotations

from typing import Any

from commands.experiments.analysis import by_sensor, failures
from commands.experiments.workspace import Model, Workspace, read_exemplar, summary_of
from commands.harness.evaluation import plot_trajectories

INDOOR = (("fgh3", "route1"), ("fgh3", "route2"), ("fgh3", "route3"), ("fgh3", "route4"))
SIMILAR_FLOOR = ("fgh2", "route1")
BASELINES = ("replay", "odometry")


def route_model(
    ws: Workspace, world: str, route: str, operator: str = "careful", robot: str = "scooter"
) -> Model:
    """Five teach trials of a route (three under ``--quick``), learned; shared by name."""
    trials = ws.trials(world, route, ws.n(5, 3), operator=operator, robot=robot)
    name = f"{world}_{route}_{operator}" + ("" if robot == "scooter" else f"_{robot}")
    return ws.learn(name, trials)


def run(ws: Workspace) -> dict[str, Any]:
    n, n_base = ws.n(10, 1), ws.n(5, 0)
    rows: list[list[str]] = []
    figures: list[str] = []
    summary: dict[str, Any] = {}
    notes: list[str] = []
    learned = []
    plan = [(w, r, w, r) for w, r in INDOOR] + [("fgh3", "route1", *SIMILAR_FLOOR)]
    for taught_w, taught_r, world, route in plan:
        model = route_model(ws, taught_w, taught_r)
        results = [ws.evaluate(model.fsm, world, route, n, seed=0)]
        for policy in BASELINES if n_base else ():
            results.append(ws.evaluate(model.fsm, world, route, n_base, seed=0, policy=policy))
        key = f"{world}/{route}"
        fig = plot_trajectories(results, ws.out / "figures" / f"routes_{world}_{route}.png")
        figures.append(ws.relative(fig))
        summary[key] = {r.policy: r.summary() for r in results}
        if world == taught_w:
            learned.append(results[0])
        base = ", ".join(f"{r.policy} {r.successes}/{len(r.trials)}" for r in results[1:])
        rows.append(
            [
                key + ("" if world == taught_w else f" (taught on {taught_w})"),
                "10/10",
                f"{results[0].successes}/{n}" + (f" (baselines: {base})" if base else ""),
            ]
        )
        offsets = read_exemplar(model.folder).offsets
        notes.extend(
            f"{key}, failed trial {f['trial']}: {f['why']}" for f in failures(results[0], offsets)
        )
        if world == taught_w:
            sel = model.result.selection
            salient = {f for names in sel.salient.values() for f in names}
            notes.append(f"{key}: salient anywhere: {by_sensor(salient)}")
    total = summary_of(learned)
    rows.insert(0, ["fgh3 routes 1-4", "40/40", f"{total['successes']}/{total['trials']}"])
    summary["indoor_total"] = total
    notes.insert(
        0,
        "thesis, route 1 salient: hue 1, hue 10, laser, compass, DMU heading; routes "
        "3-4 (windows): non-visual only",
    )
    return {
        "title": "Indoor routes: fgh3 routes 1-4 and route 1 on the similar floor fgh2",
        "rows": rows,
        "figures": figures,
        "notes": notes,
        "summary": summary,
    }
