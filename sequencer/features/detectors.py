"""The guard detector: when has a precursor happened? One implementation for learning and runtime.

A :class:`DetectorSpec` is data (it goes into the FSM file); a :class:`Detector` runs it, one sample
at a time, exactly as the live sequencer will:

* ``smoothing``: the moving average of the last ``smoothing`` values (for ``change``, of the
  wrapped differences from the entry value, so circular features never average across the wrap);
* ``level`` form: the smoothed value crosses ``level`` in ``direction``; ``change`` form: the
  smoothed change since :meth:`Detector.reset` crosses ``level``;
* hysteresis: once across, the detector only falls back when the value retreats past ``level``
  by the hysteresis band, ``min(tolerance, |after - before| / 4)``, so noise on the level does
  not restart it;
* ``confirm``: it fires after that many consecutive samples across;
* arming (``level`` form): a crossing counts only once the smoothed value has been on the
  ``before`` side, past the hysteresis band; a detector reset on the ``after`` side must first see
  the ``before`` side. "Crosses in the learned direction" is a transition, not a state: a robot
  put down with a heading error sees its range ahead already short (the beams hit a side wall)
  and would fire at once without it.

For circular features "across" means the wrapped difference from the level has the sign of the
direction. :func:`fit_detector` learns a spec from the training trials at one boundary.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ima.geometry import circular_mean, wrap

FORMS = ("level", "change")
CHANGE_MARGIN = 1.25  # "change" must separate this much better than "level" to be kept
DIRECTIONS = ("rising", "falling")


@dataclass(frozen=True)
class DetectorSpec:
    feature: str
    form: str
    level: float
    direction: str
    before: float
    after: float
    tolerance: float
    smoothing: int = 3
    confirm: int = 2
    weight: float = 1.0
    period: float | None = None

    @property
    def hysteresis(self) -> float:
        return min(self.tolerance, abs(self.after - self.before) / 4)


def _wrapped(d: Any, period: float | None) -> Any:
    return d if period is None else wrap(d, period)


class Detector:
    """A stateful detector for one spec; :meth:`update` returns True once it has fired."""

    def __init__(self, spec: DetectorSpec) -> None:
        self.spec = spec
        self._sign = 1.0 if spec.direction == "rising" else -1.0
        self.reset()

    def reset(self, entry_value: float | None = None) -> None:
        """Start over, as when the state is entered; ``change`` measures from ``entry_value``
        (the first value it sees when None)."""
        self._entry = entry_value
        self._buf: deque[float] = deque(maxlen=max(1, self.spec.smoothing))
        self._across = False
        self._armed = self.spec.form != "level"
        self._count = 0
        self.fired = False
        self.value: float | None = None

    @property
    def armed(self) -> bool:
        """Whether it has seen the ``before`` side (a level guard must, before it can fire)."""
        return self._armed

    def _value(self, x: float) -> float:
        s = self.spec
        if s.form == "change":
            if self._entry is None:
                self._entry = x
            return _wrapped(x - self._entry, s.period)
        return x

    def update(self, value: float) -> bool:
        s = self.spec
        if not np.isfinite(value):
            self._count = 0
            return self.fired
        v = self._value(float(value))
        if s.form == "level" and s.period is not None and self._buf:
            v = self._buf[-1] + _wrapped(v - self._buf[-1], s.period)  # keep the buffer unwrapped
        self._buf.append(v)
        smoothed = sum(self._buf) / len(self._buf)
        self.value = smoothed
        d = self._sign * (
            _wrapped(smoothed - s.level, s.period) if s.form == "level" else smoothed - s.level
        )
        if not self._armed:
            self._armed = d < -s.hysteresis
            if not self._armed:
                return self.fired
        if not self._across and d >= 0:
            self._across = True
        elif self._across and d < -s.hysteresis:
            self._across = False
        self._count = self._count + 1 if self._across else 0
        if self._count >= max(1, s.confirm):
            self.fired = True
        return self.fired


def first_fire(spec: DetectorSpec, values: np.ndarray, entry: float | None = None) -> int | None:
    """Index of the first sample at which a fresh detector fires over ``values``, or None."""
    det = Detector(spec)
    det.reset(entry)
    for i, x in enumerate(np.asarray(values, dtype=np.float64)):
        if det.update(float(x)):
            return i
    return None


def _form_values(
    form: str, series: Sequence[np.ndarray], entries: Sequence[float], period: float | None
) -> list[np.ndarray]:
    if form == "level":
        return [np.asarray(s, dtype=float) for s in series]
    out = []
    for s, e in zip(series, entries, strict=True):
        d = np.asarray(s, dtype=float) - e
        out.append(_wrapped(d, period))
    return out


def _side(values: np.ndarray, period: float | None) -> float:
    if period is None:
        return float(np.median(values))
    return float(wrap(circular_mean(values, period), period))


def fit_detector(
    feature: str,
    pre: Sequence[np.ndarray],
    post: Sequence[np.ndarray],
    entries: Sequence[float],
    period: float | None = None,
    smoothing: int = 3,
    confirm: int = 2,
    weight: float = 1.0,
    forms: Sequence[str] = FORMS,
) -> tuple[DetectorSpec, float]:
    """Fit a spec from each trial's samples just before the window (``pre``) and just after the
    boundary (``post``), and the feature's value at the episode's start (``entries``).

    Both forms are tried; the kept one separates before from after best across trials: the score
    is ``|after - before| / (spread + tiny)``, the spread the pooled standard deviation of the
    trials' before and after values. ``level`` is kept unless ``change`` scores ``CHANGE_MARGIN``
    times better: a level needs no entry value, so it survives a start in the middle of a state.
    ``forms`` limits the choice: a relative feature (odometry, integrated DMU) is fitted only as
    ``change``, since its absolute value depends on where the robot was switched on.
    The level sits midway between the worst-case trials (the
    largest ``before`` and smallest ``after`` when rising), the midpoint of the means when the
    trials overlap. Returns the spec and its separation score.
    """
    best: tuple[float, DetectorSpec] | None = None
    for form in forms:
        b = np.array([_side(v, period) for v in _form_values(form, pre, entries, period)])
        a = np.array([_side(v, period) for v in _form_values(form, post, entries, period)])
        if form == "level" and period is not None:
            a = b + (((a - b) + period / 2) % period - period / 2)
        before, after = float(b.mean()), float(a.mean())
        rising = after >= before
        spread = float(np.sqrt((b.var() + a.var()) / 2))
        sep = abs(after - before) / (spread + 1e-12 * max(1.0, abs(after - before)))
        inner_b = b.max() if rising else b.min()
        inner_a = a.min() if rising else a.max()
        overlap = (inner_a - inner_b) * (1 if rising else -1) <= 0
        level = (before + after) / 2 if overlap else float(inner_b + inner_a) / 2
        if period is not None and form == "level":
            delta = after - before
            level, before = level % period, before % period
            after = before + delta
        spec = DetectorSpec(
            feature,
            form,
            float(level),
            "rising" if rising else "falling",
            float(before),
            float(after),
            max(spread, 1e-9),
            int(smoothing),
            int(confirm),
            float(weight),
            period,
        )
        if best is None or sep > best[0] * CHANGE_MARGIN:
            best = (sep, spec)
    assert best is not None
    return best[1], best[0]
