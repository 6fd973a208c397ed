"""An analog stick between a person's intent and the drive command.

A person with a joystick does not press keys: the hand moves the stick smoothly and the command
follows the stick. :class:`Stick` is that hand and that stick. It is read at ``rate`` (10-20 Hz,
as a gamepad driver publishes); at each reading the intended (v, omega), a staircase of the
operator's decisions, goes through two moving averages of ``ease / 2`` seconds each (a trapezoid
kernel, so the command is continuous with a bounded slope and settles exactly, never overshoots),
then the hand's habits are added:

- the stick is never quite centred: a turn-rate offset of the trial's own (``offset_sd`` of
  ``max_omega``), present while the stick is pushed forward and gone when it is let go;
- the push drifts: the speed wanders by a relative Ornstein-Uhlenbeck term (``drift_sd``,
  correlation time ``drift_time``).

Between two readings the last one is held, as a driver holds the last joystick message. All
randomness comes from the generator given, so a seed gives the same command to the bit.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

ENGAGE = 0.2  # of max_v: below this push the offset fades with the push (it is the hand's)


class Stick:
    """A stick read at ``rate`` that eases every change of the intent over ``ease`` seconds."""

    def __init__(
        self,
        rng: np.random.Generator,
        rate: float,
        ease: float,
        offset_sd: float,
        drift_sd: float,
        drift_time: float,
        max_v: float,
        max_omega: float,
    ) -> None:
        self.period = 1.0 / rate
        n = max(1, round(ease * rate / 2))
        self._box1: deque[tuple[float, float]] = deque([(0.0, 0.0)] * n, maxlen=n)
        self._box2: deque[tuple[float, float]] = deque([(0.0, 0.0)] * n, maxlen=n)
        self._rng = rng
        self._offset = offset_sd * max_omega * float(rng.normal())
        self._drift_sd = drift_sd
        self._drift_time = drift_time
        self._drift = 0.0
        self._v_ref = ENGAGE * max_v
        self._next = -math.inf
        self._out = (0.0, 0.0)
        self._smooth = (0.0, 0.0)

    @property
    def offset(self) -> float:
        """The trial's uncentred turn rate (rad/s) at full push."""
        return self._offset

    @property
    def command(self) -> tuple[float, float]:
        """The (v, omega) the stick gives now."""
        return self._out

    @property
    def at_rest(self) -> bool:
        """Let go and centred: the command is exactly zero."""
        return self._out == (0.0, 0.0)

    def read(self, t: float, intent: tuple[float, float]) -> tuple[float, float]:
        """Advance the stick to time ``t`` with the hand aiming at ``intent``; the command."""
        if self._next == -math.inf:
            self._next = t
        while self._next <= t + 1e-9:
            self._tick(intent)
            self._next += self.period
        return self._out

    def _tick(self, intent: tuple[float, float]) -> None:
        self._box1.append(intent)
        self._box2.append(_mean(self._box1))
        v, omega = _mean(self._box2)
        if abs(v) < 1e-12 and abs(omega) < 1e-12:
            v = omega = 0.0
        self._smooth = (v, omega)
        a = math.exp(-self.period / self._drift_time)
        self._drift = a * self._drift + self._drift_sd * math.sqrt(1 - a * a) * float(
            self._rng.normal()
        )
        push = min(1.0, abs(v) / self._v_ref)
        self._out = (v * (1.0 + self._drift), omega + push * self._offset)


def _mean(box: deque[tuple[float, float]]) -> tuple[float, float]:
    n = len(box)
    return sum(x for x, _ in box) / n, sum(w for _, w in box) / n
