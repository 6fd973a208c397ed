"""One teleoperated trial as the learning pipeline sees it: aligned arrays at the sample period.

This is the contract between reading recordings and learning from them. A :class:`Trial` holds
raw signals resampled onto one time base ``t = t0 + k * tau``; candidate features are computed
from it (see :mod:`sequencer.features.candidates`), never stored in it.

Signal names and shapes (``T`` samples):

========== ============ ==========================================================
name       shape        meaning
========== ============ ==========================================================
cmd        (T, 2)       drive command [v m/s, omega rad/s] (the motor signals)
laser      (T, 181)     laser ranges, beam i at -90 + i degrees (right to left)
sonar      (T, 17)      sonar ranges in transducer order
odom       (T, 3)       odometry [x, y, theta] (theta in radians, unwrapped)
dmu        (T, 15)      DMU components in :data:`ima.messages.DMU_COMPONENTS` order
compass    (T,)         compass heading in degrees, [0, 360)
pose       (T, 3)       ground-truth [x, y, theta] (simulation only)
========== ============ ==========================================================

``frames`` holds the camera images (T, H, W, 3) ``uint8`` RGB when the camera was recorded.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ima.errors import ImaError
from ima.geometry import arclength

MOTOR_SIGNAL = "cmd"
MOTOR_COMPONENTS = ("v", "omega")


@dataclass
class Trial:
    """Aligned signals of one trial; ``metadata`` carries world, route, seed, operator, ..."""

    name: str
    tau: float
    signals: dict[str, np.ndarray]
    frames: np.ndarray | None = None
    metadata: dict[str, Any] = field(default_factory=dict)
    t0: float = 0.0

    def __post_init__(self) -> None:
        if MOTOR_SIGNAL not in self.signals:
            raise ImaError(
                f"trial '{self.name}' has no '{MOTOR_SIGNAL}' signal",
                hint="the drive commands are the motor signals the episodes are cut at",
            )
        n = len(self.signals[MOTOR_SIGNAL])
        for key, value in self.signals.items():
            if len(value) != n:
                raise ImaError(
                    f"trial '{self.name}': signal '{key}' has {len(value)} samples, "
                    f"'{MOTOR_SIGNAL}' has {n}",
                    hint="signals of a trial must be aligned on one time base",
                )
        if self.frames is not None and len(self.frames) != n:
            raise ImaError(f"trial '{self.name}': {len(self.frames)} frames for {n} samples")

    def __len__(self) -> int:
        return len(self.signals[MOTOR_SIGNAL])

    @property
    def times(self) -> np.ndarray:
        return self.t0 + self.tau * np.arange(len(self))

    @property
    def motor(self) -> np.ndarray:
        """The (T, 2) motor signals [v, omega]."""
        return self.signals[MOTOR_SIGNAL]

    @property
    def route(self) -> str | None:
        return self.metadata.get("route")

    def slice(self, start: int, stop: int) -> Trial:
        """The samples ``start:stop`` as a trial of their own (for tests and windows)."""
        frames = None if self.frames is None else self.frames[start:stop]
        signals = {k: v[start:stop] for k, v in self.signals.items()}
        return Trial(
            self.name, self.tau, signals, frames, dict(self.metadata), self.t0 + start * self.tau
        )


def odometer(trial: Trial) -> np.ndarray:
    """(T,): the distance travelled from the trial's first sample to each sample, along the
    ``odom`` [x, y] path (``pose`` without odometry, the integral of |v| without either)."""
    for name in ("odom", "pose"):
        if name in trial.signals:
            xy = np.asarray(trial.signals[name], dtype=float)[:, :2]
            if np.all(np.isfinite(xy)):
                return arclength(xy)
    v = np.abs(np.asarray(trial.motor, dtype=float)[:, 0]) * trial.tau
    return np.concatenate([[0.0], np.cumsum(v[:-1])]) if len(v) else np.zeros(0)


def stack(signals: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Copy of a signal mapping as float64 arrays (frames excluded), for numeric work."""
    return {k: np.asarray(v, dtype=np.float64) for k, v in signals.items()}
