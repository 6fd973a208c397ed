"""Where the robot is along the learned chain: a grid filter over (state, progress in it).

The thesis's Future Research names the model: an HMM over the event-behaviour chain. This is
one, with explicit durations (a hidden semi-Markov model on a grid). Each state of the chain is
a :class:`Leg`: a grid of cells over its progress, counted in the unit that measures the
behaviour (metres for a straight, radians turned for a turn, seconds for a stop). The belief is
a probability for every cell of every leg, and one for ``done`` (past the route's end).

- **Motion** (:meth:`ChainBelief.predict`): each leg is a track as long as its demonstrations'
  mean, and odometry's increment moves the mass along it; what passes its end begins the next
  leg. The place spreads as it goes, as a random walk whose spread at the leg's end is the
  leg's s.d. (the demonstrations', floored for slip and changed geometry). A small share of the
  mass near each leg's end goes on into the next leg every step, so the belief recovers when the
  behaviour carries the robot through an event early (a corner turned by the corridor
  following), and a tiny share is spread over the whole chain (a robot picked up and put down).
- **Observation** (:meth:`ChainBelief.observe`): each cell expects the exemplar's features and
  yaw at its place (the FSM file's ``profile``, interpolated), with the trials' spread as noise.
  Each feature is a robust likelihood (a Gaussian with a floor, so a person occluding the laser
  or a washed-out hue band costs a bounded amount), tempered because successive samples are not
  independent. Where no feature speaks, the prior alone moves the belief, and the median of the
  prior is the demonstrations' mean: the distance chain is what the filter does with no evidence.

Pure numpy: no clock, no I/O. :class:`~sequencer.fsm.filter.FilterRuntime` turns the belief
into state changes.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from ima.geometry import wrap

FLOOR = 0.1  # a feature's likelihood floor: how much one outlying feature can cost, at most
HEADING_FLOOR = 1e-2  # the yaw's: it is the most reliable evidence of all
HEADING_NOISE = 0.35  # rad, the yaw's noise about the trials' mean (a wander, a heading error)
TEMPER = 0.5  # successive samples are not independent: each counts for this much
FEATURES_IN_FULL = 100  # beyond this many live features, their sum is scaled down to this many
KIDNAP = 1e-6  # the share of the mass spread over the whole chain every step (picked up)
JUMP = 2e-3  # the share of a leg's late mass that goes on into the next leg every step
SPREAD_FLOOR = 0.1  # of a feature's range along the route: the least noise it is given
RESOLUTION = {"m": 0.05, "rad": 0.03, "s": 0.2}  # cell sizes
MAX_CELLS = 600


class Unit(StrEnum):
    """What measures progress in a leg."""

    METRES = "m"
    RADIANS = "rad"
    SECONDS = "s"


@dataclass(frozen=True)
class Leg:
    """One state of the chain on its grid.

    Attributes:
        name: the state's name.
        unit: what its progress is counted in.
        mean: the demonstrations' mean length, in ``unit``.
        sd: the prior's spread of that length.
        cells: progress at each cell, (C,).
        expected: each feature's expected value at each cell, (C, F), NaN where unknown.
        noise: each feature's noise at each cell, (C, F).
        heading: the expected yaw in the route's frame at each cell, (C,), or None.
    """

    name: str
    unit: Unit
    mean: float
    sd: float
    cells: np.ndarray
    expected: np.ndarray
    noise: np.ndarray
    heading: np.ndarray | None

    @property
    def step(self) -> float:
        return float(self.cells[1] - self.cells[0]) if len(self.cells) > 1 else 1.0

    def fraction(self) -> np.ndarray:
        """Each cell's place as a fraction of the leg's mean length, clipped to [0, 1]."""
        return np.clip(self.cells / max(self.mean, 1e-9), 0.0, 1.0)


def leg_grid(mean: float, unit: Unit) -> np.ndarray:
    """Cell centres from the leg's start (0) to its end (its mean length)."""
    n = int(min(MAX_CELLS, max(10, math.ceil(mean / RESOLUTION[unit]) + 1)))
    return np.linspace(0.0, max(mean, 1e-6), n)


def reach(leg: Leg) -> float:
    """How far before a leg's end the robot's behaviour may carry it into the next leg."""
    if leg.unit == Unit.METRES:
        return max(1.5, 0.25 * leg.mean)
    return 0.5 * leg.mean


def interpolate(
    at: Sequence[float], values: Sequence[float], x: np.ndarray, period: float | None
) -> np.ndarray:
    """The profile's ``values`` at fractions ``at``, linearly between them (the short way round
    for a circular feature), held at the ends."""
    a = np.asarray(at, dtype=float)
    v = np.asarray(values, dtype=float)
    if period is None:
        return np.interp(x, a, v)
    return np.asarray(wrap(np.interp(x, a, np.unwrap(v, period=period)), period), dtype=float)


class ChainBelief:
    """The belief over every leg's cells and ``done``.

    Args:
        legs: the chain's states in route order.
        periods: each feature's circular period (None for a linear one), (F,).
        kidnap: the share of the mass spread over the chain every step.
        average: over several routes' states, whose models learned different features: each
            cell is weighed by the mean of its features' likelihoods (of those it expects,
            each as within one route), counted as this many features. A route is then judged
            by how well what it knows fits, neither preferred nor penalised for knowing less.
            None (within one route, where every state expects the same features): the sum.
    """

    def __init__(
        self,
        legs: Sequence[Leg],
        periods: Sequence[float | None],
        kidnap: float = KIDNAP,
        average: float | None = None,
    ) -> None:
        self.legs = list(legs)
        self.periods = list(periods)
        self.kidnap = kidnap
        self.average = average
        self.mass = [np.zeros(len(g.cells)) for g in self.legs]
        self.done = 0.0
        self._uniform = [(g.cells <= g.mean).astype(float) + 1e-12 for g in self.legs]
        total = sum(u.sum() for u in self._uniform)
        self._uniform = [u / total for u in self._uniform]

    # --- setting ----------------------------------------------------------------------------
    def spread_over(
        self, legs: Sequence[int], weights: Sequence[float] | None = None, upto: float = 1.0
    ) -> None:
        """Uniform over the first ``upto`` of each leg in ``legs`` (where the robot may be put
        down), each leg with its share of ``weights`` (equal by default), nothing elsewhere."""
        for k, g in enumerate(self.legs):
            inside = (g.cells <= upto * g.mean + 1e-9).astype(float)
            share = 1.0 if weights is None else float(weights[k])
            self.mass[k] = share * inside / inside.sum() if k in legs else np.zeros(len(g.cells))
        self.done = 0.0
        self._normalise()

    def place(self, leg: int, progress: float, sd: float) -> None:
        """Concentrated about ``progress`` (in the leg's unit) with spread ``sd``."""
        for k, g in enumerate(self.legs):
            if k == leg:
                self.mass[k] = np.exp(-0.5 * ((g.cells - progress) / max(sd, g.step)) ** 2)
            else:
                self.mass[k] = np.zeros(len(g.cells))
        self.done = 0.0
        self._normalise()

    # --- reading ----------------------------------------------------------------------------
    def marginals(self) -> np.ndarray:
        """P(leg k) for every leg, then P(done): (K + 1,)."""
        return np.array([m.sum() for m in self.mass] + [self.done])

    def median(self) -> int:
        """The leg the robot is at least as likely to be past as before (K: done)."""
        c = np.cumsum(self.marginals())
        return int(np.searchsorted(c, 0.5 - 1e-12))

    def progress(self, leg: int) -> float:
        """The leg's expected progress, given that the robot is in it."""
        m = self.mass[leg]
        s = m.sum()
        return float((m * self.legs[leg].cells).sum() / s) if s > 0 else 0.0

    def heading(self, leg: int) -> float | None:
        """The leg's expected route-frame yaw, given that the robot is in it."""
        g = self.legs[leg]
        m = self.mass[leg]
        if g.heading is None or m.sum() <= 0:
            return None
        return float(math.atan2((m * np.sin(g.heading)).sum(), (m * np.cos(g.heading)).sum()))

    def offset(self, yaw: float) -> tuple[float, float]:
        """The odometry frame's offset from the route's, as the belief sees it, and how sure
        it is (the resultant length, 1: every cell agrees): ``yaw - route yaw``, weighted."""
        s = c = w = 0.0
        for g, m in zip(self.legs, self.mass, strict=True):
            if g.heading is None:
                continue
            d = yaw - g.heading
            s += float((m * np.sin(d)).sum())
            c += float((m * np.cos(d)).sum())
            w += float(m.sum())
        if w <= 0:
            return 0.0, 0.0
        return math.atan2(s, c), math.hypot(s, c) / w

    # --- updating ---------------------------------------------------------------------------
    def predict(self, increments: Sequence[float], floor: int = 0) -> None:
        """Move every leg's mass on by odometry's increment in its unit; what passes a leg's
        end begins the next one (the last one's: ``done``).

        The place moves by the increment exactly on average, and spreads as it goes: by the
        leg's s.d. over its whole length (variance growing with the distance, as a random walk
        whose spread at the leg's end is the demonstrations'), so that odometry alone puts each
        boundary at its mean and the evidence says where it really is.

        Args:
            increments: progress since the last step for each leg, in its unit (metres driven,
                radians turned in the leg's own direction, seconds); negative counts as none.
            floor: the first leg the tiny share spread over the chain may reach: a route
                already driven past a state does not come back to it out of nothing (a long
                swerve that looks like the turn before is not the turn again).
        """
        spill: np.ndarray | None = None
        for k, g in enumerate(self.legs):
            m = self.mass[k]
            dq = max(0.0, float(increments[k]))
            if dq > 0:
                blur = math.sqrt(g.sd**2 * dq / max(g.mean, 1e-9)) / g.step
                ext = _shift(m, dq / g.step, blur)
                m, over = ext[: len(m)], ext[len(m) :]
            else:
                over = np.zeros(0)
            if spill is not None and spill.sum() > 0:
                m = m.copy()
                m[: min(len(spill), len(m))] += spill[: len(m)]
                m[-1] += spill[len(m) :].sum()
            nxt = self.legs[k + 1] if k + 1 < len(self.legs) else None
            spill = _carry(over, g, nxt)
            self.mass[k] = m
        if spill is not None:
            self.done += float(spill.sum())
        self._jump()
        kidnap = self.kidnap
        reach = sum(float(u.sum()) for u in self._uniform[floor:]) or 1.0
        for i, u in enumerate(self._uniform):
            share = kidnap * u / reach if i >= floor else 0.0 * u
            self.mass[i] = (1 - kidnap) * self.mass[i] + share
        self.done *= 1 - kidnap
        self._normalise()

    def _jump(self) -> None:
        """A share :data:`JUMP` of the mass near each leg's end (within its :func:`reach`) goes
        on into the first half of the next leg: the robot's own behaviour may carry it through
        an event early (a corridor follower turning a corner by itself), but not from anywhere,
        so a swerve round a person in the middle of a straight is never taken for the turn."""
        moved: list[float] = []
        for g, m in zip(self.legs, self.mass, strict=True):
            late = g.cells >= g.mean - reach(g)
            share = JUMP * float(m[late].sum())
            m[late] *= 1 - JUMP
            moved.append(share)
        for k, share in enumerate(moved):
            if k + 1 < len(self.legs):
                nxt = self.legs[k + 1]
                early = (nxt.cells <= 0.5 * nxt.mean + 1e-9).astype(float)
                self.mass[k + 1] += share * early / early.sum()
            else:
                self.done += share

    def observe(self, x: np.ndarray, yaw: float | None = None) -> float:
        """Weigh the belief by how well every cell explains the live features ``x`` (F,), NaN
        where unknown, and the route-frame ``yaw`` (None: unknown).

        Returns:
            The log of the evidence's total likelihood (how surprising the sample was).
        """
        live = np.isfinite(x)
        n = int(live.sum())
        scale = TEMPER * min(1.0, FEATURES_IN_FULL / n) if n else 0.0
        logs = []
        for g in self.legs:
            ll = np.zeros(len(g.cells))
            if n:
                d = x[live][None, :] - g.expected[:, live]
                for j, p in enumerate(np.asarray(self.periods, dtype=object)[live]):
                    if p is not None:
                        d[:, j] = wrap(d[:, j], float(p))
                z = d / g.noise[:, live]
                known = np.isfinite(z)
                term = np.log(FLOOR + np.exp(-0.5 * np.nan_to_num(z, nan=0.0) ** 2))
                if self.average is None:
                    ll += scale * term.sum(axis=1)
                else:
                    count = known.sum(axis=1)
                    mean = np.where(known, term, 0.0).sum(axis=1) / np.maximum(count, 1)
                    ll += TEMPER * self.average * np.where(count > 0, mean, math.log(FLOOR))
            if yaw is not None and g.heading is not None:
                dz = np.asarray(wrap(yaw - g.heading), dtype=float) / HEADING_NOISE
                ll += TEMPER * np.log(HEADING_FLOOR + np.exp(-0.5 * dz**2))
            logs.append(ll)
        last = logs[-1][-1] if logs else 0.0  # past the end: what the end of the last leg shows
        top = max(max(float(ll.max()) for ll in logs), last)
        total = 0.0
        for i, ll in enumerate(logs):
            self.mass[i] = self.mass[i] * np.exp(ll - top)
            total += float(self.mass[i].sum())
        self.done *= math.exp(last - top)
        total += self.done
        if total <= 0 or not math.isfinite(total):
            return -math.inf
        self._normalise()
        return math.log(total) + top

    def _normalise(self) -> None:
        total = sum(float(m.sum()) for m in self.mass) + self.done
        if total <= 0 or not math.isfinite(total):
            self.mass = [u.copy() for u in self._uniform]
            self.done = 0.0
            return
        self.mass = [m / total for m in self.mass]
        self.done /= total


def _shift(m: np.ndarray, cells: float, blur: float) -> np.ndarray:
    """``m`` moved ``cells`` along (fractionally) and blurred by ``blur`` cells (s.d.), on a
    grid extended past its end to hold what moves beyond it; nothing moves below cell 0."""
    n = len(m)
    r = math.ceil(3 * blur) if blur > 0.3 else 0
    whole = math.floor(cells)
    frac = cells - whole
    out = np.zeros(n + whole + 2 + r)
    out[whole : whole + n] += (1 - frac) * m
    out[whole + 1 : whole + 1 + n] += frac * m
    if r:
        kernel = np.exp(-0.5 * (np.arange(-r, r + 1) / blur) ** 2)
        full = np.convolve(out, kernel / kernel.sum())
        sm = full[r : r + len(out)].copy()
        sm[0] += full[:r].sum()  # what the blur spills below the start stays at it
        sm[-1] += full[r + len(out) :].sum()
        out = sm
    return out


def _carry(over: np.ndarray, leg: Leg, nxt: Leg | None) -> np.ndarray:
    """What passed ``leg``'s end, by how far past it (cells of ``leg``), as it enters ``nxt``:
    the same distance into it where both count the same unit, else at its start."""
    if nxt is None or not len(over):
        return over
    if nxt.unit != leg.unit:
        return np.array([over.sum()])
    ratio = leg.step / nxt.step
    idx = np.minimum((np.arange(len(over)) * ratio).round().astype(int), len(nxt.cells) - 1)
    out = np.zeros(int(idx.max()) + 1 if len(idx) else 1)
    np.add.at(out, idx, over)
    return out
