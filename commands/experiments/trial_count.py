"""How many teach trials? (thesis Ch. VIII's table and its future-work item 2.)

A reference selection comes from 20 careful trials of fgh3 route 1 (seeds 100..119); then the
real pipeline (``learn``: segment ... select) runs on every combination of k of seven other
trials (seeds 0..6), k = 2..7, and each selection is scored against the reference as type-I
(random kept) and type-II (salient dropped) rates (:mod:`sequencer.learn.selection_errors`, whose
docstring states the denominators). The items are (boundary, feature) pairs over the reference's
boundaries and every candidate feature.

Like with like: every selection, the reference's included, is the same ``learn`` with the same
thresholds. Two designs are scored from the same learned combinations:

* **disjoint** (the goal's): the subsets come from trials the reference never saw, so the rates
  include how one set of teach runs differs from another;
* **nested** (the thesis's: "the original five teleoperation trials were combined into groups"
  and compared with the five-trial selection): the subsets come from the seven teach trials and
  the reference is the selection from all seven.

Four criteria: the pipeline's selection (the default ``ranked`` criterion of
:mod:`sequencer.learn.select`: few features that change a lot across the event, ranked, at most
eight per boundary); the thesis's whole selection (``criterion="thesis"``: consistency,
correlation, per-trial correlation, separation); consistency alone, what the thesis's table used
("only consistency ... was considered here"); and, as a proposed change measured here but not in
the pipeline, the thesis's selection with its scatter estimates corrected for the number of
trials M. CI is the mean
absolute deviation from the *sample* mean of M trials, whose expectation is sigma sqrt(2/pi)
sqrt((M-1)/M): with 3 trials it reads 18 % lower than with 20 for the same scatter, so one
threshold admits at k = 3 what it rejects at 20. Separation divides by an RMS about the sample
mean, biased the same way. The correction multiplies CI / |W| by sqrt(M/(M-1)) and divides the
separation by it. The type-I items of 3 trials are listed with the reference's own scores and
the criterion that rejected them there. Navigation success per k is measured on the model of one
combination (the first k trials).
"""

from __future__ import annotations

import collections
import itertools
import warnings
from collections.abc import Callable
from dataclasses import replace
from typing import Any

import numpy as np

from commands.experiments.workspace import Workspace
from ima.errors import ImaError
from sequencer.learn.pipeline import LearnConfig, LearnResult, learn
from sequencer.learn.select import SelectionConfig, correlation_of, salient_mask
from sequencer.learn.selection_errors import SubsetErrorRates, subset_error_rates
from sequencer.learn.trial import Trial

WORLD, ROUTE = "fgh3", "route1"
THESIS = {2: (0.21, 0.11), 3: (0.18, 0.092), 4: (0.054, 0.043)}
Item = tuple[int, str]


def salient_items(result: LearnResult) -> set[Item]:
    return {(k, n) for k, names in result.selection.salient.items() for n in names}


def consistent_items(result: LearnResult) -> set[Item]:
    """Consistency alone (CI / |W| under its threshold), the thesis's criterion for its table."""
    cfg = result.config.selection
    out: set[Item] = set()
    for bs in result.scores.boundaries:
        with np.errstate(invalid="ignore"):
            ok = np.isfinite(bs.ci_per_width) & (bs.ci_per_width < cfg.ci_threshold)
        out.update((bs.k, n) for n, m in zip(result.scores.names, ok, strict=True) if m)
    return out


def small_sample_factor(m: int) -> float:
    """sqrt(M / (M - 1)): the mean |deviation| (and RMS) about the sample mean of M draws is
    this much smaller than about the true mean (exactly so for the mean |deviation| of a
    normal scatter)."""
    return float(np.sqrt(m / (m - 1))) if m > 1 else float("inf")


def corrected_items(result: LearnResult) -> set[Item]:
    """The whole selection with CI and separation corrected for the number of trials."""
    cfg = result.config.selection
    out: set[Item] = set()
    for bs in result.scores.boundaries:
        c = small_sample_factor(int(bs.rho_trials.shape[0]))
        fixed = replace(bs, ci_per_width=bs.ci_per_width * c, separation=bs.separation / c)
        mask = salient_mask(fixed, cfg)
        out.update((bs.k, n) for n, m in zip(result.scores.names, mask, strict=True) if m)
    return out


RANKED, THESIS_CRITERION = "ranked", "thesis"
#: label -> (the selection criterion learned with, what is read off the result)
CRITERIA: dict[str, tuple[str, Callable[[LearnResult], set[Item]]]] = {
    "selection": (RANKED, salient_items),
    "thesis selection": (THESIS_CRITERION, salient_items),
    "consistency": (THESIS_CRITERION, consistent_items),
    "corrected for M": (THESIS_CRITERION, corrected_items),
}


class Learner:
    """``learn`` on a list of trials with one selection criterion, memoised on the trial
    objects (recordings of different folders share names), so every criterion and design
    reuses one run per combination."""

    def __init__(self, criterion: str = RANKED) -> None:
        self.cache: dict[tuple[int, ...], LearnResult | None] = {}
        self.failed: list[str] = []
        self.config = LearnConfig(selection=SelectionConfig(criterion=criterion))

    def __call__(self, trials: list[Trial]) -> LearnResult | None:
        key = tuple(id(t) for t in trials)
        if key not in self.cache:
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    self.cache[key] = learn(trials, self.config)
            except ImaError as err:
                self.failed.append(f"{', '.join(t.name for t in trials)}: {err}")
                self.cache[key] = None
        return self.cache[key]


def selector(
    learner: Learner, criterion: Callable[[LearnResult], set[Item]], pool: set[Item]
) -> Callable[[list[Trial]], set[Item]]:
    def select(trials: list[Trial]) -> set[Item]:
        result = learner(trials)
        return set() if result is None else criterion(result) & pool

    return select


def salient_counts(result: LearnResult) -> dict[int, int]:
    """How many features are salient at each boundary."""
    return {k: len(v) for k, v in sorted(result.selection.salient.items())}


def why_rejected(ref: LearnResult, item: Item) -> str:
    """The reference's scores of ``item`` and the criteria it failed there (for the ranked
    criterion also its strength, and whether it was ranked out of the few kept)."""
    cfg = ref.config.selection
    bs = next(b for b in ref.scores.boundaries if b.k == item[0])
    j = ref.scores.names.index(item[1])
    ci = float(bs.ci_per_width[j])
    rho = float(correlation_of(bs, cfg)[j])
    trho = float(np.median(np.abs(bs.rho_trials[:, j])))
    sep = float(bs.separation[j])
    strength = float(bs.strength[j])
    ranked = cfg.criterion == RANKED
    weak = ranked and strength < cfg.min_strength
    failed = [
        name
        for name, bad in (
            (f"CI/|W| {ci:.3f} >= {cfg.ci_threshold}", not ci < cfg.ci_threshold),
            (f"rho {rho:.2f} < {cfg.rho_threshold}", rho < cfg.rho_threshold),
            (f"trial rho {trho:.2f} < {cfg.trial_rho}", cfg.trial_rho > 0 and trho < cfg.trial_rho),
            (f"separation {sep:.2f} < {cfg.min_separation}", sep < cfg.min_separation),
            (f"strength {strength:.2f} < {cfg.min_strength}", weak),
        )
        if bad
    ]
    if ranked and not failed and item[1] not in ref.selection.salient.get(item[0], []):
        failed.append(f"ranked below the {cfg.max_salient} kept")
    return "; ".join(failed) or "passes every criterion"


def type_i_items(
    table: SubsetErrorRates,
    trials: list[Trial],
    select: Callable[[list[Trial]], set[Item]],
    reference: set[Item],
) -> collections.Counter[Item]:
    """How many of the size's combinations kept each item the reference judged random."""
    counts: collections.Counter[Item] = collections.Counter()
    for combo in table.combinations:
        counts.update(select([trials[i] for i in combo]) - reference)
    return counts


def rate(r: SubsetErrorRates) -> str:
    return f"{100 * r.type_i:.1f}% / {100 * r.type_ii:.1f}%"


def run(ws: Workspace) -> dict[str, Any]:
    n_ref, n_set = ws.n(20, 4), ws.n(7, 3)
    sizes = tuple(range(2, n_set + 1))
    reference = ws.trials(WORLD, ROUTE, n_ref, seed=100)
    teach_set = ws.trials(WORLD, ROUTE, n_set, seed=0)
    learners = {c: Learner(c) for c in (RANKED, THESIS_CRITERION)}
    learner = learners[RANKED]
    ws.say(f"trial count: reference from {n_ref} trials")
    ref, ref_thesis = learner(reference), learners[THESIS_CRITERION](reference)
    if ref is None or ref_thesis is None:
        failed = [f for lr in learners.values() for f in lr.failed]
        raise ImaError("the reference trials could not be learned", hint="; ".join(failed))
    pool = set(itertools.product(range(1, len(ref.alignment.labels)), ref.names))
    limit = 2 if ws.quick else None
    tables: dict[tuple[str, str], dict[int, SubsetErrorRates]] = {}
    for design, ref_trials in (("disjoint", reference), ("nested", teach_set)):
        for label, (which, criterion) in CRITERIA.items():
            ws.say(f"trial count: {design}, {label}, every combination of k = 2..{sizes[-1]}")
            tables[(design, label)] = subset_error_rates(
                teach_set,
                ref_trials,
                select=selector(learners[which], criterion, pool),
                candidates=pool,
                sizes=[k for k in sizes if design == "disjoint" or k < n_set],
                max_combinations=limit,
                seed=0,
            )
    nav = {}
    for k in sizes:
        model = ws.learn("tc_first" + str(k), teach_set[:k])
        r = ws.evaluate(model.fsm, WORLD, ROUTE, ws.n(5, 1), seed=0)
        nav[k] = (r.successes, len(r.trials))
    rows = []
    for k in sizes:
        thesis = THESIS.get(k)
        for design in ("disjoint", "nested"):
            if k not in tables[(design, "selection")]:
                continue
            cells = "; ".join(f"{label} {rate(tables[(design, label)][k])}" for label in CRITERIA)
            n = tables[(design, "selection")][k].n
            if design == "disjoint":
                cells += f"; navigation {nav[k][0]}/{nav[k][1]}"
            rows.append(
                [
                    f"{k} trials, {design} ({n} comb.)",
                    f"{100 * thesis[0]:.1f}% / {100 * thesis[1]:.1f}%" if thesis else "-",
                    cells,
                ]
            )
    three = tables[("disjoint", "selection")].get(3)
    met = bool(three and three.type_i <= 0.05 and three.type_ii <= 0.05)
    ref_items = salient_items(ref) & pool
    notes = [
        "cells: type-I / type-II rate (mean over the combinations of k of the teach set); "
        "disjoint: against the 20-trial reference; nested: against the 7 teach trials' own "
        "selection (the thesis's design, with 7 for its 5)",
        f"reference: {n_ref} trials, {len(ref_items)} salient of {len(pool)} (boundary, "
        f"feature) pairs by the selection ({salient_counts(ref)} per boundary), "
        f"{len(salient_items(ref_thesis) & pool)} by the thesis's selection, "
        f"{len(consistent_items(ref_thesis) & pool)} by consistency, "
        f"{len(corrected_items(ref_thesis) & pool)} corrected for M; so the type-I "
        f"rate's denominator is {len(pool) - len(ref_items)} pairs, one pair ~"
        f"{100 / max(1, len(pool) - len(ref_items)):.1f}%",
    ]
    if three is not None:
        gap_i, gap_ii = 100 * (three.type_i - 0.05), 100 * (three.type_ii - 0.05)
        notes.append(
            f"goal (3 trials, whole selection, disjoint, both <= 5%): "
            f"{'met' if met else 'missed'}; type I {gap_i:+.1f} points, "
            f"type II {gap_ii:+.1f} points from 5%"
        )
        select = selector(learner, salient_items, pool)
        counts = type_i_items(three, teach_set, select, ref_items)
        cfg = ref.config.selection
        rho = {
            (bs.k, n): float(r)
            for bs in ref.scores.boundaries
            for n, r in zip(ref.scores.names, correlation_of(bs, cfg), strict=True)
        }
        total = sum(counts.values())
        correlated = sum(m for item, m in counts.items() if rho[item] >= cfg.rho_threshold)
        notes.append(
            f"of the {total} type-I (combination, pair) errors of 3 trials, {correlated} are "
            f"pairs whose reference correlation is >= {cfg.rho_threshold}: signals that change "
            "with the motor at the boundary, rejected by the reference on a threshold "
            "margin, not random ones"
        )
        for item, m in counts.most_common(8):
            notes.append(
                f"3 trials keep B{item[0]} {item[1]} in {m}/{three.n} combinations; the "
                f"reference rejects it by {why_rejected(ref, item)}"
            )
    notes.extend(f"not learned: {f}" for lr in learners.values() for f in lr.failed)
    return {
        "title": "Number of teach trials: selection errors against a 20-trial reference",
        "rows": rows,
        "figures": [],
        "notes": notes,
        "summary": {
            "reference_trials": n_ref,
            "pool": len(pool),
            "reference_salient": len(ref_items),
            "reference_salient_per_boundary": salient_counts(ref),
            "reference_salient_thesis": len(salient_items(ref_thesis) & pool),
            "three_trials": None
            if three is None
            else {"type_i": three.type_i, "type_ii": three.type_ii},
            "rates": {
                f"{design} {label}": {str(k): v.as_dict() | {"rates": None} for k, v in t.items()}
                for (design, label), t in tables.items()
            },
            "navigation": {str(k): {"successes": a, "trials": b} for k, (a, b) in nav.items()},
            "goal": "3 trials: type I and type II <= 5% (the selection, disjoint reference)",
            "goal_met": met if not ws.quick else None,
        },
    }
