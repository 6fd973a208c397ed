"""The KVH C100 compass: absolute heading in degrees [0, 360), bent by static magnetic anomalies.

North is the world's +y axis and headings run clockwise from it, so a robot at world angle
``theta`` (counter-clockwise from +x) truly faces ``(90 - degrees(theta)) mod 360``. Each anomaly
adds its deflection at its centre, fading as ``(1 - (d / radius)^2)^2`` to nothing at its
radius: the same place bends the reading the same way on every run, which is what lets the
thesis use indoor disturbances as landmarks.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from ima.geometry import wrap_degrees
from sims.world import Anomaly

NOISE_DEG = 0.3
RESOLUTION_DEG = 0.1


def true_heading_deg(theta: float) -> float:
    """Compass heading of world angle ``theta`` without disturbance."""
    return wrap_degrees(90.0 - math.degrees(theta))


def deflection(anomalies: Sequence[Anomaly], x: float, y: float) -> float:
    """Total magnetic deflection (rad, clockwise positive) at (x, y)."""
    total = 0.0
    for a in anomalies:
        q = ((x - a.x) ** 2 + (y - a.y) ** 2) / (a.radius * a.radius)
        if q < 1.0:
            total += a.deflection * (1.0 - q) ** 2
    return total


class Compass:
    def __init__(
        self, rng: np.random.Generator, anomalies: Sequence[Anomaly], noise_deg: float = NOISE_DEG
    ) -> None:
        self.rng = rng
        self.anomalies = list(anomalies)
        self.noise_deg = noise_deg

    def reading(self, x: float, y: float, theta: float) -> float:
        deg = true_heading_deg(theta) + math.degrees(deflection(self.anomalies, x, y))
        deg += self.noise_deg * float(self.rng.standard_normal())
        deg = round(deg / RESOLUTION_DEG) * RESOLUTION_DEG
        return wrap_degrees(deg)
