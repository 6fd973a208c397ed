"""What a behaviour sees at one instant: the robot's range sensors and headings, in its frame.

A :class:`Perception` is a plain snapshot (no clock, no I/O) so the same behaviour code runs
inline, in an agent, and under test. Any sensor may be missing (``None``); helpers that need
one say so. Frame: x forward, y left, angles counter-clockwise, origin at the robot's centre of
rotation (``base_link``); where the range sensors sit comes from the robot's description
(:class:`Mounts`). A reading at or over the sensor's maximum is "no echo". A reading that cannot
be trusted (NaN, negative, below the sensor's minimum) is an obstacle at the minimum range,
never free space: a blind sensor must stop the robot, not wave it on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ima.errors import ImaError
from ima.messages import DMU_COMPONENTS, Compass, Dmu, LaserScan, Odometry, RangeArray
from ima.robot import Robot

_YAW = DMU_COMPONENTS.index("yaw")
_NEAREST = 1e-3  # m: a bad reading of a sensor with no minimum still lies along its beam


@dataclass(frozen=True, eq=False)
class Mounts:
    """Where the range sensors sit on the body: the laser's origin and yaw, each sonar
    transducer's origin (their bearings travel in the sonar message)."""

    laser: tuple[float, float] = (0.0, 0.0)
    laser_yaw: float = 0.0
    sonar: np.ndarray | None = None

    @classmethod
    def of(cls, robot: Robot) -> Mounts:
        s = robot.sensors
        laser = s.laser.mount if s.laser is not None else None
        return cls(
            laser=laser.xy if laser is not None else (0.0, 0.0),
            laser_yaw=laser.yaw if laser is not None else 0.0,
            sonar=s.sonar.origins if s.sonar is not None else None,
        )


def _vector(value: np.ndarray | None, name: str, n: int | None = None) -> np.ndarray | None:
    if value is None:
        return None
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 1 or (n is not None and arr.shape[0] != n):
        want = f"({n},)" if n is not None else "a 1-D array"
        raise ImaError(f"{name} has shape {arr.shape}, expected {want}", key=name)
    return arr


@dataclass(frozen=True, eq=False)
class Perception:
    """One instant of the robot's sensors; every field optional.

    ``yaw`` is the DMU's relative heading (rad), ``compass_deg`` the compass (degrees clockwise
    from north, as the sensor speaks it), ``odom`` the odometry pose (x, y, theta).
    ``laser_origin`` and ``sonar_origins`` place the sensors on the body (robot frame, metres);
    by default they sit at the centre of rotation.
    """

    laser_ranges: np.ndarray | None = None
    laser_angles: np.ndarray | None = None
    sonar_ranges: np.ndarray | None = None
    sonar_angles: np.ndarray | None = None
    yaw: float | None = None
    compass_deg: float | None = None
    odom: tuple[float, float, float] | None = None
    laser_max: float = math.inf
    sonar_max: float = math.inf
    laser_min: float = 0.0
    sonar_min: float = 0.0
    laser_origin: tuple[float, float] = (0.0, 0.0)
    sonar_origins: np.ndarray | None = None
    _points: np.ndarray | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        lr = _vector(self.laser_ranges, "laser_ranges")
        set_(self, "laser_ranges", lr)
        if lr is not None:
            if self.laser_angles is None:
                raise ImaError(
                    f"laser_ranges has {lr.shape[0]} beams and no laser_angles were given",
                    key="laser_angles",
                    hint="give each beam's angle in the robot frame",
                )
            set_(self, "laser_angles", _vector(self.laser_angles, "laser_angles", lr.shape[0]))
        sr = _vector(self.sonar_ranges, "sonar_ranges")
        set_(self, "sonar_ranges", sr)
        if sr is not None:
            if self.sonar_angles is None:
                raise ImaError("sonar_ranges given without sonar_angles", key="sonar_angles")
            set_(self, "sonar_angles", _vector(self.sonar_angles, "sonar_angles", sr.shape[0]))
            if self.sonar_origins is not None:
                so = np.asarray(self.sonar_origins, dtype=float)
                if so.shape != (sr.shape[0], 2):
                    raise ImaError(
                        f"sonar_origins has shape {so.shape}, expected ({sr.shape[0]}, 2)",
                        key="sonar_origins",
                    )
                set_(self, "sonar_origins", so)
        for name in ("yaw", "compass_deg"):
            value = getattr(self, name)
            if value is not None:
                set_(self, name, float(value))
        if self.odom is not None:
            x, y, theta = (float(c) for c in self.odom)
            set_(self, "odom", (x, y, theta))

    @classmethod
    def from_messages(
        cls,
        scan: LaserScan | None = None,
        sonar: RangeArray | None = None,
        dmu: Dmu | None = None,
        compass: Compass | None = None,
        odom: Odometry | None = None,
        mounts: Mounts | None = None,
        sonar_ranges: np.ndarray | None = None,
    ) -> Perception:
        """The snapshot an agent builds from the latest message of each sensor it listens to;
        ``mounts`` place the range sensors on the body, ``sonar_ranges`` replace the sonar
        message's own (a debounced sweep)."""
        m = mounts if mounts is not None else Mounts()
        laser_ranges = laser_angles = None
        laser_max, laser_min = math.inf, 0.0
        if scan is not None:
            laser_ranges = np.asarray(scan.ranges, dtype=float)
            beams = np.arange(laser_ranges.shape[0])
            laser_angles = m.laser_yaw + scan.angle_min + beams * scan.angle_increment
            laser_max = scan.range_max if scan.range_max > 0 else math.inf
            laser_min = max(scan.range_min, 0.0)
        sonar_max, sonar_min = math.inf, 0.0
        if sonar is not None:
            if sonar_ranges is None:
                sonar_ranges = np.asarray(sonar.ranges, dtype=float)
            sonar_max = sonar.range_max if sonar.range_max > 0 else math.inf
            sonar_min = max(sonar.range_min, 0.0)
        origins = m.sonar
        if sonar is not None and origins is not None and len(origins) != len(sonar.angles):
            origins = None  # a sweep of another ring than described: bearings from the centre
        return cls(
            laser_ranges=laser_ranges,
            laser_angles=laser_angles,
            sonar_ranges=None if sonar is None else sonar_ranges,
            sonar_angles=None if sonar is None else np.asarray(sonar.angles, dtype=float),
            yaw=None if dmu is None else float(dmu.values[_YAW]),
            compass_deg=None if compass is None else compass.heading_deg,
            odom=None if odom is None else (odom.x, odom.y, odom.theta),
            laser_max=laser_max,
            sonar_max=sonar_max,
            laser_min=laser_min,
            sonar_min=sonar_min,
            laser_origin=m.laser,
            sonar_origins=origins if sonar is not None else None,
        )

    @property
    def heading(self) -> float | None:
        """The robot's heading for steering: the DMU yaw, else the odometry theta."""
        if self.yaw is not None:
            return self.yaw
        return None if self.odom is None else self.odom[2]

    def laser_points(self) -> np.ndarray:
        """The laser's echoes as (N, 2) points in the robot frame (empty without a laser)."""
        if self.laser_ranges is None or self.laser_angles is None:
            return np.zeros((0, 2))
        return _echoes(
            self.laser_ranges, self.laser_angles, self.laser_min, self.laser_max, self.laser_origin
        )

    def sonar_points(self) -> np.ndarray:
        """The sonar ring's echoes as (N, 2) points in the robot frame (empty without sonar)."""
        if self.sonar_ranges is None or self.sonar_angles is None:
            return np.zeros((0, 2))
        origin = (0.0, 0.0) if self.sonar_origins is None else self.sonar_origins
        return _echoes(self.sonar_ranges, self.sonar_angles, self.sonar_min, self.sonar_max, origin)

    def obstacles(self) -> np.ndarray:
        """Every echo of laser and sonar as an (N, 2) array of points in the robot frame."""
        points = self._points
        if points is None:
            points = np.concatenate([self.laser_points(), self.sonar_points()])
            object.__setattr__(self, "_points", points)
        return points

    def sees(self, direction: int) -> bool:
        """Whether any range sensor looks into the half plane of travel (+1 ahead, -1 behind)."""
        for angles in (self.laser_angles, self.sonar_angles):
            if angles is not None and np.any(direction * np.cos(angles) > 0.1):
                return True
        return False

    def min_range_ahead(self, direction: int, half_width: float, half_length: float = 0.0) -> float:
        """Distance to the nearest echo in the corridor the body sweeps driving straight.

        The corridor is ``2 * half_width`` wide, ahead (``direction=+1``) or behind (``-1``);
        the distance is measured along the direction of travel from ``half_length`` in front of
        the centre (the bumper, when given the body's half length), 0 for an echo already at or
        inside the bumper line, ``inf`` when the corridor is clear.
        """
        if direction not in (1, -1):
            raise ImaError(f"direction must be +1 or -1, got {direction!r}", key="direction")
        pts = self.obstacles()
        along = direction * pts[:, 0]
        inside = (np.abs(pts[:, 1]) <= half_width) & (along > 0.0)
        if not np.any(inside):
            return math.inf
        return max(0.0, float(np.min(along[inside])) - half_length)


def _echoes(
    ranges: np.ndarray, angles: np.ndarray, min_range: float, max_range: float, origin: object
) -> np.ndarray:
    """Echo points; an untrustworthy reading (NaN, negative, below the minimum) is an obstacle
    at the minimum range, a reading at or past the maximum no echo at all, and a beam of no
    known bearing (a scan whose angles are NaN) nowhere: the drive refuses such a scan."""
    with np.errstate(invalid="ignore"):
        bad = ~np.isfinite(ranges) | (ranges < min_range)
        bad &= ~(ranges == np.inf)  # +inf is the REP 117 spelling of "nothing in range"
        ok = (bad | (ranges < max_range)) & np.isfinite(angles)
    r = np.where(bad, max(min_range, _NEAREST), ranges)[ok]
    a = angles[ok]
    pts = np.column_stack([r * np.cos(a), r * np.sin(a)])
    org = np.asarray(origin, dtype=float)
    return pts + (org[ok] if org.ndim == 2 else org)
