"""The robot's body in pymunk: the box of its description's footprint, driven as a unicycle.

Each physics step sets the body's velocity from the commanded twist (in pymunk's velocity
update, before contacts are solved) (thesis eq. 7.1:
x' = v cos(theta), y' = v sin(theta), theta' = omega) and lets pymunk integrate and resolve
contacts, so a wall stops the robot instead of letting it pass. The commanded twist is clamped
to the base's limits (Scooter, an RWI ATRV-Jr: 0.5 m/s forward, 0.3 back and 1.0 rad/s of turn,
a skid-steer base turning on the spot; teleoperated turns in the thesis are far slower).
"""

from __future__ import annotations

import math

import pymunk

from ima.robot import Base as BaseSpec

ROBOT, WALL, PERSON, BOX = 1, 2, 3, 4  # pymunk collision types
ROBOT_CATEGORY = 0b1  # shape-filter category, so sensors can ignore the robot's own body


def clamp(spec: BaseSpec, v: float, omega: float) -> tuple[float, float]:
    """The twist within the base's limits."""
    back, top = spec.reverse_limit, spec.max_v
    return max(-back, min(top, v)), max(-spec.max_omega, min(spec.max_omega, omega))


class Base:
    """The robot body in a pymunk space."""

    def __init__(
        self, space: pymunk.Space, spec: BaseSpec, x: float, y: float, theta: float
    ) -> None:
        self.spec = spec
        fp = spec.footprint
        half_l, half_w = fp.half_length, fp.half_width
        corners = [(-half_l, -half_w), (half_l, -half_w), (half_l, half_w), (-half_l, half_w)]
        moment = pymunk.moment_for_box(spec.mass, (fp.length, fp.width))
        self.body = pymunk.Body(spec.mass, moment)
        self.shape = pymunk.Poly(self.body, corners)
        self.shape.collision_type = ROBOT
        self.shape.friction = 0.0
        self.shape.filter = pymunk.ShapeFilter(categories=ROBOT_CATEGORY)
        self.body.velocity_func = self._velocity
        self._v = self._omega = 0.0
        space.add(self.body, self.shape)
        self.space = space
        self.place(x, y, theta)

    def place(self, x: float, y: float, theta: float) -> None:
        self.body.position = (x, y)
        self.body.angle = theta
        self.body.velocity = (0.0, 0.0)
        self.body.angular_velocity = 0.0
        self._v = self._omega = 0.0
        self.space.reindex_shapes_for_body(self.body)

    def drive(self, v: float, omega: float, free: bool = True) -> None:
        """Command the unicycle velocity for the coming step (already clamped).

        When the body touches nothing (``free``) the velocity is also set at once, so the step
        moves it without a step of lag; in contact, only the solver-side update applies.
        """
        self._v, self._omega = v, omega
        if free:
            self._velocity(self.body, None, 1.0, 0.0)

    def _velocity(self, body: pymunk.Body, gravity: object, damping: float, dt: float) -> None:
        # Called by pymunk before it solves contacts, so a wall can still cancel the motion;
        # setting the velocity before the step instead would push the body into the wall.
        a = body.angle
        body.velocity = (self._v * math.cos(a), self._v * math.sin(a))
        body.angular_velocity = self._omega

    @property
    def pose(self) -> tuple[float, float, float]:
        p = self.body.position
        return p.x, p.y, self.body.angle
