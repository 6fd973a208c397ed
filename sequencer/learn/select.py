"""Which features are salient, which precursors are triggers (METHOD.md steps 8-9).

Salient at boundary k: the consistency index per sample of the window (CI / |W_k|, or VI / |W_k|
with ``index="vi"``) below its threshold, max |rho| at or above ``rho_threshold``, and (not in the
thesis, disabled with 0) the change across the boundary at least ``min_separation`` times the
trials' scatter. Defaults: CI 0.2 per sample is the thesis's threshold of 2 over a 10-sample
window; VI 0.25 allows for L2 >= L1; rho 0.75 is what a clean step gives against a motor step a
few samples away, while noise over ten samples rarely reaches it; separation 1.0.

Also (not in the thesis; 0 disables it) the median over the trials of each trial's own max |rho|
at least ``trial_rho`` (0.5): the exemplar is a mean, and one trial whose hue band lights up
under evening light while the others read zero gives the mean a clean step that no other trial
shows. A change most trials do not show is that trial's, not the route's.

Role from the lag z*: precursor when z* < 0, response when z* > 0. z* = 0 (the same sample) is a
response unless ``simultaneous_is_precursor``: what changes within the very sample of the motor
change is most often its consequence (measured speed, heading rate), and a guard must precede
the change it triggers. Triggers are the salient precursors that are unique; with
``uniqueness=False`` (the thesis as written, for the uniqueness experiment) every salient
precursor is a trigger, unique or not.

With ``approach`` (not in the thesis; on by default), a salient feature whose lag makes it a
response, and which is not relative, is also fitted on its approach to the boundary alone (see
:func:`~sequencer.learn.uniqueness.check`); if that detector is unique and separates by at least
``approach_separation`` it becomes a precursor too (listed in ``Selection.approach``). At 3 Hz
and a careful operator's 0.25 m/s a side corridor or the wall ahead changes slowly against a
motor step, so the lagged correlation over ten samples is won by the fast change the turn
itself causes; the approach is what the robot can see *before* it turns. Its span is at least
``approach_distance`` (0.5 m) of path in each trial (given the trials' odometers), ten samples
otherwise: a slow robot's ten samples are too short a stretch for what it sees to change.

A trigger's weight in its boundary's vote is the consistency of its detector across trials, the
separation of :func:`~sequencer.features.detectors.fit_detector` (scale-free, unlike CI, whose norm
makes a position far from the origin look very consistent), capped at ``MAX_WEIGHT``.

Two criteria (``criterion``). ``thesis`` is the above as it stands, for the reproduction: at a
90-degree turn nearly every feature changes with the motor, so about 35 of 40 candidates pass
at each of fgh3 route 1's boundaries. ``ranked`` (the default, not in the thesis) keeps a small
set, best first, of features that change *a lot*:

* an event feature must also have a ``strength`` (:mod:`sequencer.learn.scoring`: its change
  across the event as a share of its range along the route, per trial, the median) of at least
  ``min_strength``: per trial and by the median, this does not drift with the number of trials
  as the exemplar's sharpness and the scatter terms do, so few trials select what many do;
* a precursor's detector must move by ``guard_change`` or more of the feature's range over the
  training trials (2nd to 98th percentile; a quarter turn for a heading), ``|after - before|``:
  a guard that fires when the range ahead drops from 8.0 to 7.4 m fires on a box as well. A
  boundary where no unique precursor moves that much keeps the clearest one that moves at all
  (best robust separation): under the distance prior a weak guard can only fire near the place,
  and without one the boundary has only the distance;
* the approach (above) is looked for in every consistent candidate (CI under its threshold in
  W_k), not only the salient responses: what the robot sees *before* it turns often does not
  correlate with the turn over ten samples at all, and it is what the trigger needs. Such a
  feature is salient by its approach, its rank its detector's change;
* the DMU's velocities, accelerations and rates (:data:`SELF_MOTION`) are the robot's own
  motion, and a relative position (odometry or DMU x, y) changed since the state began is
  the distance travelled in disguise: salient as responses, never triggers. A relative
  heading is a trigger as a change since the state began ("it has turned by the learned
  angle"), by its approach too;
* at most ``max_salient`` per boundary, by strength (an approach by its detector's share of
  the range); the triggers are the unique precursors among them, the largest change first, at
  most ``max_guards``.

The end of the route is learned the same way (``end``): the final episode's stop is an event
like the others, and the approaches of the candidates to it (unique within the final episode,
separating by ``approach_separation``, changing by ``guard_change``) are its precursors, at
most ``max_guards``; the chain makes them the FSM's end guards (distance stays the fallback).
The approach to the end is looked at over ``end_span`` samples (20, twice the window): an
operator creeps up to the target, so ten samples before the stop the robot is already past
what announced it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from ima.errors import ImaError
from sequencer.features.candidates import SELF_MOTION, is_candidate, is_relative
from sequencer.learn.scoring import QUARTER_TURN, BoundaryScores, Scores
from sequencer.learn.uniqueness import UniquenessResult, approach_spans, check

PRECURSOR, RESPONSE = "precursor", "response"
MAX_WEIGHT = 100.0  # a guard's raw weight: its separation, capped (zero spread gives infinity)
CRITERIA = ("ranked", "thesis")


@dataclass(frozen=True)
class SelectionConfig:
    index: str = "ci"
    ci_threshold: float = 0.2
    vi_threshold: float = 0.25
    rho_threshold: float = 0.75
    min_separation: float = 1.0
    simultaneous_is_precursor: bool = False
    correlation: str = "exemplar"
    trial_rho: float = 0.75
    approach: bool = True
    approach_separation: float = 3.0
    approach_distance: float = 0.5
    uniqueness: bool = True
    criterion: str = "ranked"
    min_strength: float = 0.4
    guard_change: float = 0.2
    max_salient: int = 8
    max_guards: int = 8
    end: bool = True
    max_false: float = 0.1
    end_span: int = 20

    def __post_init__(self) -> None:
        if self.criterion not in CRITERIA:
            raise ImaError(
                f"unknown selection criterion '{self.criterion}'",
                key="criterion",
                hint=f"use {' or '.join(CRITERIA)}",
            )
        if self.max_salient < 1 or self.max_guards < 1:
            raise ImaError("max_salient and max_guards must be at least 1", key="max_salient")
        if self.index not in ("ci", "vi"):
            raise ImaError(
                f"unknown consistency index '{self.index}'", key="index", hint="use 'ci' or 'vi'"
            )
        if self.correlation not in ("exemplar", "trials"):
            raise ImaError(
                f"unknown correlation source '{self.correlation}'",
                key="correlation",
                hint="use 'exemplar' or 'trials'",
            )


@dataclass
class Selection:
    """``salient[k]``: the salient features of boundary k, best first (``rank[(k, f)]`` the
    score they are ranked by); ``end``: the precursors of the route's end."""

    salient: dict[int, list[str]] = field(default_factory=dict)
    roles: dict[tuple[int, str], str] = field(default_factory=dict)
    uniqueness: dict[tuple[int, str], UniquenessResult] = field(default_factory=dict)
    approach: set[tuple[int, str]] = field(default_factory=set)
    require_unique: bool = True
    rank: dict[tuple[int, str], float] = field(default_factory=dict)
    end: list[UniquenessResult] = field(default_factory=list)
    max_guards: int | None = None

    def triggers(self, k: int) -> list[UniquenessResult]:
        """The unique salient precursors of boundary k (all of them without the uniqueness
        criterion), best separated first (at most ``max_guards``)."""
        found = [
            u
            for (kk, f), u in self.uniqueness.items()
            if kk == k and (u.unique or not self.require_unique) and f in self.salient.get(k, [f])
        ]
        if self.rank:  # the ranked criterion: the largest change first, the clearest on ties
            found = sorted(
                found, key=lambda u: (-self.rank.get((k, u.feature), 0.0), -u.separation)
            )
        else:
            found = sorted(found, key=lambda u: -u.separation)
        return found if self.max_guards is None else found[: self.max_guards]


def correlation_of(bs: BoundaryScores, cfg: SelectionConfig) -> np.ndarray:
    if cfg.correlation == "exemplar":
        return np.abs(bs.rho)
    return np.median(np.abs(bs.rho_trials), axis=0)


def salient_mask(bs: BoundaryScores, cfg: SelectionConfig) -> np.ndarray:
    consistency = bs.ci_per_width if cfg.index == "ci" else bs.vi_per_width
    threshold = cfg.ci_threshold if cfg.index == "ci" else cfg.vi_threshold
    with np.errstate(invalid="ignore"):
        ok = (consistency < threshold) & (correlation_of(bs, cfg) >= cfg.rho_threshold)
        if cfg.trial_rho > 0:
            ok &= np.median(np.abs(bs.rho_trials), axis=0) >= cfg.trial_rho
        if cfg.min_separation > 0:
            ok &= bs.separation >= cfg.min_separation
    return np.asarray(ok & np.isfinite(consistency), dtype=bool)


def role(lag: int, cfg: SelectionConfig) -> str:
    if lag < 0 or (lag == 0 and cfg.simultaneous_is_precursor):
        return PRECURSOR
    return RESPONSE


def select(
    scores: Scores,
    raw: Mapping[str, np.ndarray],
    episodes: Mapping[str, Sequence[tuple[int, int]]],
    cfg: SelectionConfig | None = None,
    smoothing: int = 3,
    confirm: int = 2,
    odometers: Mapping[str, np.ndarray] | None = None,
) -> Selection:
    """Salient features per boundary, their roles, and the uniqueness of every precursor.

    ``raw`` maps each trial to its (T, F) feature matrix in ``scores.names`` order;
    ``odometers`` to its distance travelled at each sample (the approach spans at least
    ``approach_distance``; without them, the window alone).
    """
    cfg = cfg or SelectionConfig()
    spans = _spans(scores, episodes, cfg, odometers)
    if cfg.criterion == "thesis":
        return _select_thesis(scores, raw, episodes, cfg, smoothing, confirm, spans)
    return _select_ranked(scores, raw, episodes, cfg, smoothing, confirm, spans)


def _spans(
    scores: Scores,
    episodes: Mapping[str, Sequence[tuple[int, int]]],
    cfg: SelectionConfig,
    odometers: Mapping[str, np.ndarray] | None,
) -> dict[int, dict[str, int]]:
    """Per boundary, each trial's approach span in samples (``approach_distance`` of path)."""
    if odometers is None or cfg.approach_distance <= 0:
        return {}
    return {
        bs.k: approach_spans(odometers, episodes, bs.k, cfg.approach_distance)
        for bs in scores.boundaries
    }


def feature_ranges(raw: Mapping[str, np.ndarray], periods: np.ndarray) -> np.ndarray:
    """(F,): each feature's range over the training trials, 2nd to 98th percentile of every
    sample (a quarter of the period for a circular feature)."""
    allv = np.concatenate([np.asarray(m, dtype=float) for m in raw.values()], axis=0)
    q = np.quantile(allv, [0.02, 0.98], axis=0)
    circ = np.isfinite(periods)
    return np.where(circ, QUARTER_TURN * np.where(circ, periods, 0.0), q[1] - q[0])


def change_share(u: UniquenessResult, scale: float) -> float:
    """How far a detector moves, ``|after - before|``, as a share of the feature's range."""
    return float(abs(u.spec.after - u.spec.before) / max(scale, 1e-12))


def _select_ranked(
    scores: Scores,
    raw: Mapping[str, np.ndarray],
    episodes: Mapping[str, Sequence[tuple[int, int]]],
    cfg: SelectionConfig,
    smoothing: int,
    confirm: int,
    spans: Mapping[int, Mapping[str, int]],
) -> Selection:
    out = Selection(require_unique=cfg.uniqueness, max_guards=cfg.max_guards)
    ranges = feature_ranges(raw, scores.periods)

    def fit(n: str, k: int, approach: bool, lag: int = 0) -> UniquenessResult:
        j = scores.names.index(n)
        p = scores.periods[j]
        relative = is_relative(n) if is_candidate(n) else False
        return check(
            n,
            k,
            {t: m[:, j] for t, m in raw.items()},
            episodes,
            scores.width,
            None if not np.isfinite(p) else float(p),
            smoothing,
            confirm,
            lag=lag,
            relative=relative,
            approach=approach,
            max_false=cfg.max_false,
            spans=spans.get(k) if approach else None,
        )

    def weighted(u: UniquenessResult) -> UniquenessResult:
        return replace(u, spec=replace(u.spec, weight=min(u.robust_separation, MAX_WEIGHT)))

    for bs in scores.boundaries:
        k = bs.k
        with np.errstate(invalid="ignore"):
            event = salient_mask(bs, cfg) & (bs.strength >= cfg.min_strength)
        ranked: dict[str, float] = {}
        weak: list[tuple[str, UniquenessResult, float, bool]] = []  # unique, but moves little
        for j, n in enumerate(scores.names):
            relative = is_relative(n) if is_candidate(n) else False
            if event[j]:
                ranked[n] = float(bs.strength[j])
                out.roles[(k, n)] = role(int(bs.lag[j]), cfg)
                if n in SELF_MOTION or (relative and not np.isfinite(scores.periods[j])):
                    out.roles[(k, n)] = RESPONSE  # own motion, or distance in disguise
                    continue
                if out.roles[(k, n)] == PRECURSOR:
                    u = fit(n, k, approach=False, lag=int(bs.lag[j]))
                    if change_share(u, ranges[j]) >= cfg.guard_change:
                        out.uniqueness[(k, n)] = weighted(u)
                    elif u.unique:
                        weak.append((n, weighted(u), change_share(u, ranges[j]), False))
                    continue
            position = relative and not np.isfinite(scores.periods[j])
            if position or n in SELF_MOTION or not cfg.approach or not scores.scored[j]:
                continue
            u = fit(n, k, approach=True)
            share = change_share(u, ranges[j])
            if not (u.unique and u.robust_separation >= cfg.approach_separation):
                continue
            if share < cfg.guard_change:
                weak.append((n, weighted(u), share, True))
                continue
            out.roles[(k, n)] = PRECURSOR
            out.approach.add((k, n))
            out.uniqueness[(k, n)] = weighted(u)
            ranked[n] = max(ranked.get(n, 0.0), share)
        if weak and not any(kk == k and u.unique for (kk, _), u in out.uniqueness.items()):
            # nothing moves by guard_change: the clearest that moves at all, under the prior
            n, u, share, by_approach = max(weak, key=lambda w: w[1].robust_separation)
            out.roles[(k, n)] = PRECURSOR
            out.uniqueness[(k, n)] = u
            if by_approach:
                out.approach.add((k, n))
            ranked[n] = max(ranked.get(n, 0.0), share)
        guards = {f for (kk, f), u in out.uniqueness.items() if kk == k and u.unique}
        best = sorted(ranked, key=lambda n: (n not in guards, -ranked[n]))[: cfg.max_salient]
        out.salient[k] = best
        for n in best:
            out.rank[(k, n)] = round(ranked[n], 4)
        for key in [key for key in out.uniqueness if key[0] == k and key[1] not in best]:
            del out.uniqueness[key]
            out.approach.discard(key)
        for key in [key for key in out.roles if key[0] == k and key[1] not in best]:
            del out.roles[key]
    if cfg.end:
        out.end = end_precursors(scores, raw, episodes, cfg, ranges, smoothing, confirm)
    return out


def end_precursors(
    scores: Scores,
    raw: Mapping[str, np.ndarray],
    episodes: Mapping[str, Sequence[tuple[int, int]]],
    cfg: SelectionConfig,
    ranges: np.ndarray,
    smoothing: int = 3,
    confirm: int = 2,
) -> list[UniquenessResult]:
    """What announces the route's end: the approach to the final stop of every candidate that
    is not relative, kept when it is unique within the final episode, separates by
    ``approach_separation`` and changes by ``guard_change`` of its range; best separated
    first, at most ``max_guards``, weighted by separation."""
    k = len(next(iter(episodes.values())))  # the end: past the last boundary
    found = []
    for j, n in enumerate(scores.names):
        if not scores.scored[j] or n in SELF_MOTION or (is_candidate(n) and is_relative(n)):
            continue
        p = scores.periods[j]
        u = check(
            n,
            k,
            {t: m[:, j] for t, m in raw.items()},
            episodes,
            cfg.end_span,
            None if not np.isfinite(p) else float(p),
            smoothing,
            confirm,
            approach=True,
            max_false=cfg.max_false,
        )
        if not (u.unique and u.robust_separation >= cfg.approach_separation):
            continue
        if change_share(u, ranges[j]) < cfg.guard_change:
            continue
        weight = min(u.robust_separation, MAX_WEIGHT)
        found.append(replace(u, spec=replace(u.spec, weight=weight)))
    return sorted(found, key=lambda u: -u.spec.weight)[: cfg.max_guards]


def _select_thesis(
    scores: Scores,
    raw: Mapping[str, np.ndarray],
    episodes: Mapping[str, Sequence[tuple[int, int]]],
    cfg: SelectionConfig | None = None,
    smoothing: int = 3,
    confirm: int = 2,
    spans: Mapping[int, Mapping[str, int]] | None = None,
) -> Selection:
    """The thesis's criterion (CI, correlation; with this project's per-trial correlation,
    separation, uniqueness and approach, each switchable)."""
    cfg = cfg or SelectionConfig()
    out = Selection(require_unique=cfg.uniqueness)
    for bs in scores.boundaries:
        mask = salient_mask(bs, cfg)
        names = [n for n, m in zip(scores.names, mask, strict=True) if m]
        out.salient[bs.k] = names
        for n in names:
            j = scores.names.index(n)
            out.roles[(bs.k, n)] = role(int(bs.lag[j]), cfg)
            p = scores.periods[j]
            series = {t: m[:, j] for t, m in raw.items()}
            relative = is_relative(n) if is_candidate(n) else False
            if out.roles[(bs.k, n)] != PRECURSOR:
                if not cfg.approach or relative:
                    continue
                u = check(
                    n,
                    bs.k,
                    series,
                    episodes,
                    scores.width,
                    None if not np.isfinite(p) else float(p),
                    smoothing,
                    confirm,
                    relative=False,
                    approach=True,
                    spans=(spans or {}).get(bs.k),
                )
                if not (u.unique and u.separation >= cfg.approach_separation):
                    continue
                out.roles[(bs.k, n)] = PRECURSOR
                out.approach.add((bs.k, n))
                weight = min(u.separation, MAX_WEIGHT)
                out.uniqueness[(bs.k, n)] = replace(u, spec=replace(u.spec, weight=weight))
                continue
            u = check(
                n,
                bs.k,
                series,
                episodes,
                scores.width,
                None if not np.isfinite(p) else float(p),
                smoothing,
                confirm,
                lag=int(bs.lag[j]),
                relative=relative,
            )
            weight = min(u.separation, MAX_WEIGHT)
            out.uniqueness[(bs.k, n)] = replace(u, spec=replace(u.spec, weight=weight))
    if cfg.end:
        ranges = feature_ranges(raw, scores.periods)
        out.end = end_precursors(scores, raw, episodes, cfg, ranges, smoothing, confirm)
    return out
