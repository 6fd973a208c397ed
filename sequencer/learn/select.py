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
itself causes; the approach is what the robot can see *before* it turns.

A trigger's weight in its boundary's vote is the consistency of its detector across trials, the
separation of :func:`~sequencer.features.detectors.fit_detector` (scale-free, unlike CI, whose norm
makes a position far from the origin look very consistent), capped at ``MAX_WEIGHT``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from ima.errors import ImaError
from sequencer.features.candidates import is_candidate, is_relative
from sequencer.learn.scoring import BoundaryScores, Scores
from sequencer.learn.uniqueness import UniquenessResult, check

PRECURSOR, RESPONSE = "precursor", "response"
MAX_WEIGHT = 100.0  # a guard's raw weight: its separation, capped (zero spread gives infinity)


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
    uniqueness: bool = True

    def __post_init__(self) -> None:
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
    salient: dict[int, list[str]] = field(default_factory=dict)
    roles: dict[tuple[int, str], str] = field(default_factory=dict)
    uniqueness: dict[tuple[int, str], UniquenessResult] = field(default_factory=dict)
    approach: set[tuple[int, str]] = field(default_factory=set)
    require_unique: bool = True

    def triggers(self, k: int) -> list[UniquenessResult]:
        """The unique salient precursors of boundary k (all of them without the uniqueness
        criterion), best separated first."""
        found = [
            u
            for (kk, _), u in self.uniqueness.items()
            if kk == k and (u.unique or not self.require_unique)
        ]
        return sorted(found, key=lambda u: -u.separation)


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
) -> Selection:
    """Salient features per boundary, their roles, and the uniqueness of every precursor.

    ``raw`` maps each trial to its (T, F) feature matrix in ``scores.names`` order.
    """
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
    return out
