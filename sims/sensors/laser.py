"""A planar laser as its robot describes it (Scooter's: a SICK LMS-200, 181 beams over the
front half-plane, 8 m, 10 mm resolution, ~5 mm noise).

Beam ``i`` points at ``angles[i]`` from the laser's own axis, which sits at its mount on the
body. A beam that meets nothing within range reads the maximum range. :func:`reference_scan`
casts the same beams with pymunk's own segment queries; the benchmark compares speed against it
and a test checks that both agree.
"""

from __future__ import annotations

import math

import numpy as np
import pymunk

from ima.geometry import to_world
from ima.robot import Laser as LaserSpec
from sims.sensors.raycast import Scene


class Laser:
    """Scans a :class:`Scene` from the robot's pose."""

    def __init__(self, rng: np.random.Generator, spec: LaserSpec) -> None:
        self.rng = rng
        self.spec = spec
        angles = spec.angles + spec.mount.yaw  # in the body frame
        self._cos, self._sin = np.cos(angles), np.sin(angles)

    def scan(self, scene: Scene, x: float, y: float, theta: float) -> np.ndarray:
        spec = self.spec
        c, s = math.cos(theta), math.sin(theta)
        dx, dy = self._cos * c - self._sin * s, self._sin * c + self._cos * s
        ox, oy = to_world((x, y, theta), spec.mount.xy)
        dist, _ = scene.cast(ox, oy, dx, dy, spec.range_max)
        hit = dist < spec.range_max
        if spec.noise > 0:
            dist = dist + self.rng.normal(0.0, spec.noise, dist.shape)
        if spec.resolution > 0:
            dist = np.round(dist / spec.resolution) * spec.resolution
        out = np.where(hit, dist, spec.range_max)
        return np.clip(out, spec.range_min, spec.range_max).astype(np.float32)


def reference_scan(
    space: pymunk.Space,
    spec: LaserSpec,
    x: float,
    y: float,
    theta: float,
    shape_filter: pymunk.ShapeFilter,
) -> np.ndarray:
    """Noise-free ranges from pymunk ``segment_query_first``, one query per beam."""
    ox, oy = to_world((x, y, theta), spec.mount.xy)
    far = spec.range_max
    out = np.full(spec.beams, far)
    for i, a in enumerate(spec.angles + spec.mount.yaw):
        end = (ox + far * math.cos(theta + a), oy + far * math.sin(theta + a))
        hit = space.segment_query_first((ox, oy), end, 0.0, shape_filter)
        if hit is not None:
            out[i] = hit.alpha * far
    return out
