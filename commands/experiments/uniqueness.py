"""Uniqueness (the thesis's future-work item 1): oscillating light along a corridor.

The ``uniqueness`` world has bright and dark bands along its corridor and the same lamps at the
turn: the bands are as bright as the light the camera sees just before the turn, so the
brightness count crosses there the level it crosses at the turn ("the same pattern also occurs
elsewhere"). Route 1 is taught (five careful trials) and learned twice: with the uniqueness
criterion (a precursor is a trigger only if its detector never fires before the boundary's
window in the teach trials) and without it (every salient precursor is a trigger, as the thesis
selected).

Each model is run with two readings of how triggers fire a transition, on the same seeded starts:

* **weighted vote** (the pipeline's): a transition fires when the fired guards' weights (their
  detectors' separation) reach half the boundary's total, so a non-unique trigger may be
  outvoted by unique ones;
* **any trigger** (the thesis as written: every salient precursor is a trigger, each able to
  fire the transition): equal weights, vote threshold 1/n, one fired guard suffices.

Two single-guard ablations show what one non-unique feature does when the robot relies on it
alone: boundary k guarded by the non-unique precursor (the lighting first), against the same
boundary guarded by its best separated unique precursor.
"""

from __future__ import annotations

import copy
import math
import shutil
from dataclasses import replace
from typing import Any

from commands.experiments.analysis import failures, transitions
from commands.experiments.workspace import Model, Workspace, read_exemplar
from commands.harness.evaluation import EvaluationResult, plot_trajectories
from sequencer.learn.chain import Chain
from sequencer.learn.compile import write_fsm
from sequencer.learn.pipeline import LearnConfig
from sequencer.learn.select import SelectionConfig
from sequencer.learn.uniqueness import UniquenessResult

WORLD, ROUTE = "uniqueness", "route1"


def non_unique(model: Model) -> list[UniquenessResult]:
    """Salient precursors that fired before their window, the lighting first, then most fires."""
    found = [u for u in model.result.selection.uniqueness.values() if not u.unique]
    return sorted(found, key=lambda u: (u.feature != "brightness", -len(u.false_fires), u.k))


def any_vote(n: int) -> float:
    """The vote threshold at which one of ``n`` equally weighted guards fires the transition,
    rounded down so the FSM file's six decimals never lift it above 1/n."""
    return math.floor(1e6 / max(1, n)) / 1e6


def any_trigger(chain: Chain) -> Chain:
    """``chain`` with every trigger able to fire its transition alone (equal weights, 1/n)."""
    out = copy.deepcopy(chain)
    for link in out.links:
        link.guards = [replace(g, weight=1.0) for g in link.guards]
        link.vote = any_vote(len(link.guards))
        link.agree = 1
    return out


def single_guard(chain: Chain, u: UniquenessResult) -> Chain:
    """``chain`` with boundary ``u.k`` guarded by ``u``'s detector alone."""
    out = copy.deepcopy(chain)
    for link in out.links:
        if link.boundary == u.k:
            link.guards = [replace(u.spec, weight=1.0)]
    return out


def variant(ws: Workspace, base: Model, name: str, chain: Chain) -> Model:
    """A model folder holding ``chain`` beside ``base``'s mean demonstration (the FSM is data)."""
    folder = ws.out / "models" / name
    folder.mkdir(parents=True, exist_ok=True)
    write_fsm(folder / "fsm.yaml", chain)
    shutil.copy(base.folder / "exemplar.npz", folder / "exemplar.npz")
    return Model(name, folder, base.result)


def guard_counts(chain: Chain) -> str:
    return ", ".join(f"B{link.boundary}: {len(link.guards)}" for link in chain.links)


def run(ws: Workspace) -> dict[str, Any]:
    trials = ws.trials(WORLD, ROUTE, ws.n(5, 3))
    with_u = ws.learn("uniqueness_with", trials)
    without = ws.learn(
        "uniqueness_without",
        trials,
        LearnConfig(selection=SelectionConfig(uniqueness=False)),
    )
    bad = non_unique(without)
    removed = sorted(f"B{u.k} {u.feature}" for u in bad)
    chains: dict[str, tuple[Model, Chain]] = {}
    for tag, model in (("with", with_u), ("without", without)):
        chains[f"weighted vote, {tag} uniqueness"] = (model, model.result.chain)
    for tag, model in (("with", with_u), ("without", without)):
        chains[f"any trigger, {tag} uniqueness"] = (model, any_trigger(model.result.chain))
    notes = []
    if bad:
        u = bad[0]
        early = [d for d in u.delays if d is not None and d < 0]
        tau = without.result.chain.tau
        kept = {g.feature for link in without.result.chain.links for g in link.guards}
        notes.append(
            f"non-unique precursor: {u.feature} at boundary {u.k}, fired before the window in "
            f"{len(u.false_fires)}/{len(u.delays)} teach trials (as early as "
            f"{-min(early, default=0) * tau:.0f} s before the turn); a trigger without "
            f"uniqueness: {u.feature in kept}"
        )
        link = next(x for x in without.result.chain.links if x.boundary == u.k)
        share = sum(g.weight for g in link.guards if g.feature == u.feature)
        notes.append(
            f"its share of boundary {u.k}'s weighted vote without uniqueness: {share:.3f} of "
            f"{len(link.guards)} guards (the transition needs {link.vote}), so it is outvoted "
            "there; under 'any trigger' it fires the transition alone"
        )
        chains[f"B{u.k} on {u.feature} alone (non-unique)"] = (
            without,
            single_guard(without.result.chain, u),
        )
        good = with_u.result.selection.triggers(u.k)
        if good:
            chains[f"B{u.k} on {good[0].feature} alone (unique)"] = (
                with_u,
                single_guard(with_u.result.chain, good[0]),
            )
    else:
        notes.append("no salient precursor fired before its window: the criterion removed nothing")
    n = ws.n(5, 1)
    results: dict[str, EvaluationResult] = {}
    rows = [["non-unique precursors removed", "(future work)", ", ".join(removed) or "none"]]
    for i, (label, (base, chain)) in enumerate(chains.items()):
        model = variant(ws, base, f"uniqueness_v{i}", chain)
        r = ws.evaluate(model.fsm, WORLD, ROUTE, n, seed=0)
        results[label] = r
        votes = sorted({round(link.vote, 3) for link in chain.links})
        rows.append(
            [
                label,
                "-",
                f"{r.successes}/{len(r.trials)} (guards {guard_counts(chain)}; vote {votes})",
            ]
        )
        offsets = read_exemplar(model.folder).offsets
        steps = {t.index: transitions(t) for t in r.trials}
        for f in failures(r, offsets):
            at = "; ".join(
                f"{c.time:.1f} s {c.previous} -> {c.state}" for c in steps[int(f["trial"])]
            )
            notes.append(f"{label}, trial {f['trial']} (seed {f['seed']}): {f['why']} ({at})")
    notes.append(
        f"every variant runs the same {n} seeded starts (evaluation seed 0) on the same "
        "mean demonstration; only the guards and the vote threshold differ"
    )
    named = [replace(r, policy=label) for label, r in results.items()]  # panel titles
    fig = plot_trajectories(named, ws.out / "figures" / "uniqueness_trajectories.png")
    return {
        "title": "Uniqueness criterion: oscillating light along a corridor",
        "rows": rows,
        "figures": [ws.relative(fig)],
        "notes": notes,
        "summary": {
            "removed": removed,
            "success": {k: r.summary() for k, r in results.items()},
        },
    }
