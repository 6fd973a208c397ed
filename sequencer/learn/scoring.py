"""Consistency (CI, VI; eqs. 6.11, 6.12) and lagged correlation (eq. 6.13) at every boundary.

All scores are computed for every feature at once on the (M, L, F) normalised array.

* Window W_k: ``width`` samples centred on B_k, i.e. ``[b - width//2, b - width//2 + width)``
  where ``b`` is the first normalised sample of episode k+1, clipped to the sequence.
* ``norm_j``: ``max_t |mean_j(t)|`` over the whole normalised sequence, floored at ``eps``
  (``norm="max"``), or its range ``max - min`` (``norm="range"``). A circular feature's norm is
  half its period, the largest wrapped deviation, so its score does not depend on where zero is.
  A feature whose mean is constantly zero (or, for ``range``, constant) is not scored; its
  reason is recorded.
* Deviations of circular features are wrapped differences from the circular mean.
* ``rho(z) = corr(s(t + z), m(t))`` over t in W_k (s read outside the window where the lag takes
  it), z in [-Z, Z], ``Z = width // 2`` by default; ``m`` is the motor component that changes
  most at B_k (the larger of the relative changes of mean v and mean omega across the boundary).
  z* < 0: the sensor changed first (precursor); z* > 0: it followed (response). Computed on the
  exemplar and on every trial.
* ``separation``: the exemplar's change across its own event, B_k shifted by the feature's lag
  z* (mean of the half-window after ``b + z*`` minus the half-window before it), over the trials'
  scatter about the mean in the window. It is not in the thesis; selection can use it to reject
  a feature that is consistent and, by chance, correlated over a few samples but does not
  actually change at the boundary (a steady sonar reading with noise). Measured at the lag, not
  at B_k: a precursor that steps three samples early (a side corridor opening, then closing
  again as the robot passes it) hardly changes across B_k itself, and measured there it would
  be rejected for being early, which is what makes it a trigger.
* ``strength`` (not in the thesis): how much the feature changes across the event, as a share
  of its range along the route, trial by trial: per trial, the mean over the ``STRENGTH_HALF``
  normalised samples after B_k minus the mean over those before it, divided by that trial's
  range of the feature (its 2nd to 98th percentile over the whole sequence; a quarter turn for
  a heading), and the median of that over the trials, in absolute value. A feature that
  changes with the motor but by a sliver of what it does elsewhere on the route (the range
  ahead dropping from 8.0 to 7.4 m, the edge count moving by a fifth) is correlated and
  consistent, and useless to steer by: one box in the corridor moves it as far. Per trial and
  by the median, it does not depend on how many trials there are, as the exemplar's sharpness
  (averaging blurs a step whose timing varies) and the scatter terms do.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ima.errors import ImaError
from sequencer.learn.exemplar import Exemplar, circular_mean, wrapped_difference

MOTOR_NAMES = ("v", "omega")
STRENGTH_HALF = 8  # normalised samples either side of B_k that the strength compares
QUARTER_TURN = 0.25  # of its period: the range a heading's strength is measured against


@dataclass
class BoundaryScores:
    """Every feature's scores at boundary ``k`` (1-based); arrays are (F,) unless noted."""

    k: int
    index: int
    window: tuple[int, int]
    motor: str
    ci: np.ndarray
    vi: np.ndarray
    ci_per_width: np.ndarray
    vi_per_width: np.ndarray
    rho: np.ndarray
    lag: np.ndarray
    rho_trials: np.ndarray  # (M, F)
    lag_trials: np.ndarray  # (M, F)
    separation: np.ndarray
    strength: np.ndarray


@dataclass
class Scores:
    names: list[str]
    periods: np.ndarray
    norm: np.ndarray
    scored: np.ndarray
    reasons: dict[str, str]
    width: int
    max_lag: int
    boundaries: list[BoundaryScores] = field(default_factory=list)


def norms(mean: np.ndarray, periods: np.ndarray, mode: str = "max", eps: float = 1e-9):
    """(norm (F,), scored (F,) bool, reasons) for the exemplar ``mean`` (L, F)."""
    if mode == "max":
        raw = np.abs(mean).max(axis=0)
        constant = raw <= eps
        why = "its mean is constantly zero"
    elif mode == "range":
        raw = mean.max(axis=0) - mean.min(axis=0)
        constant = raw <= eps
        why = "its mean is constant"
    else:
        raise ImaError(f"unknown norm '{mode}'", key="norm", hint="use 'max' or 'range'")
    circ = np.isfinite(periods)
    norm = np.where(circ, periods / 2, np.maximum(raw, eps))
    scored = circ | ~constant
    return norm, scored, why


def window(b: int, width: int, length: int) -> tuple[int, int]:
    lo = max(0, b - width // 2)
    return lo, min(length, b - width // 2 + width)


def _unwrap_time(x: np.ndarray, periods: np.ndarray) -> np.ndarray:
    """Unwrap circular columns of (..., L, F) along time, for correlation."""
    out = np.array(x, dtype=np.float64, copy=True)
    for p in np.unique(periods[np.isfinite(periods)]):
        cols = periods == p
        out[..., cols] = np.unwrap(x[..., cols], period=p, axis=-2)
    return out


def lagged_correlation(s: np.ndarray, m: np.ndarray, lo: int, hi: int, max_lag: int):
    """rho (..., 2Z+1, F) of s (..., L, F) at t+z against m (..., L) at t, t in [lo, hi)."""
    length = s.shape[-2]
    out = np.zeros((*s.shape[:-2], 2 * max_lag + 1, s.shape[-1]))
    for zi, z in enumerate(range(-max_lag, max_lag + 1)):
        t = np.arange(max(lo, -z), min(hi, length - z))
        if len(t) < 3:
            continue
        a = s[..., t + z, :]
        b = m[..., t][..., None]
        a = a - a.mean(axis=-2, keepdims=True)
        b = b - b.mean(axis=-2, keepdims=True)
        den = np.sqrt((a * a).sum(axis=-2) * (b * b).sum(axis=-2))
        num = (a * b).sum(axis=-2)
        with np.errstate(invalid="ignore", divide="ignore"):
            r = np.where(den > 1e-12 * np.maximum(1.0, np.abs(num)), num / den, 0.0)
        out[..., zi, :] = np.clip(r, -1.0, 1.0)
    return out


def _best_lag(rho: np.ndarray, max_lag: int) -> tuple[np.ndarray, np.ndarray]:
    """Signed rho at max |rho| and its lag, the smallest |z| on ties."""
    lags = np.arange(-max_lag, max_lag + 1)
    order = np.argsort(np.abs(lags), kind="stable")
    r = np.take(rho, order, axis=-2)
    i = np.argmax(np.abs(r) - 1e-9 * np.arange(len(lags))[:, None], axis=-2)
    best = np.take_along_axis(r, i[..., None, :], axis=-2)[..., 0, :]
    return best, lags[order][i]


def changing_motor(motor: np.ndarray, lo: int, b: int, hi: int) -> int:
    """Index (0 = v, 1 = omega) of the motor component that changes most at the boundary."""
    scale = np.maximum(np.abs(motor).max(axis=0), 1e-9)
    change = np.abs(motor[b:hi].mean(axis=0) - motor[lo:b].mean(axis=0)) / scale
    return int(np.argmax(change))


def shifted_step(mean: np.ndarray, b: int, half: int, lags: np.ndarray) -> np.ndarray:
    """Per feature, mean over ``[e, e + half)`` minus mean over ``[e - half, e)``, ``e = b + lag``
    (both halves clipped to the sequence; ``e`` kept at least one sample inside)."""
    length = mean.shape[0]
    out = np.zeros(mean.shape[1])
    for z in np.unique(lags):
        cols = lags == z
        e = int(min(max(b + int(z), 1), length - 1))
        lo, hi = max(0, e - max(1, half)), min(length, e + max(1, half))
        out[cols] = mean[e:hi, cols].mean(axis=0) - mean[lo:e, cols].mean(axis=0)
    return out


def trial_ranges(data: np.ndarray, periods: np.ndarray) -> np.ndarray:
    """(M, F): each trial's range of each feature, 2nd to 98th percentile over the sequence
    (a quarter of its period for a circular feature)."""
    q = np.quantile(data, [0.02, 0.98], axis=1)
    circ = np.isfinite(periods)
    return np.where(circ, QUARTER_TURN * np.where(circ, periods, 0.0), q[1] - q[0])


def strength(
    data: np.ndarray, periods: np.ndarray, b: int, ranges: np.ndarray, half: int = STRENGTH_HALF
) -> np.ndarray:
    """(F,): |median over trials of (mean after B_k - mean before) / the trial's range|."""
    length = data.shape[1]
    b = int(min(max(b, 1), length - 1))
    lo, hi = max(0, b - half), min(length, b + half)
    step = wrapped_difference(_mean(data[:, b:hi], periods), _mean(data[:, lo:b], periods), periods)
    rel = step / np.maximum(ranges, 1e-12)
    return np.abs(np.median(rel, axis=0))


def _mean(x: np.ndarray, periods: np.ndarray) -> np.ndarray:
    """Mean over axis 1 of (M, n, F), circular where the column's period is finite."""
    out = x.mean(axis=1)
    for p in np.unique(periods[np.isfinite(periods)]):
        cols = periods == p
        out[:, cols] = circular_mean(x[:, :, cols], float(p), axis=1)
    return out


def score(
    ex: Exemplar, width: int = 10, max_lag: int | None = None, norm: str = "max", eps: float = 1e-9
) -> Scores:
    """CI, VI, correlation and separation of every feature at every boundary."""
    if width < 2:
        raise ImaError(f"window width {width} is too small", key="window", hint="use >= 2")
    nz = ex.normalised
    z = width // 2 if max_lag is None else int(max_lag)
    periods = nz.periods
    norm_j, scored, why = norms(ex.mean, periods, norm, eps)
    reasons = {n: why for n, ok in zip(nz.names, scored, strict=True) if not ok}
    dev = wrapped_difference(nz.data, ex.mean[None], periods) / norm_j  # (M, L, F)
    mean_u = _unwrap_time(ex.mean, periods)
    data_u = _unwrap_time(nz.data, periods)
    out = Scores(nz.names, periods, norm_j, scored, reasons, width, z)
    length = ex.mean.shape[0]
    ranges = trial_ranges(nz.data, periods)
    for k, b in enumerate(nz.boundaries, 1):
        lo, hi = window(int(b), width, length)
        w = hi - lo
        d = dev[:, lo:hi]
        ci = np.abs(d).mean(axis=0).sum(axis=0)
        rms = np.sqrt((d * d).mean(axis=0))
        vi = rms.sum(axis=0)
        mi = changing_motor(ex.motor, lo, int(b), hi)
        rho_ex, lag_ex = _best_lag(lagged_correlation(mean_u, ex.motor[:, mi], lo, hi, z), z)
        rho_tr, lag_tr = _best_lag(lagged_correlation(data_u, nz.motor[..., mi], lo, hi, z), z)
        step = shifted_step(mean_u, int(b), width // 2, lag_ex)
        scatter = (rms * norm_j).mean(axis=0)
        sep = np.abs(step) / np.maximum(scatter, eps * np.maximum(np.abs(step), 1.0))
        nan = np.where(scored, 1.0, np.nan)
        out.boundaries.append(
            BoundaryScores(
                k=k,
                index=int(b),
                window=(lo, hi),
                motor=MOTOR_NAMES[mi],
                ci=ci * nan,
                vi=vi * nan,
                ci_per_width=ci / w * nan,
                vi_per_width=vi / w * nan,
                rho=rho_ex * nan,
                lag=lag_ex,
                rho_trials=rho_tr * nan,
                lag_trials=lag_tr,
                separation=sep * nan,
                strength=strength(nz.data, periods, int(b), ranges) * nan,
            )
        )
    return out
