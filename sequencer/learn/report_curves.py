"""The report's curves as both kinds of figure plot them: a feature's mean and trials, circular
ones unwrapped along time, and the axis labels that name their units (:mod:`.report`, PNG
through matplotlib; :mod:`.report_svg`, SVG drawn directly)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from sequencer.learn.units import feature_unit

if TYPE_CHECKING:
    from sequencer.learn.pipeline import LearnResult

MEAN = "mean of the trials (exemplar)"

__all__ = ["MEAN", "_curves", "time_label", "unwrapped", "value_label"]


def time_label(tau: float) -> str:
    return f"normalised time (samples at tau = {tau:.3g} s)"


def value_label(feature: str, period: float) -> str:
    unit = feature_unit(feature)
    return f"{feature} ({unit}, unwrapped)" if np.isfinite(period) else f"{feature} ({unit})"


def unwrapped(mean: np.ndarray, trials: np.ndarray, period: float) -> tuple[np.ndarray, np.ndarray]:
    """A circular feature's mean (L,) and trials (M, L) unwrapped along time, for plotting.

    The mean keeps its recorded turn when it fits one (a compass steady at 200 deg stays there),
    else it is centred on zero (a heading dithering about north is drawn about 0, not split
    between 0 and 360); each trial is put on the mean's turn, so they overlay.
    """
    m = np.unwrap(mean, period=period)
    shift = math.ceil(-float(m.min()) / period)
    if m.max() + shift * period >= period:
        shift = -round(float(m.max() + m.min()) / 2 / period)
    m = m + shift * period
    t = np.unwrap(trials, period=period, axis=-1)
    t = t - period * np.round((t - m).mean(axis=-1, keepdims=True) / period)
    return m, t


def _curves(result: LearnResult, feature: str) -> tuple[np.ndarray, np.ndarray, float]:
    """(mean (L,), trials (M, L), period) of a feature as plotted: circular ones unwrapped."""
    nz = result.normalised
    j = nz.column(feature)
    mean, trials, period = result.exemplar.mean[:, j], nz.data[:, :, j], float(nz.periods[j])
    if np.isfinite(period):
        mean, trials = unwrapped(mean, trials, period)
    return mean, trials, period
