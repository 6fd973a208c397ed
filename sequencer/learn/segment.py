"""Cut a trial into episodes at the abrupt changes of its motor signals (METHOD.md step 1).

Each sample gets a motor state, ``straight`` / ``left`` / ``right`` / ``stop``; an episode is a
maximal run of one state. Two methods:

``threshold`` (default)
    omega and v smoothed by a centred moving average of ``smooth`` samples; a turn is entered
    when ``|omega|`` rises above ``omega_on`` and left when it falls below ``omega_off``
    (hysteresis), a stop likewise with ``v_on`` / ``v_off`` on ``|v|``. Defaults come from the data:
    ``omega_on = 0.4 * q99(|omega|)``, ``v_on = 0.25 * q99(|v|)``, the off levels half of the on
    levels; a robust max below ``min_omega`` (rad/s) means the trial never turns. Runs shorter
    than ``min_duration`` seconds are absorbed by a neighbour (the longer one).
``ruptures``
    change points of the standardised [v, omega] by ``ruptures`` (Pelt, ``rbf`` cost, penalty
    ``penalty``, or KernelCPD when ``algorithm="kernel"``), each segment then labelled by its
    median motion with the same thresholds; handles the smooth motions that thresholds blur.

Then each boundary is placed where the raw motor signal passes half way between the levels of
the two episodes it joins (``refine``, on by default): omega across a turn's ends, v across a
stop's, the crossing nearest to where the labels changed and within ``max_ease`` seconds of it. The
route's start and end (where the trimmed stops meet the first and last episode) stay where
the thresholds put them: they are not boundaries of the model, and the distance of the first
episode is counted from where the robot set off.
Smoothing and the hysteresis's two levels put a boundary early on a rising change and late on a
falling one, by a share of how long the change took: nothing for a key press, most of a second
for a joystick eased over one or two. The half-level crossing is where a step of the same two
levels would be, whatever the ease, so a key-press operator and a joystick operator doing the
same thing give the same boundaries.

The robot standing still before it starts and after it arrives is not an episode: leading and
trailing stops are trimmed (``trim_stops``), so the trial's stop is the end of the last episode.

``signal`` names the motor signal cut: ``teleop``, the operator's own command before the
safety layers, when the trial has it (the learner's default: the operator's intent, which a
reflex that holds the base for a moment after a tight turn does not change), else ``cmd``, the
command the base was given.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ima.errors import ImaError
from sequencer.learn.trial import Trial

STRAIGHT, LEFT, RIGHT, STOP = "straight", "left", "right", "stop"
LABELS = (STRAIGHT, LEFT, RIGHT, STOP)


@dataclass(frozen=True)
class Segmentation:
    """Labels per sample and the episodes as half-open ``(start, stop)`` sample ranges."""

    labels: np.ndarray
    episodes: tuple[tuple[int, int], ...]
    episode_labels: tuple[str, ...]

    @property
    def boundaries(self) -> tuple[int, ...]:
        """First sample of each episode after the first (the sample index of B_k)."""
        return tuple(start for start, _ in self.episodes[1:])

    @property
    def lengths(self) -> tuple[int, ...]:
        return tuple(b - a for a, b in self.episodes)


def moving_average(x: np.ndarray, width: int) -> np.ndarray:
    """Centred moving average, edges by shrinking the window (no zero padding)."""
    x = np.asarray(x, dtype=np.float64)
    if width <= 1 or len(x) == 0:
        return x.copy()
    c = np.concatenate([[0.0], np.cumsum(x)])
    n = len(x)
    lo = np.clip(np.arange(n) - width // 2, 0, n)
    hi = np.clip(np.arange(n) - width // 2 + width, 0, n)
    return (c[hi] - c[lo]) / (hi - lo)


def _robust_max(x: np.ndarray) -> float:
    return float(np.quantile(np.abs(x), 0.99)) if len(x) else 0.0


@dataclass(frozen=True)
class _Thresholds:
    omega_on: float
    omega_off: float
    v_on: float
    v_off: float


def _thresholds(v: np.ndarray, omega: np.ndarray, p: dict[str, Any]) -> _Thresholds:
    w_max = _robust_max(omega)
    omega_on = p.get("omega_on")
    if omega_on is None:
        omega_on = 0.4 * w_max if w_max >= p.get("min_omega", 0.05) else math.inf
    v_on = p.get("v_on")
    if v_on is None:
        v_on = 0.25 * _robust_max(v)
    return _Thresholds(
        float(omega_on),
        float(p.get("omega_off", 0.5 * omega_on)),
        float(v_on),
        float(p.get("v_off", 0.5 * v_on)),
    )


def _label_threshold(v: np.ndarray, omega: np.ndarray, th: _Thresholds) -> np.ndarray:
    labels = np.empty(len(v), dtype=object)
    turn = 0  # -1 right, 0 none, +1 left
    moving = False
    for i in range(len(v)):
        w = omega[i]
        if turn and (abs(w) < th.omega_off or np.sign(w) != turn):
            turn = 0
        if not turn and abs(w) > th.omega_on:
            turn = int(np.sign(w))
        if moving and abs(v[i]) < th.v_off:
            moving = False
        elif not moving and abs(v[i]) > th.v_on:
            moving = True
        labels[i] = LEFT if turn > 0 else RIGHT if turn < 0 else STRAIGHT if moving else STOP
    return labels


def _label_of(v: float, omega: float, th: _Thresholds) -> str:
    if abs(omega) > th.omega_on:
        return LEFT if omega > 0 else RIGHT
    return STRAIGHT if abs(v) > th.v_on else STOP


def _label_ruptures(v: np.ndarray, omega: np.ndarray, th: _Thresholds, p: dict[str, Any]):
    import ruptures

    x = np.stack([v, omega], axis=1)
    scale = x.std(axis=0)
    x = x / np.where(scale > 1e-12, scale, 1.0)
    min_size = max(2, int(p.get("min_size", 3)))
    algo = p.get("algorithm", "pelt")
    if algo == "pelt":
        bkps = ruptures.Pelt(model=p.get("model", "rbf"), min_size=min_size).fit(x)
    elif algo == "kernel":
        bkps = ruptures.KernelCPD(kernel=p.get("kernel", "rbf"), min_size=min_size).fit(x)
    else:
        raise ImaError(
            f"unknown ruptures algorithm '{algo}'", key="algorithm", hint="use 'pelt' or 'kernel'"
        )
    ends = bkps.predict(pen=float(p.get("penalty", 10.0)))
    labels = np.empty(len(v), dtype=object)
    start = 0
    for end in ends:
        labels[start:end] = _label_of(
            float(np.median(v[start:end])), float(np.median(omega[start:end])), th
        )
        start = end
    return labels


def runs(labels: np.ndarray) -> list[tuple[int, int, str]]:
    """Maximal runs of equal labels as (start, stop, label)."""
    out: list[tuple[int, int, str]] = []
    start = 0
    for i in range(1, len(labels) + 1):
        if i == len(labels) or labels[i] != labels[start]:
            out.append((start, i, str(labels[start])))
            start = i
    return out


def absorb_short(labels: np.ndarray, min_len: int) -> np.ndarray:
    """Relabel runs shorter than ``min_len`` as their longer neighbour, shortest first."""
    labels = labels.copy()
    while True:
        r = runs(labels)
        short = [(b - a, j) for j, (a, b, _) in enumerate(r) if b - a < min_len]
        if not short or len(r) == 1:
            return labels
        _, j = min(short)
        a, b, _ = r[j]
        neighbours = [r[n] for n in (j - 1, j + 1) if 0 <= n < len(r)]
        target = max(neighbours, key=lambda run: run[1] - run[0])
        labels[a:b] = target[2]


MAX_EASE = 2.5  # s: the slowest change of motion a boundary is refined across


def _channel(a: str, b: str) -> int:
    """Which motor component tells these two states apart: 1 (omega) if either turns, else v."""
    return 1 if a in (LEFT, RIGHT) or b in (LEFT, RIGHT) else 0


def refine_boundaries(
    motor: np.ndarray, r: list[tuple[int, int, str]], reach: int
) -> list[tuple[int, int, str]]:
    """Move each boundary of the runs ``r`` to the half-level crossing of the raw ``motor``.

    Args:
        motor: (T, 2) raw [v, omega].
        r: the runs (start, stop, label), contiguous.
        reach: how many samples a boundary may move.

    Returns:
        The runs with their shared ends moved; no run loses its last sample.
    """
    if len(r) < 2:
        return r
    cuts = [a for a, _, _ in r[1:]]
    for j, b in enumerate(cuts):
        a0, a1, la = r[j]
        b0, b1, lb = r[j + 1]
        ch = _channel(la, lb)
        x = motor[:, ch]
        lo, hi = float(np.median(x[a0:a1])), float(np.median(x[b0:b1]))
        if abs(hi - lo) < 1e-9:
            continue
        mid = 0.5 * (lo + hi)
        after = np.sign(hi - mid)
        first = max((cuts[j - 1] if j else 0) + 1, b - reach)
        last = min((cuts[j + 1] if j + 1 < len(cuts) else len(x)) - 1, b + reach)
        best = None
        for i in range(max(first, 1), last + 1):  # i: first sample on b's side of the mid level
            crosses = np.sign(x[i] - mid) == after and np.sign(x[i - 1] - mid) != after
            if crosses and (best is None or abs(i - b) < abs(best - b)):
                best = i
        if best is not None:
            cuts[j] = best
    edges = [r[0][0], *cuts, r[-1][1]]
    return [(edges[k], edges[k + 1], r[k][2]) for k in range(len(r))]


def segment(
    trial: Trial, method: str = "threshold", signal: str = "cmd", **params: Any
) -> Segmentation:
    """Episodes of one trial; see the module docstring for the methods and their parameters."""
    if signal not in trial.signals:
        raise ImaError(
            f"trial '{trial.name}' has no '{signal}' signal to cut into episodes",
            key=signal,
            hint="record it, or cut at 'cmd'",
        )
    motor = np.asarray(trial.signals[signal], dtype=np.float64)
    if motor.ndim != 2 or motor.shape[1] < 2:
        raise ImaError(f"trial '{trial.name}': '{signal}' is not [v, omega] rows", key=signal)
    if not np.all(np.isfinite(motor)):
        raise ImaError(
            f"trial '{trial.name}': the drive commands contain NaN or infinite values",
            key=signal,
            hint="episodes are cut at the motor signals; repair or drop the trial",
        )
    smooth = int(params.get("smooth", 3))
    v = moving_average(motor[:, 0], smooth)
    omega = moving_average(motor[:, 1], smooth)
    th = _thresholds(v, omega, params)
    if method == "threshold":
        labels = _label_threshold(v, omega, th)
    elif method == "ruptures":
        labels = _label_ruptures(v, omega, th, params)
    else:
        raise ImaError(
            f"unknown segmentation method '{method}'",
            key="segment",
            hint="use 'threshold' or 'ruptures'",
        )
    min_len = max(1, math.ceil(float(params.get("min_duration", 1.0)) / trial.tau - 1e-9))
    labels = absorb_short(labels, min_len)
    r = runs(labels)
    if params.get("trim_stops", True):
        while r and r[0][2] == STOP:
            r = r[1:]
        while r and r[-1][2] == STOP:
            r = r[:-1]
    if params.get("refine", True) and r:
        reach = max(1, round(float(params.get("max_ease", MAX_EASE)) / trial.tau))
        r = refine_boundaries(motor, r, reach)
        for a, b, lab in r:
            labels[a:b] = lab
    if not r:
        raise ImaError(
            f"trial '{trial.name}': the robot never moves",
            key="cmd",
            hint="check the drive command recording",
        )
    return Segmentation(
        labels=np.array([str(x) for x in labels]),
        episodes=tuple((a, b) for a, b, _ in r),
        episode_labels=tuple(lab for _, _, lab in r),
    )
