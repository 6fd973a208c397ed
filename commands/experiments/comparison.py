"""Every policy in every case, from the same starts: the learned chain against fair baselines.

Each case is a taught model and an evaluation: fgh3 routes 1-4, route 1's model on the second
floor (fgh2), the campus sidewalk, fgh3 route 1 with 15 % wheel slip, fgh3 route 1 with every
leg 30 % longer than taught (changed geometry, :mod:`sims.stretch`), fgh3 route 1 taught by
the hasty and by the jerky operator, and the routes unlike those corridor corners
(:data:`NEW_KINDS`: three turns, a U-turn at a dead end, a turn marked only by a panel, a park
path with walkers, the TurtleBot's 1 m maze and a loop), each taught with five careful trials.
Every policy of :class:`~commands.harness.trial.Policy` runs from the same seeded starts, under
the same drive, motor schema and reflexes:

* ``learned``: the learned FSM, run by the default sequencer; ``learned-fsm`` or
  ``learned-filter`` by the other one (its guards' votes, or the belief over its chain);
* ``odometry``: the mean path on odometry, laid where the FSM's start matching finds the robot
  (the baseline a user would build, localised once at the start as the FSM is);
* ``odometry-oracle``: the same path laid at the true start, the best that baseline can do;
* ``distance-chain``: the learned FSM with its guards removed, every boundary at its mean
  demonstrated distance (what the features add to the same behaviours);
* ``replay``: the mean commands, open loop.

The summary keeps ``policies.<policy>.<case>`` (``success``, ``trials``) and, for fgh3 route 1,
the number of salient features per boundary; ``report.write`` puts both at the top of
``summary.json``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from commands.experiments.analysis import failures
from commands.experiments.routes import route_model
from commands.experiments.workspace import Model, Workspace, read_exemplar
from commands.harness.evaluation import plot_trajectories
from commands.harness.trial import DEFAULT_SEQUENCER, SEQUENCERS
from sims.stretch import route_stretches

SLIP = 0.15
STRETCH = 1.3
OTHER = next(s for s in SEQUENCERS if s != DEFAULT_SEQUENCER)  # the sequencer not the default
POLICIES = (
    "learned",
    f"learned-{OTHER}",
    "odometry",
    "odometry-oracle",
    "distance-chain",
    "replay",
)
#: a policy of the comparison as the evaluation knows it: (policy, sequencer, oracle start)
EVALUATED = {
    "learned": ("learned", DEFAULT_SEQUENCER, False),
    f"learned-{OTHER}": ("learned", OTHER, False),
    "odometry": ("odometry", "fsm", False),
    "odometry-oracle": ("odometry", "fsm", True),
    "distance-chain": ("distance-chain", "fsm", False),
    "replay": ("replay", "fsm", False),
}
GOAL = 9  # of 10, the learned chain in every case


@dataclass(frozen=True)
class Case:
    """A model (taught on ``taught`` by ``operator``) and how it is evaluated."""

    name: str
    taught: tuple[str, str]
    world: str
    route: str
    operator: str = "careful"
    lighting: str | None = None
    options: dict[str, Any] = field(default_factory=dict)
    robot: str = "scooter"
    quick: bool = True  # run under ``--quick`` too


#: Routes unlike the built-in corridor corners (issue 23), each taught and driven on its own
#: world: (case, world, route, robot). Under ``--quick`` only the first runs.
NEW_KINDS = (
    ("threeturn", "threeturn", "three_turns", "scooter"),
    ("deadend", "deadend", "u_turn", "scooter"),
    ("panel", "panel", "into_hall", "scooter"),
    ("park", "park", "hedge_path", "scooter"),
    ("maze", "maze", "left_right", "turtlebot3"),
    ("loop", "loop", "round_the_block", "scooter"),
)


def cases() -> list[Case]:
    r1 = ("fgh3", "route1")
    return [
        *(Case(f"fgh3_route{i}", ("fgh3", f"route{i}"), "fgh3", f"route{i}") for i in range(1, 5)),
        Case("fgh2", r1, "fgh2", "route1"),
        Case("campus", ("campus", "sidewalk"), "campus", "sidewalk", lighting="sunny_morning"),
        Case("slip", r1, *r1, options={"slip": SLIP}),
        Case(
            "changed_geometry",
            r1,
            *r1,
            options={"stretch": tuple(route_stretches("fgh3", "route1", STRETCH))},
        ),
        Case("hasty", r1, *r1, operator="hasty"),
        Case("jerky", r1, *r1, operator="jerky"),
        *(
            Case(name, (world, route), world, route, robot=robot, quick=i == 0)
            for i, (name, world, route, robot) in enumerate(NEW_KINDS)
        ),
    ]


def model_of(ws: Workspace, case: Case) -> Model:
    if case.taught == ("campus", "sidewalk"):
        from commands.experiments.outdoor import campus_model

        return campus_model(ws)
    return route_model(ws, *case.taught, operator=case.operator, robot=case.robot)


def run(ws: Workspace) -> dict[str, Any]:
    n = ws.n(10, 1)
    policies: dict[str, dict[str, dict[str, int]]] = {p: {} for p in POLICIES}
    rows: list[list[str]] = []
    notes: list[str] = []
    figures: list[str] = []
    salient: dict[str, int] = {}
    for case in cases():
        if ws.quick and not case.quick:
            continue
        model = model_of(ws, case)
        results = []
        for policy in POLICIES:
            name, sequencer, oracle = EVALUATED[policy]
            r = ws.evaluate(
                model.fsm,
                case.world,
                case.route,
                n,
                seed=0,
                policy=name,
                lighting=case.lighting,
                oracle_start=oracle,
                robot=case.robot,
                sequencer=sequencer,
                **case.options,
            )
            r.policy = policy
            results.append(r)
            policies[policy][case.name] = {"success": r.successes, "trials": len(r.trials)}
        fig = plot_trajectories(results, ws.out / "figures" / f"comparison_{case.name}.png")
        figures.append(ws.relative(fig))
        cells = "; ".join(f"{r.policy} {r.successes}/{len(r.trials)}" for r in results)
        rows.append([case.name, "-", cells])
        offsets = read_exemplar(model.folder).offsets
        notes.extend(
            f"{case.name}, learned, failed trial {f['trial']}: {f['why']}"
            for f in failures(results[0], offsets)
        )
        if case.name == "fgh3_route1":
            sel = model.result.selection
            salient = {str(k): len(v) for k, v in sorted(sel.salient.items())}
            notes.append(
                "fgh3 route 1, salient per boundary (ranked, best first): "
                + "; ".join(f"B{k}: {', '.join(v)}" for k, v in sorted(sel.salient.items()))
            )
    learned = policies["learned"]
    short = [c for c, v in learned.items() if v["success"] < GOAL * v["trials"] / 10]
    ahead = {
        c: learned[c]["success"] > policies["odometry"][c]["success"]
        for c in ("slip", "changed_geometry")
    }
    notes.insert(
        0,
        f"goal: learned >= {GOAL}/10 in every case ("
        + ("met" if not short else f"missed in {', '.join(short)}")
        + "); ahead of the localised odometry baseline on slip and changed geometry: "
        + ", ".join(f"{c} {'yes' if v else 'no'}" for c, v in ahead.items()),
    )
    return {
        "title": "Every policy in every case, from the same starts",
        "rows": rows,
        "figures": figures,
        "notes": notes,
        "summary": {
            "policies": policies,
            "salient_per_boundary": salient,
            "goal_met": (not short and all(ahead.values())) if not ws.quick else None,
        },
        "top": {"policies": policies, "salient_per_boundary": salient},
    }
