"""A tiny 2-D world for closed-loop tests: wall segments, a ray caster, a unicycle integrator.

Not the simulator (that is ``sims/``): just enough geometry to close the loop around a pure
behaviour and check where the robot went.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from behaviors.command import Command
from behaviors.perception import Perception
from ima.robot import load_robot

SCOOTER = load_robot("scooter").base.footprint  # the body the clearance is measured for
LASER_ANGLES = -math.pi / 2 + np.arange(181) * (math.pi / 180)
#: what a Perception needs to read Scooter's ranges: beam angles, and the maxima (no echo)
RANGES = {"laser_angles": LASER_ANGLES, "laser_max": 8.0, "sonar_max": 10.0}

# Scooter's 17 sonars: 13 across the front, one on each side, two at the back. A Polaroid
# transducer hears the nearest echo in a cone about 25 degrees wide: cast a fan of rays.
SONAR_ANGLES = np.radians(np.concatenate([np.linspace(-72.0, 72.0, 13), [90, -90, 165, -165]]))
SONAR_CONE = np.radians(np.linspace(-12.5, 12.5, 7))


def box(x0: float, y0: float, x1: float, y1: float) -> list[tuple[float, float, float, float]]:
    return [(x0, y0, x1, y0), (x1, y0, x1, y1), (x1, y1, x0, y1), (x0, y1, x0, y0)]


@dataclass
class World:
    """Walls as segments (x0, y0, x1, y1) in the world frame."""

    segments: list[tuple[float, float, float, float]]
    seg: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.seg = np.asarray(self.segments, dtype=float).reshape(-1, 4)

    def cast(self, pose: np.ndarray, angles: np.ndarray, max_range: float) -> np.ndarray:
        """Ranges along ``angles`` (robot frame) from the robot's centre; ``max_range`` if none."""
        x, y, th = pose
        a = th + angles
        ux, uy = np.cos(a)[:, None], np.sin(a)[:, None]
        px, py = self.seg[None, :, 0], self.seg[None, :, 1]
        ex, ey = self.seg[None, :, 2] - px, self.seg[None, :, 3] - py
        denom = ux * ey - uy * ex
        wx, wy = px - x, py - y
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (wx * ey - wy * ex) / denom  # along the ray
            s = (wx * uy - wy * ux) / denom  # along the segment
        hit = (np.abs(denom) > 1e-12) & (t >= 0) & (s >= 0) & (s <= 1)
        t = np.where(hit, t, np.inf)
        r = t.min(axis=1)
        return np.where(np.isfinite(r) & (r < max_range), r, max_range)

    def sonar(self, pose: np.ndarray) -> np.ndarray:
        fan = (SONAR_ANGLES[:, None] + SONAR_CONE[None, :]).ravel()
        return self.cast(pose, fan, 10.0).reshape(len(SONAR_ANGLES), -1).min(axis=1)

    def perceive(self, pose: np.ndarray, sonar: bool = True, yaw: bool = True) -> Perception:
        return Perception(
            **RANGES,
            laser_ranges=self.cast(pose, LASER_ANGLES, 8.0),
            sonar_ranges=self.sonar(pose) if sonar else None,
            sonar_angles=SONAR_ANGLES if sonar else None,
            yaw=float(pose[2]) if yaw else None,
            odom=(float(pose[0]), float(pose[1]), float(pose[2])),
        )

    def clearance(self, pose: np.ndarray) -> float:
        """Smallest gap between the robot's rectangle and any wall (negative: overlapping)."""
        x, y, th = pose
        n = np.maximum(
            2, (np.hypot(self.seg[:, 2] - self.seg[:, 0], self.seg[:, 3] - self.seg[:, 1]) / 0.01)
        ).astype(int)
        gaps = []
        c, s = math.cos(th), math.sin(th)
        for (x0, y0, x1, y1), k in zip(self.seg, n, strict=True):
            t = np.linspace(0.0, 1.0, k)
            wx, wy = x0 + t * (x1 - x0) - x, y0 + t * (y1 - y0) - y
            bx, by = c * wx + s * wy, -s * wx + c * wy
            dx = np.abs(bx) - SCOOTER.half_length
            dy = np.abs(by) - SCOOTER.half_width
            outside = np.hypot(np.maximum(dx, 0), np.maximum(dy, 0))
            gaps.append(np.min(np.where((dx < 0) & (dy < 0), np.maximum(dx, dy), outside)))
        return float(min(gaps))


def integrate(pose: np.ndarray, cmd: Command, dt: float) -> np.ndarray:
    """One step of the unicycle (thesis eq. 7.1), exact along the arc."""
    x, y, th = pose
    if abs(cmd.omega) < 1e-9:
        return np.array([x + cmd.v * dt * math.cos(th), y + cmd.v * dt * math.sin(th), th])
    th1 = th + cmd.omega * dt
    r = cmd.v / cmd.omega
    dx = r * (math.sin(th1) - math.sin(th))
    dy = -r * (math.cos(th1) - math.cos(th))
    return np.array([x + dx, y + dy, th1])


@dataclass
class Run:
    poses: np.ndarray
    commands: list[Command]
    min_clearance: float


def drive(
    world: World,
    pose: tuple[float, float, float],
    controller: Callable[[Perception], Command],
    steps: int,
    dt: float = 0.1,
    until: Callable[[np.ndarray], bool] | None = None,
    sonar: bool = True,
) -> Run:
    """Close the loop for ``steps`` (or until ``until(pose)``), recording poses and clearance."""
    p = np.asarray(pose, dtype=float)
    poses, cmds = [p], []
    worst = world.clearance(p)
    for _ in range(steps):
        cmd = controller(world.perceive(p, sonar=sonar))
        cmds.append(cmd)
        p = integrate(p, cmd, dt)
        poses.append(p)
        worst = min(worst, world.clearance(p))
        if until is not None and until(p):
            break
    return Run(np.array(poses), cmds, worst)
