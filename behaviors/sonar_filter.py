"""Sonar cross-talk filtering: a transducer's short reading counts only once it repeats.

Scooter's Polaroid ring hears another transducer's ping now and then and reads short; taken at
face value such a phantom stops the base in an open corridor or makes avoidance swerve round
nothing. Each transducer's reading is replaced by the longest of its last ``n`` readings, so an
echo must persist for ``n`` sweeps before anyone acts on it. A real obstacle is seen ``n - 1``
sweeps late (0.1 s at 10 Hz for ``n = 2``); see the drive agent for why that is safe.
"""

from __future__ import annotations

from collections import deque

import numpy as np


class SonarDebounce:
    """Per transducer, the longest of the last ``n`` readings: one short echo is not enough."""

    def __init__(self, n: int) -> None:
        self.recent: deque[np.ndarray] = deque(maxlen=max(1, n))

    def __call__(self, ranges: np.ndarray) -> np.ndarray:
        r = np.asarray(ranges, dtype=float)
        if self.recent and self.recent[-1].shape != r.shape:
            self.recent.clear()
        self.recent.append(r)
        if len(self.recent) < self.recent.maxlen:  # type: ignore[operator]
            return r  # not enough history yet: trust the reading (fail safe at start)
        return np.max(np.stack(self.recent), axis=0)
