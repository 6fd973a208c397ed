"""The characteristic (exemplar) sequence: the point-wise mean across trials (eqs. 6.9, 6.10).

Episodes are already concatenated in :class:`~sequencer.learn.normalise.Normalised`, so the exemplar
is the mean over the trial axis, circular columns by the circular mean (a plain mean of 359 and 1
degrees is 180; theirs is 0). The per-trial normalised arrays stay alongside for plots and scores.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ima.geometry import circular_mean, wrap
from sequencer.learn.normalise import Normalised, wrap_columns


def wrapped_difference(a: np.ndarray, b: np.ndarray, periods: np.ndarray) -> np.ndarray:
    """a - b, wrapped into [-period/2, period/2) where the period is finite."""
    d = np.asarray(a, dtype=np.float64) - b
    p = np.broadcast_to(np.asarray(periods, dtype=float), d.shape)
    circ = np.isfinite(p)
    d[circ] = wrap(d[circ], p[circ])
    return d


def point_mean(data: np.ndarray, periods: np.ndarray) -> np.ndarray:
    """Mean over axis 0 of (M, L, F), circular per column where the period is finite."""
    mean = data.mean(axis=0)
    for p in np.unique(periods[np.isfinite(periods)]):
        cols = periods == p
        mean[:, cols] = circular_mean(data[:, :, cols], float(p), axis=0)
    return mean


@dataclass
class Exemplar:
    """The mean sequence (L, F) and mean motor (L, 2), with the normalised trials behind them."""

    mean: np.ndarray
    motor: np.ndarray
    normalised: Normalised

    def feature(self, name: str) -> np.ndarray:
        return self.mean[:, self.normalised.column(name)]


def exemplar(norm: Normalised) -> Exemplar:
    mean = wrap_columns(point_mean(norm.data, norm.periods), norm.periods)
    return Exemplar(mean=mean, motor=norm.motor.mean(axis=0), normalised=norm)
