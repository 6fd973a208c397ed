"""A sonar ring as its robot describes it: a cone, not a ray, with the failings the thesis
complains of (Scooter's: 17 Polaroid transducers, 0.5 to 10 m).

Each transducer sits at its own mount. Each reading is the nearest echo over a few rays across
the cone. A surface met at grazing incidence (more than ~60 deg between the ray and the surface
normal) reflects the sound away: if no ray of the cone returns, the transducer reads its maximum
range or, sometimes, a long multipath value. Occasionally a transducer hears another's ping
(cross-talk) and reads short.
"""

from __future__ import annotations

import math

import numpy as np

from ima.robot import Sonar as SonarSpec
from sims.sensors.raycast import Scene

RAYS_PER_CONE = 5
GRAZING = math.radians(60.0)


class Sonar:
    """One sweep of every transducer of the ring."""

    def __init__(
        self,
        rng: np.random.Generator,
        spec: SonarSpec,
        crosstalk: float = 0.02,
        multipath: float = 0.3,
        noise: float = 0.01,
    ) -> None:
        self.rng = rng
        self.spec = spec
        self.crosstalk = crosstalk
        self.multipath = multipath
        self.noise = noise
        cone = math.radians(spec.cone_deg)
        spread = np.linspace(-cone / 2, cone / 2, RAYS_PER_CONE)
        self._ray_angles = (spec.angles[:, None] + spread[None, :]).ravel()
        self._ray_x = np.repeat(spec.origins[:, 0], RAYS_PER_CONE)
        self._ray_y = np.repeat(spec.origins[:, 1], RAYS_PER_CONE)
        self.count = len(spec.transducers)

    def sweep(self, scene: Scene, x: float, y: float, theta: float) -> np.ndarray:
        spec, n = self.spec, self.count
        lo, hi = spec.range_min, spec.range_max
        c, s = math.cos(theta), math.sin(theta)
        ox = x + self._ray_x * c - self._ray_y * s
        oy = y + self._ray_x * s + self._ray_y * c
        dx, dy = np.cos(theta + self._ray_angles), np.sin(theta + self._ray_angles)
        dist, index = scene.cast(ox, oy, dx, dy, hi, reach=hi + 1.0)
        normals = scene.normals(index, ox + dist * dx, oy + dist * dy)
        incidence = np.abs(normals[:, 0] * dx + normals[:, 1] * dy)  # cos of the angle
        echo = (index >= 0) & (incidence >= math.cos(GRAZING))
        cone = np.where(echo, dist, np.inf).reshape(n, RAYS_PER_CONE)
        nearest = cone.min(axis=1)
        centre = dist.reshape(n, RAYS_PER_CONE)[:, RAYS_PER_CONE // 2]
        u = self.rng.random((5, n))
        lost = ~np.isfinite(nearest)
        bounced = lost & (u[0] < self.multipath) & (centre < hi)
        out = np.where(lost, hi, nearest * (1.0 + self.noise * (2.0 * u[2] - 1.0)))
        out = np.where(bounced, np.minimum(centre * (1.5 + u[1]), hi), out)
        talk = u[3] < self.crosstalk
        out = np.where(talk, lo + (out - lo) * u[4], out)
        out = np.clip(out, lo, hi)
        if spec.resolution > 0:
            out = np.round(out / spec.resolution) * spec.resolution
        return out.astype(np.float32)
