"""People walking along paths: kinematic circles the laser, sonar, camera and bumpers all meet.

A person walks the polyline at a steady speed, there and back again, or round and round when
the path is closed (first point equals last). With ``loop=False`` they stop at the end. The
body is kinematic: it is moved by setting its velocity so pymunk reaches the next point on the
path exactly, and it pushes the robot rather than being pushed.
"""

from __future__ import annotations

import numpy as np
import pymunk

from ima.geometry import arclength
from sims.body import PERSON
from sims.world import PersonSpec


class Walker:
    def __init__(self, space: pymunk.Space, spec: PersonSpec, label: str) -> None:
        self.spec = spec
        self.label = label
        path = np.asarray(spec.path, dtype=float)
        self.closed = len(path) > 2 and bool(np.allclose(path[0], path[-1]))
        self.path = path
        self.cum = arclength(path)
        self.total = float(self.cum[-1])
        self._pts = [(float(px), float(py)) for px, py in path]
        self._cum = [float(c) for c in self.cum]
        self._leg = 0
        self.s = 0.0
        self.direction = 1.0
        self.x, self.y = self._pts[0]
        self.body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        self.body.position = tuple(path[0])
        self.shape = pymunk.Circle(self.body, spec.radius)
        self.shape.collision_type = PERSON
        space.add(self.body, self.shape)

    def point(self, s: float) -> tuple[float, float]:
        """The point at arc length ``s`` along the path (plain floats: this runs every step)."""
        cum = self._cum
        i = self._leg
        while i < len(cum) - 2 and s > cum[i + 1]:
            i += 1
        while i > 0 and s < cum[i]:
            i -= 1
        self._leg = i
        (x0, y0), (x1, y1) = self._pts[i], self._pts[i + 1]
        seg = cum[i + 1] - cum[i]
        f = 0.0 if seg <= 0 else (s - cum[i]) / seg
        return x0 + (x1 - x0) * f, y0 + (y1 - y0) * f

    def advance(self, dt: float) -> None:
        """Set the velocity that brings the person to their next point after ``dt``."""
        if self.total <= 0.0:
            return
        s = self.s + self.direction * self.spec.speed * dt
        if self.closed:
            s %= self.total
        elif not self.spec.loop:
            s = min(s, self.total)
        elif s > self.total or s < 0.0:
            s = 2 * self.total - s if s > self.total else -s
            self.direction = -self.direction
        self.s = s
        x, y = self.point(s)
        self.body.velocity = ((x - self.x) / dt, (y - self.y) / dt)
        self.x, self.y = x, y

    @property
    def circle(self) -> tuple[float, float, float]:
        return self.x, self.y, self.spec.radius
