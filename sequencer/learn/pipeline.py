"""``learn``: trials in, chain out, every step of METHOD.md composed (each callable on its own).

Checks before any work: at least two trials, one route (trials whose metadata name different
routes are an error), every signal a requested feature needs present. A candidate whose signal
is missing in some trials, or holds NaN / infinite values, is left out with an
:class:`~ima.errors.ImaWarning` naming it, the trials and why; so is a trial that cannot be
aligned to the consensus episodes.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ima.errors import ImaError, ImaWarning
from sequencer.features.candidates import (
    FRAMES,
    Candidate,
    FeatureParams,
    SensorLayout,
    candidates,
    compute_features,
    lookup,
    period_of,
)
from sequencer.learn.align import Alignment, align
from sequencer.learn.chain import Chain, build_chain
from sequencer.learn.exemplar import Exemplar, exemplar
from sequencer.learn.normalise import Normalised, normalise
from sequencer.learn.scoring import Scores, score
from sequencer.learn.segment import Segmentation, segment
from sequencer.learn.select import Selection, SelectionConfig, select
from sequencer.learn.trial import Trial, odometer

Progress = Callable[[str, float], None]


@dataclass(frozen=True)
class LearnConfig:
    """Every parameter of the pipeline, with the defaults METHOD.md settles on."""

    segment: str = "threshold"
    segment_params: dict[str, Any] = field(default_factory=dict)
    motor: str = "teleop"
    min_stop: float = 2.0
    spurious_fraction: float = 0.34
    resample: str = "linear"
    window: int = 10
    max_lag: int | None = None
    norm: str = "max"
    features: tuple[str, ...] | None = None
    feature_params: FeatureParams = field(default_factory=FeatureParams)
    selection: SelectionConfig = field(default_factory=SelectionConfig)
    smoothing: int = 3
    confirm: int = 2
    vote: float = 0.5


@dataclass
class LearnResult:
    trials: dict[str, Trial]
    features: dict[str, np.ndarray]  # trial -> (T, F) in ``names`` order
    names: list[str]
    segmentations: dict[str, Segmentation]
    alignment: Alignment
    normalised: Normalised
    exemplar: Exemplar
    scores: Scores
    selection: Selection
    chain: Chain
    config: LearnConfig
    notes: list[str] = field(default_factory=list)


def _warn(notes: list[str], text: str) -> None:
    notes.append(text)
    warnings.warn(text, ImaWarning, stacklevel=3)


def check_trials(trials: Sequence[Trial]) -> None:
    if len(trials) < 2:
        raise ImaError(
            f"{len(trials)} trial(s) given; learning needs at least two",
            hint="teleoperate the route again and record each run",
        )
    names = [t.name for t in trials]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        raise ImaError(f"trial names repeat: {', '.join(dup)}", hint="each trial needs its name")
    routes = {t.route for t in trials if t.route is not None}
    if len(routes) > 1:
        by = ", ".join(f"{t.name}: {t.route}" for t in trials)
        raise ImaError(
            f"trials of different routes ({by})", hint="learn each route from its own trials"
        )
    taus = {round(t.tau, 9) for t in trials}
    if len(taus) > 1:
        raise ImaError(
            f"trials have different sample periods {sorted(taus)}",
            hint="load them on one time base",
        )


def feature_tables(trials: Sequence[Trial], config: LearnConfig, notes: list[str]):
    """Per-trial (T, F) feature matrices over the candidates every trial can give; which
    candidates a trial has comes from its robot's sensors (its ``sensor_layout``)."""
    layouts = {t.name: trial_layout(t) for t in trials}
    if config.features is not None:
        wanted = list(config.features)
        for t in trials:
            for n in wanted:
                c = lookup(n)
                if c is None:
                    raise ImaError(f"unknown candidate feature '{n}'", key="features")
                for s in c.needs:
                    has = t.frames is not None if s == FRAMES else s in t.signals
                    if not has:
                        raise ImaError(
                            f"trial '{t.name}' lacks '{s}', which feature '{n}' needs",
                            key=n,
                            hint="record it or drop the feature",
                        )
    else:
        wanted = []
        left_out: dict[tuple[str, tuple[str, ...]], list[str]] = {}
        union: dict[str, Candidate] = {}
        for t in trials:
            union.update(candidates(layouts[t.name]))
        for n, c in union.items():
            ok = True
            for s in c.needs:
                lacking = tuple(
                    t.name
                    for t in trials
                    if not (t.frames is not None if s == FRAMES else s in t.signals)
                    or not c.on(layouts[t.name])
                )
                if lacking:
                    ok = False
                    if len(lacking) < len(trials):
                        left_out.setdefault((s, lacking), []).append(n)
            if ok:
                wanted.append(n)
        for (s, lacking), feats in left_out.items():
            _warn(
                notes,
                f"signal '{s}' missing in trial(s) {', '.join(lacking)}: "
                f"{', '.join(feats)} left out",
            )
    tables = {
        t.name: compute_features(
            t.signals, t.frames, wanted, config.feature_params, layouts[t.name]
        )
        for t in trials
    }
    bad: dict[str, list[str]] = {}
    for tname, tab in tables.items():
        for n in wanted:
            if not np.all(np.isfinite(tab[n])):
                bad.setdefault(n, []).append(tname)
    for n, ts in bad.items():
        if config.features is not None:
            raise ImaError(
                f"feature '{n}' has NaN or infinite values in {', '.join(ts)}",
                key=n,
                hint="repair the recording or leave the feature out",
            )
        _warn(notes, f"feature '{n}' left out: NaN or infinite values in trial(s) {', '.join(ts)}")
    names = [n for n in wanted if n not in bad]
    if not names:
        raise ImaError(
            "no candidate feature can be computed from these trials",
            hint="the trials need at least one sensor signal besides 'cmd'",
        )
    mats = {t: tab.matrix(names) for t, tab in tables.items()}
    circular = {n: period_of(n) for n in names}
    periods = np.array([np.nan if circular[n] is None else circular[n] for n in names])
    return mats, names, periods


def motor_signals(trials: Sequence[Trial], wanted: str, notes: list[str]) -> dict[str, str]:
    """Per trial, the motor signal learned from: ``wanted`` where the trial has it, else
    ``cmd`` (noted). All trials of one route use one signal when they can."""
    if wanted not in ("teleop", "cmd"):
        raise ImaError(f"unknown motor signal '{wanted}'", key="motor", hint="use teleop or cmd")
    lacking = [t.name for t in trials if wanted not in t.signals]
    if lacking and wanted != "cmd":
        if len(lacking) < len(trials):
            _warn(notes, f"'{wanted}' missing in trial(s) {', '.join(lacking)}: all cut at 'cmd'")
        return {t.name: "cmd" for t in trials}
    return {t.name: wanted for t in trials}


def trial_layout(trial: Trial) -> SensorLayout:
    """The sensors of the robot that recorded ``trial`` (its metadata's ``sensor_layout``, as
    the dataset loader reads it off the robot's description), else read off its signals."""
    layout = trial.metadata.get("sensor_layout")
    if isinstance(layout, SensorLayout):
        return layout
    return SensorLayout.infer(trial.signals, trial.frames is not None)


def learn(
    trials: Sequence[Trial], config: LearnConfig | None = None, progress: Progress | None = None
) -> LearnResult:
    """The whole offline data association: segment ... chain (METHOD.md steps 1-10)."""
    config = config or LearnConfig()
    say = progress or (lambda step, frac: None)
    check_trials(trials)
    notes: list[str] = []
    by_name = {t.name: t for t in trials}
    say("features", 0.0)
    mats, names, periods = feature_tables(trials, config, notes)
    say("segment", 0.3)
    motors = motor_signals(trials, config.motor, notes)
    segs = {
        t.name: segment(t, config.segment, motors[t.name], **config.segment_params) for t in trials
    }
    say("align", 0.4)
    short = {t.name: round(config.min_stop / t.tau) for t in trials}
    alignment = align(segs, config.spurious_fraction, short)
    for t, why in alignment.excluded.items():
        _warn(notes, f"trial '{t}' excluded: {why}")
    for t, what in alignment.merged.items():
        notes.append(f"trial '{t}': {'; '.join(what)}")
    kept = alignment.episodes
    say("normalise", 0.5)
    norm = normalise(
        {t: mats[t] for t in kept},
        {t: np.asarray(by_name[t].signals[motors[t]], dtype=float) for t in kept},
        kept,
        names,
        periods,
        alignment.labels,
        config.resample,
    )
    ex = exemplar(norm)
    say("score", 0.6)
    scores = score(ex, config.window, config.max_lag, config.norm)
    say("select", 0.8)
    selection = select(
        scores,
        {t: mats[t] for t in kept},
        kept,
        config.selection,
        config.smoothing,
        config.confirm,
        {t: odometer(by_name[t]) for t in kept},
    )
    chain = build_chain(
        {t: by_name[t] for t in kept}, kept, ex, selection, config.vote, {t: mats[t] for t in kept}
    )
    say("done", 1.0)
    return LearnResult(
        by_name, mats, names, segs, alignment, norm, ex, scores, selection, chain, config, notes
    )
