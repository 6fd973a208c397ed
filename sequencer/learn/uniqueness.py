"""Is a precursor unique to its boundary? (METHOD.md step 9; the thesis's limitation 4.)

A consistent, correlated feature is useless as a trigger if the same pattern also occurs earlier
(oscillating light). For the precursor of boundary k, a detector is fitted on the training trials
(:func:`~sequencer.features.detectors.fit_detector`) and then run, from the start of episode k, over
the part of the episode that comes before the window W_k, in every trial: it is unique iff it fires
there in none. Running on into the window tells how often it fires where it should (hit rate) and
how late (delay in samples after B_k, negative when early).

Windows here are in the raw samples of each trial (the detector runs at the sample period, as it
will live), centred on the feature's own event ``e = b + lag`` (``lag`` the precursor's z* < 0,
0 by default): the part before the window is ``[start, e - width//2)``; the fit uses ``before``
= ``[e - width, e - width//2)`` and ``after`` = ``[e, e + width//2)``, clipped to the episodes.
Centring on B_k itself would fit a precursor that leads by three samples on values that are
already half changed. A ``relative`` feature is fitted in the ``change`` form only.

``approach=True`` fits a feature on its approach to B_k alone: ``before`` = ``[b - 2 width,
b - width)`` and ``after`` = the last ``APPROACH`` samples before ``b``, nothing after the motor
change, and a fire earlier than ``b - width`` is a false one. The approach looks further back
than the window: at 3 Hz and 0.25 m/s ten samples are 0.8 m, about how far before the turn a
side corridor opens, so the closed side must be looked for before that. What the robot sees
changes with where it is, not with the time, so the span is also held to a distance
(``spans``, from :func:`approach_spans`): a TurtleBot crawling up to its corner at 0.07 m/s
covers a quarter of a metre in ten samples, over which the camera's view of the wall ahead
barely moves, and a level it crosses half a metre short of the turn would count as a false
fire.

``k`` one past the last boundary (the number of episodes) is the route's end: the stop that
ends the final episode is its event, and only its approach can be fitted (nothing is recorded
after the robot stood still).

This is the trigger of a feature whose largest change is a *response* (the range
ahead drops fast once the robot turns) but which also moves, consistently across trials, as
the robot approaches the place of the turn: a level crossing of a function of position, which
fires at the same place however the operator timed the turn. Nothing after the motor change is
used, so the detector cannot depend on the turn it is meant to trigger.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from sequencer.features.detectors import FORMS, DetectorSpec, first_fire, fit_detector

APPROACH = 2  # samples just before B_k that stand for "at the place of the turn"


@dataclass
class UniquenessResult:
    feature: str
    k: int
    spec: DetectorSpec
    separation: float
    unique: bool
    false_fires: list[str] = field(default_factory=list)
    hit_rate: float = 0.0
    delays: list[int | None] = field(default_factory=list)
    robust_separation: float = 0.0


MAD_SD = 1.4826  # the median absolute deviation of a normal scatter times this is its s.d.


def robust_separation(before: Sequence[float], after: Sequence[float]) -> float:
    """``|median(after) - median(before)|`` over the pooled median absolute deviation (as an
    s.d.): the separation of :func:`~sequencer.features.detectors.fit_detector` without
    letting one odd trial (a person in the way, a door left open) set the spread."""
    b, a = np.asarray(before, dtype=float), np.asarray(after, dtype=float)
    dev = np.concatenate([np.abs(b - np.median(b)), np.abs(a - np.median(a))])
    gap = abs(float(np.median(a) - np.median(b)))
    return gap / (MAD_SD * float(np.median(dev)) + 1e-12 * max(1.0, gap))


def check(
    feature: str,
    k: int,
    series: Mapping[str, np.ndarray],
    episodes: Mapping[str, Sequence[tuple[int, int]]],
    width: int = 10,
    period: float | None = None,
    smoothing: int = 3,
    confirm: int = 2,
    weight: float = 1.0,
    lag: int = 0,
    relative: bool = False,
    approach: bool = False,
    max_false: float = 0.0,
    spans: Mapping[str, int] | None = None,
) -> UniquenessResult:
    """Fit the detector of ``feature`` at boundary ``k`` (1-based) and test it in every trial.

    ``series`` maps each trial to the feature's raw (T,) values; ``episodes`` to its aligned
    episodes. It is unique when it fires early in at most ``max_false`` of the trials (a
    share, rounded down: 0, the thesis's future-work item as stated, by default). ``spans``:
    per trial, the approach's width in samples in place of ``width`` (see
    :func:`approach_spans`).
    """
    half = width // 2
    pre, post, entries, where = [], [], [], []
    for name, eps in episodes.items():
        x = np.asarray(series[name], dtype=np.float64)
        if k >= len(eps):  # the end of the route: the final episode's stop
            approach = True
            start, end, bk = eps[-1][0], eps[-1][1], eps[-1][1]
        else:
            start, end, bk = eps[k - 1][0], eps[k][1], eps[k][0]
        if approach:
            w = width if spans is None else max(width, int(spans.get(name, width)))
            e = max(bk - APPROACH, start + 2)
            guard = max(start + 1, bk - w)
            pre.append(x[max(start, min(bk - 2 * w, guard - 1)) : guard])
            post.append(x[e : max(e + 1, bk)])
        else:
            e = min(max(bk + min(0, int(lag)), start + 2), end - 1)
            guard = max(start + 1, e - half)
            pre.append(x[max(start, min(e - width, guard - 1)) : guard])
            post.append(x[e : max(e + 1, min(end, e + half))])
        entries.append(float(x[start]))
        where.append((name, start, guard, bk, min(end, bk + half)))
    forms = ("change",) if relative else FORMS
    spec, sep = fit_detector(feature, pre, post, entries, period, smoothing, confirm, weight, forms)
    false_fires: list[str] = []
    delays: list[int | None] = []
    hits = 0
    for (name, start, guard, b, stop), entry in zip(where, entries, strict=True):
        x = np.asarray(series[name], dtype=np.float64)
        i = first_fire(spec, x[start:stop], entry)
        if i is not None and start + i < guard:
            false_fires.append(name)
            delays.append(start + i - b)
        elif i is not None:
            hits += 1
            delays.append(start + i - b)
        else:
            delays.append(None)
    sides = [
        [_side(v, spec, e) for v, e in zip(part, entries, strict=True)] for part in (pre, post)
    ]
    unique = len(false_fires) <= int(np.floor(max_false * len(where) + 1e-9))
    return UniquenessResult(
        feature,
        k,
        spec,
        sep,
        unique,
        false_fires,
        hits / max(1, len(where)),
        delays,
        robust_separation(*sides),
    )


def approach_spans(
    odometers: Mapping[str, np.ndarray],
    episodes: Mapping[str, Sequence[tuple[int, int]]],
    k: int,
    distance: float,
) -> dict[str, int]:
    """Per trial, how many samples before boundary ``k`` (the final stop when ``k`` is the
    number of episodes) the robot was ``distance`` metres short of it: a span of the approach in
    place rather than in time. 0 where the episode before it never covered that distance (a
    robot standing or turning on the spot has no approach in place; the window in time stays).
    ``odometers``: each trial's distance travelled at each sample
    (:func:`~sequencer.learn.trial.odometer`)."""
    out = {}
    for name, eps in episodes.items():
        d = np.asarray(odometers[name], dtype=float)
        if k >= len(eps):
            start, bk = eps[-1][0], eps[-1][1] - 1
        else:
            start, bk = eps[k - 1][0], eps[k][0]
        short = np.flatnonzero(d[start : bk + 1] <= d[bk] - distance)
        out[name] = int(bk - (start + short[-1])) if len(short) else 0
    return out


def _side(values: np.ndarray, spec: DetectorSpec, entry: float) -> float:
    """One trial's value on one side of the event, in the detector's form (a change from the
    entry; unwrapped against the level for a heading)."""
    v = np.asarray(values, dtype=float)
    if spec.form == "change":
        v = v - entry
    if spec.period is not None:
        v = spec.level + (v - spec.level + spec.period / 2) % spec.period - spec.period / 2
    return float(np.median(v)) if len(v) else float("nan")
