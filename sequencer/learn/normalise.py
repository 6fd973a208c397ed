"""Time-normalise episodes to their mean length (METHOD.md step 3, eq. 6.6).

Every episode k of every trial is resampled to ``L_k = round(mean_i #E_ik)`` samples (halves
round up), each on its own so nothing is interpolated across a boundary. ``linear`` (the
default) maps the first and last sample onto themselves and interpolates between; ``poly`` is
``scipy.signal.resample_poly`` with a Kaiser (beta = 5) window, the construction of MATLAB's
``resample`` that the thesis used, whose FIR ringing at the edges is why it is not the default.
Circular columns are unwrapped along time before and wrapped into ``[0, period)`` after.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from math import gcd

import numpy as np

from ima.errors import ImaError
from ima.geometry import wrap_positive

METHODS = ("linear", "poly")


def mean_lengths(episodes: Mapping[str, Sequence[tuple[int, int]]]) -> tuple[int, ...]:
    """L_k = round(mean over trials of the episode's sample count), at least 1 (eq. 6.6)."""
    counts = np.array([[b - a for a, b in eps] for eps in episodes.values()], dtype=float)
    return tuple(max(1, int(np.floor(x + 0.5))) for x in counts.mean(axis=0))


def _unwrap(x: np.ndarray, periods: np.ndarray) -> np.ndarray:
    out = x.copy()
    for p in np.unique(periods[np.isfinite(periods)]):
        cols = periods == p
        out[:, cols] = np.unwrap(x[:, cols], period=p, axis=0)
    return out


def wrap_columns(x: np.ndarray, periods: np.ndarray) -> np.ndarray:
    """Circular columns (finite period) into [0, period); linear columns unchanged."""
    p = np.broadcast_to(periods, x.shape)
    circ = np.isfinite(p)
    out = np.array(x, dtype=np.float64, copy=True)
    out[circ] = wrap_positive(out[circ], p[circ])
    return out


def resample(
    x: np.ndarray, length: int, method: str = "linear", periods: np.ndarray | None = None
) -> np.ndarray:
    """Resample (n, F) samples to (length, F); periods (F,) with NaN for linear columns."""
    x = np.asarray(x, dtype=np.float64)
    squeeze = x.ndim == 1
    x2 = x[:, None] if squeeze else x
    n, f = x2.shape
    per = np.full(f, np.nan) if periods is None else np.asarray(periods, dtype=float)
    circular = bool(np.isfinite(per).any())
    if circular:
        x2 = _unwrap(x2, per)
    if n == length:
        out = x2.copy()
    elif n == 1:
        out = np.repeat(x2, length, axis=0)
    elif method == "linear":
        pos = np.linspace(0.0, n - 1, length)
        i0 = np.minimum(np.floor(pos).astype(int), n - 2)
        frac = (pos - i0)[:, None]
        out = x2[i0] * (1.0 - frac) + x2[i0 + 1] * frac
    elif method == "poly":
        g = gcd(length, n)
        from scipy.signal import resample_poly  # only for this method: a slow import

        out = resample_poly(
            x2, length // g, n // g, axis=0, window=("kaiser", 5.0), padtype="line"
        )[:length]
    else:
        raise ImaError(
            f"unknown resampling method '{method}'",
            key="resample",
            hint=f"use one of {', '.join(METHODS)}",
        )
    if circular:
        out = wrap_columns(out, per)
    return out[:, 0] if squeeze else out


@dataclass
class Normalised:
    """Episode-normalised features of every kept trial: ``data`` is (M, L, F)."""

    trials: list[str]
    names: list[str]
    periods: np.ndarray
    data: np.ndarray
    motor: np.ndarray
    lengths: tuple[int, ...]
    labels: tuple[str, ...]

    @property
    def offsets(self) -> np.ndarray:
        """Start index of every episode in the normalised sequence."""
        return np.concatenate([[0], np.cumsum(self.lengths)[:-1]]).astype(int)

    @property
    def boundaries(self) -> np.ndarray:
        """Index of the first sample after each boundary B_k, k = 1..P-1."""
        return self.offsets[1:]

    def column(self, name: str) -> int:
        return self.names.index(name)


def normalise(
    features: Mapping[str, np.ndarray],
    motors: Mapping[str, np.ndarray],
    episodes: Mapping[str, Sequence[tuple[int, int]]],
    names: Sequence[str],
    periods: np.ndarray,
    labels: Sequence[str] = (),
    method: str = "linear",
) -> Normalised:
    """Resample each trial's (T, F) feature matrix and (T, 2) motor episode by episode."""
    if method not in METHODS:
        raise ImaError(
            f"unknown resampling method '{method}'",
            key="resample",
            hint=f"use one of {', '.join(METHODS)}",
        )
    lengths = mean_lengths(episodes)
    trials = list(episodes)
    nan2 = np.full(2, np.nan)
    data, motor = [], []
    for t in trials:
        eps = episodes[t]
        data.append(
            np.concatenate(
                [
                    resample(features[t][a:b], n, method, periods)
                    for (a, b), n in zip(eps, lengths, strict=True)
                ]
            )
        )
        motor.append(
            np.concatenate(
                [
                    resample(motors[t][a:b], n, method, nan2)
                    for (a, b), n in zip(eps, lengths, strict=True)
                ]
            )
        )
    return Normalised(
        trials,
        list(names),
        np.asarray(periods, dtype=float),
        np.stack(data),
        np.stack(motor),
        lengths,
        tuple(labels),
    )
