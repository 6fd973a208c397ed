"""The candidate-feature registry: every scalar time series the learner may find salient.

A candidate is one function over ``T`` samples registered with :func:`candidate`; a new one is one
function and one decorator line. The same functions run offline over a whole trial and live in the
environment agent over one sample (``T = 1``), so they are vectorised over ``T`` and hold no state.

Camera candidates work on RGB frames converted once per call to HSV (OpenCV: hue 0..179,
saturation and value 0..255):

* ``hue.0`` .. ``hue.9``: pixels per tenth of the hue circle, counting only pixels that *have* a
  hue: saturation >= ``hue_min_saturation`` and value >= ``hue_min_value`` (greys and near-black
  pixels have no meaningful hue and would all fall in band 0);
* ``saturation``: pixels with saturation >= ``saturated``; ``brightness``: value >= ``bright``;
* ``edges.vertical`` / ``edges.horizontal``: pixels whose 3x3 Sobel gradient, in the L1 norm
  ``|gx| + |gy|`` (as OpenCV's Canny without ``L2gradient``), exceeds ``edge_threshold``, split by
  its orientation (a vertical edge has a horizontal gradient, ``|gx| > |gy|``); frame borders
  are left out.

Which candidates there are comes from the robot's description (:class:`SensorLayout`): a
feature whose sensor the robot lacks is no candidate. Camera candidates come from whatever
camera there is, at any resolution; laser candidates from whatever planar scan:

``laser.longest_segment`` is the longest run of consecutive beams beyond ``laser_threshold``
(the thesis: 3 m), in beams; on a scan that goes all the way round the run may wrap past the
last beam to the first. Not in the thesis, added because its set gives no trigger that fires
at a consistent *place*: ``laser.front``, ``laser.left`` and ``laser.right``, the median range of
the beams whose bearing in ``base_link`` lies within ``laser_sector`` degrees of straight ahead,
of 90 degrees left and of 90 degrees right (by angle, whatever the beam count, the field of view
and the mount's yaw), capped at ``laser_max`` (and at the laser's own maximum). The range ahead
is the distance to the wall that ends the corridor, a monotonic function of position along it; a
side range jumps where a side corridor opens. A level crossing of either happens at the same
place whatever the operator's speed or timing.

Every other sensor contributes each component on its own: each sonar transducer the ring has
(``sonar.0`` .. ``sonar.<n-1>``), each IMU component the unit measures (``dmu.<component>``),
the odometry pose (``odom.x``, ``odom.y``, ``odom.theta``) and the compass heading. Headings are
declared circular (``compass`` period 360, ``odom.theta`` / ``dmu.yaw`` period 2 pi).

**Relative** candidates (``relative=True``) are integrated quantities that start from zero
wherever the robot is switched on or put down: odometry ``x, y, theta`` and the DMU's ``x, y,
z, roll, pitch, yaw``. Their absolute value says nothing about the place, so they are guarded only
as a change since the state was entered and are left out of the start-anywhere signatures.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import cv2
import numpy as np

from ima.errors import ImaError
from ima.messages import DMU_COMPONENTS
from ima.robot import Laser, Robot

FRAMES = "frames"  # the pseudo-signal name a camera candidate needs


@dataclass(frozen=True)
class FeatureParams:
    """Thresholds of the candidates; defaults as in the thesis where it gives them."""

    laser_threshold: float = 3.0
    hue_min_saturation: int = 60
    hue_min_value: int = 50
    saturated: int = 128
    bright: int = 192
    edge_threshold: float = 100.0
    laser_sector: float = 5.0  # degrees either side of a sector's centre
    laser_max: float = 8.0


@dataclass(frozen=True, eq=False)
class SensorLayout:
    """What the candidates need to know of a robot's sensors: the laser's beam bearings in
    ``base_link`` (and whether they go all the way round, and its maximum range), how many
    sonar transducers, which IMU components, and whether there are odometry, a compass and a
    camera. :meth:`of` reads it off a robot description."""

    laser_bearings: np.ndarray | None = None
    laser_circular: bool = False
    laser_range_max: float = math.inf
    sonar: int = 0
    imu: tuple[str, ...] = ()
    odom: bool = False
    compass: bool = False
    camera: bool = False

    @classmethod
    def of(cls, robot: Robot) -> SensorLayout:
        s = robot.sensors
        laser = s.laser
        return cls(
            laser_bearings=None if laser is None else np.asarray(laser.bearings),
            laser_circular=laser is not None and laser.full_circle,
            laser_range_max=math.inf if laser is None else float(laser.range_max),
            sonar=0 if s.sonar is None else len(s.sonar.transducers),
            imu=() if s.dmu is None else tuple(c for c in DMU_COMPONENTS if c in s.dmu.components),
            odom=s.odom is not None,
            compass=s.compass is not None,
            camera=s.camera is not None,
        )

    @classmethod
    def infer(cls, signals: Iterable[str] | Mapping[str, Any], has_frames: bool) -> SensorLayout:
        """The layout of signals that come without a description: each signal present is its
        sensor, a laser of N beams spread as a description's default laser spreads them
        (-90 to 90 degrees, mounted straight), a sonar ring as wide as its signal, every DMU
        component."""
        shapes = signals if isinstance(signals, Mapping) else dict.fromkeys(signals)
        bearings = None
        if "laser" in shapes:
            beams = _width(shapes["laser"], Laser.beams)
            lo, hi = math.radians(Laser.angle_min_deg), math.radians(Laser.angle_max_deg)
            bearings = np.linspace(lo, hi, beams)
        return cls(
            laser_bearings=bearings,
            sonar=_width(shapes["sonar"], 0) if "sonar" in shapes else 0,
            imu=DMU_COMPONENTS if "dmu" in shapes else (),
            odom="odom" in shapes,
            compass="compass" in shapes,
            camera=has_frames,
        )

    def sensors(self) -> dict[str, str]:
        """Each sensor present, in a few words (for the learning report)."""
        out: dict[str, str] = {}
        if self.camera:
            out["camera"] = "colour frames"
        if self.laser_bearings is not None:
            b = np.degrees(self.laser_bearings)
            span = "all round" if self.laser_circular else f"{b.min():.0f} to {b.max():.0f} deg"
            out["laser"] = f"{len(b)} beams, {span}"
        if self.sonar:
            out["sonar"] = f"{self.sonar} transducers"
        if self.odom:
            out["odom"] = "x, y, theta"
        if self.imu:
            out["dmu"] = ", ".join(self.imu)
        if self.compass:
            out["compass"] = "heading"
        return out


def _width(value: Any, default: int) -> int:
    shape = getattr(value, "shape", None)
    return int(shape[-1]) if shape is not None and len(shape) >= 2 else default


@dataclass(frozen=True)
class Candidate:
    """A registered candidate feature: how it is computed and what it needs.

    Args:
        name: the feature's name in feature tables and FSM guards (``laser.front``).
        fn: ``fn(sources) -> (T,)``, one value per frame.
        needs: the signals it reads (``laser``, ``odom``, ...).
        circular: its period when it is an angle (360 for a compass heading), else None.
        relative: an integrated quantity whose zero is wherever the robot started.
        present: whether a robot's sensors give it; None: whenever its needs are there.
    """

    name: str
    fn: Callable[[Sources], np.ndarray]
    needs: tuple[str, ...]
    circular: float | None
    relative: bool = False
    present: Callable[[SensorLayout], bool] | None = None  # None: whenever its needs are there

    def on(self, layout: SensorLayout) -> bool:
        """Whether a robot of ``layout`` has what this candidate derives from.

        Args:
            layout: the robot's sensors, as the features need them.

        Returns:
            True when the candidate can be computed on that robot.
        """
        return self.present is None or self.present(layout)


@dataclass(frozen=True)
class Family:
    """Candidates ``prefix0`` .. ``prefix<n-1>``, one per element of a sensor of ``count``
    elements (a sonar ring's transducers).

    Args:
        prefix: the members' common name before their index (``sonar.``).
        count: how many members a robot of a layout has.
        make: the candidate of member ``i``.
    """

    prefix: str
    count: Callable[[SensorLayout], int]
    make: Callable[[int], Candidate]


_REGISTRY: dict[str, Candidate] = {}
_FAMILIES: dict[str, Family] = {}
_ORDER: list[Candidate | Family] = []  # registration order: the order of every feature table
_MEMBERS: dict[str, Candidate] = {}


def candidate(
    name: str,
    needs: tuple[str, ...] = (),
    circular: float | None = None,
    relative: bool = False,
    present: Callable[[SensorLayout], bool] | None = None,
) -> Callable[[Callable[[Sources], np.ndarray]], Callable[[Sources], np.ndarray]]:
    """Register the decorated ``fn(sources) -> (T,)`` as the candidate feature ``name``::

        @candidate("laser.front", needs=("laser",))
        def laser_front(src: Sources) -> np.ndarray: ...

    Args:
        name: the feature's name in feature tables and FSM guards.
        needs: the signals it reads.
        circular: its period when it is an angle, else None.
        relative: an integrated quantity whose zero is wherever the robot started.
        present: whether a robot's sensors give it (None: whenever its needs are there).

    Returns:
        The decorator, which registers the function and returns it unchanged.

    Raises:
        ValueError: when ``name`` is registered already (on decoration).
    """

    def register(fn: Callable[[Sources], np.ndarray]) -> Callable[[Sources], np.ndarray]:
        if name in _REGISTRY:
            raise ValueError(f"candidate feature '{name}' registered twice")
        c = Candidate(name, fn, tuple(needs), circular, relative, present)
        _REGISTRY[name] = c
        _ORDER.append(c)
        return fn

    return register


def family(
    prefix: str, count: Callable[[SensorLayout], int], make: Callable[[int], Candidate]
) -> None:
    """Register the candidates ``prefix<i>`` for each element ``i`` a robot's sensor has.

    Args:
        prefix: the members' common name before their index.
        count: how many members a robot of a layout has.
        make: the candidate of member ``i``, made when it is first looked up.

    Raises:
        ValueError: when ``prefix`` is registered already.
    """
    if prefix in _FAMILIES:
        raise ValueError(f"candidate family '{prefix}' registered twice")
    f = Family(prefix, count, make)
    _FAMILIES[prefix] = f
    _ORDER.append(f)


def lookup(name: str) -> Candidate | None:
    """The candidate of that name, a member of a family included.

    Args:
        name: a feature name (``laser.front``, ``sonar.3``).

    Returns:
        The candidate, or None if there is none of that name.
    """
    c = _REGISTRY.get(name) or _MEMBERS.get(name)
    if c is not None:
        return c
    for prefix, f in _FAMILIES.items():
        tail = name[len(prefix) :]
        if name.startswith(prefix) and tail.isdigit() and str(int(tail)) == tail:
            c = _MEMBERS[name] = f.make(int(tail))
            return c
    return None


def candidates(layout: SensorLayout | None = None) -> dict[str, Candidate]:
    """The candidates of a robot, in registration order.

    Args:
        layout: the robot's sensors; None for every candidate of a fixed name (families have no
            members without a sensor to count).

    Returns:
        The candidates by name.
    """
    out: dict[str, Candidate] = {}
    for entry in _ORDER:
        if isinstance(entry, Family):
            for i in range(entry.count(layout) if layout is not None else 0):
                c = lookup(f"{entry.prefix}{i}")
                assert c is not None
                out[c.name] = c
        elif layout is None or entry.on(layout):
            out[entry.name] = entry
    return out


def is_candidate(name: str) -> bool:
    """Whether ``name`` is a registered candidate.

    Args:
        name: a feature name.

    Returns:
        True for a candidate or a family member.
    """
    return lookup(name) is not None


def period_of(name: str) -> float | None:
    """The circular period of a registered candidate.

    Args:
        name: a registered feature name.

    Returns:
        Its period, or None for a linear one.

    Raises:
        KeyError: for a name that is no candidate.
    """
    return _get(name).circular


def is_relative(name: str) -> bool:
    """Whether a registered candidate is relative (guarded only as a change since entry).

    Args:
        name: a registered feature name.

    Returns:
        True for an integrated quantity whose zero is wherever the robot started.

    Raises:
        KeyError: for a name that is no candidate.
    """
    return _get(name).relative


def _get(name: str) -> Candidate:
    c = lookup(name)
    if c is None:
        raise KeyError(name)
    return c


@dataclass
class Sources:
    """What candidates read: the raw signals, the frames, the parameters, the robot's sensor
    layout, and a per-call cache."""

    signals: Mapping[str, np.ndarray]
    frames: np.ndarray | None
    params: FeatureParams
    layout: SensorLayout = field(default_factory=SensorLayout)
    _cache: dict[str, Any] = field(default_factory=dict)

    def signal(self, name: str) -> np.ndarray:
        return np.asarray(self.signals[name], dtype=np.float64)

    def cached(self, key: str, make: Callable[[], Any]) -> Any:
        if key not in self._cache:
            self._cache[key] = make()
        return self._cache[key]


@dataclass
class FeatureTable:
    """Named (T,) float64 features and each one's circular period (None when linear)."""

    values: dict[str, np.ndarray]
    periods: dict[str, float | None]

    @property
    def names(self) -> list[str]:
        return list(self.values)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.values[name]

    def __len__(self) -> int:
        return len(self.values)

    def matrix(self, names: Iterable[str] | None = None) -> np.ndarray:
        """The (T, F) matrix of the named features (all, in order, by default)."""
        cols = list(self.values) if names is None else list(names)
        return np.stack([self.values[n] for n in cols], axis=1)


def available(
    signals: Iterable[str] | Mapping[str, Any],
    has_frames: bool,
    layout: SensorLayout | None = None,
) -> list[str]:
    """Candidates of the robot (``layout``; read off the signals when None) whose every need
    is present."""
    if layout is None:
        layout = SensorLayout.infer(signals, has_frames)
    have = set(signals) | ({FRAMES} if has_frames else set())
    return [c.name for c in candidates(layout).values() if set(c.needs) <= have]


def compute_features(
    signals: Mapping[str, np.ndarray],
    frames: np.ndarray | None = None,
    names: Iterable[str] | None = None,
    params: FeatureParams | None = None,
    layout: SensorLayout | None = None,
) -> FeatureTable:
    """Evaluate candidates over T samples; all available ones when ``names`` is None.
    ``layout`` is the robot's (:meth:`SensorLayout.of`); without one it is read off the signals
    (:meth:`SensorLayout.infer`).

    A requested name that is not registered, or whose signal is missing, is an :class:`ImaError`.
    """
    if layout is None:
        layout = SensorLayout.infer(signals, frames is not None)
    if names is None:
        wanted = available(signals, frames is not None, layout)
    else:
        wanted = list(names)
        for n in wanted:
            c = lookup(n)
            if c is None:
                raise ImaError(
                    f"unknown candidate feature '{n}'",
                    hint=f"registered: {', '.join(sorted(_REGISTRY)[:8])}, ...",
                )
            missing = [s for s in c.needs if s not in signals and s != FRAMES]
            if FRAMES in c.needs and frames is None:
                missing.append("camera frames")
            if missing:
                raise ImaError(
                    f"feature '{n}' needs {', '.join(missing)}, which the recording lacks",
                    key=n,
                    hint="record that sensor or leave the feature out",
                )
    src = Sources(signals, frames, params or FeatureParams(), layout)
    values: dict[str, np.ndarray] = {}
    periods: dict[str, float | None] = {}
    for n in wanted:
        c = _get(n)
        values[n] = np.asarray(c.fn(src), dtype=np.float64).reshape(-1)
        periods[n] = c.circular
    return FeatureTable(values, periods)


# --- camera ----------------------------------------------------------------------------------


_CHUNK = 128  # frames per OpenCV call: large enough to amortise, small enough to stay in cache


def _inner(h: int, w: int, n: int) -> np.ndarray:
    """255 inside each of n stacked h x w frames, 0 on their one-pixel borders."""
    one = np.zeros((h, w), np.uint8)
    one[1:-1, 1:-1] = 255
    return np.tile(one, (n, 1))


def _camera(src: Sources) -> dict[str, np.ndarray]:
    """All camera counts in one chunked pass: hue bands (T, 10), saturation, brightness, edges."""

    def make() -> dict[str, np.ndarray]:
        f = np.ascontiguousarray(src.frames, dtype=np.uint8)
        t, h, w, _ = f.shape
        p = src.params
        out = {k: np.empty(t) for k in ("saturation", "brightness", "vertical", "horizontal")}
        out["hue"] = np.empty((t, 10))
        lo = np.array([0, p.hue_min_saturation, p.hue_min_value], np.uint8)
        hi = np.array([255, 255, 255], np.uint8)
        thr = float(min(p.edge_threshold, 254))
        for c0 in range(0, t, _CHUNK):
            c1 = min(t, c0 + _CHUNK)
            rgb = f[c0:c1].reshape((c1 - c0) * h, w, 3)
            hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
            mask = cv2.inRange(hsv, lo, hi)
            for i in range(c1 - c0):
                rows = slice(i * h, (i + 1) * h)
                out["hue"][c0 + i] = cv2.calcHist(
                    [hsv[rows]], [0], mask[rows], [10], [0, 180]
                ).reshape(-1)
            n = c1 - c0
            sat = cv2.inRange(hsv, np.array([0, p.saturated, 0], np.uint8), hi)
            val = cv2.inRange(hsv, np.array([0, 0, p.bright], np.uint8), hi)
            out["saturation"][c0:c1] = np.count_nonzero(sat.reshape(n, -1), axis=1)
            out["brightness"][c0:c1] = np.count_nonzero(val.reshape(n, -1), axis=1)
            gray = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
            ax = cv2.convertScaleAbs(cv2.Sobel(gray, cv2.CV_16S, 1, 0, ksize=3))
            ay = cv2.convertScaleAbs(cv2.Sobel(gray, cv2.CV_16S, 0, 1, ksize=3))
            strong = cv2.compare(cv2.add(ax, ay), np.full_like(ax, thr), cv2.CMP_GT)
            strong = cv2.bitwise_and(strong, _inner(h, w, n))  # rows across frames: no edges
            vertical = cv2.bitwise_and(strong, cv2.compare(ax, ay, cv2.CMP_GT))
            nv = np.count_nonzero(vertical.reshape(n, -1), axis=1)
            out["vertical"][c0:c1] = nv
            out["horizontal"][c0:c1] = np.count_nonzero(strong.reshape(n, -1), axis=1) - nv
        return out

    return src.cached("camera", make)


def _has_camera(layout: SensorLayout) -> bool:
    return layout.camera


def _register_hue(k: int) -> None:
    @candidate(f"hue.{k}", needs=(FRAMES,), present=_has_camera)
    def hue(src: Sources) -> np.ndarray:
        return _camera(src)["hue"][:, k]


for _k in range(10):
    _register_hue(_k)


@candidate("saturation", needs=(FRAMES,), present=_has_camera)
def saturation(src: Sources) -> np.ndarray:
    return _camera(src)["saturation"]


@candidate("brightness", needs=(FRAMES,), present=_has_camera)
def brightness(src: Sources) -> np.ndarray:
    return _camera(src)["brightness"]


@candidate("edges.vertical", needs=(FRAMES,), present=_has_camera)
def edges_vertical(src: Sources) -> np.ndarray:
    return _camera(src)["vertical"]


@candidate("edges.horizontal", needs=(FRAMES,), present=_has_camera)
def edges_horizontal(src: Sources) -> np.ndarray:
    return _camera(src)["horizontal"]


# --- laser -----------------------------------------------------------------------------------


def longest_run(beyond: np.ndarray) -> np.ndarray:
    """Per row of a (T, N) boolean array, the length of its longest run of True."""
    b = np.asarray(beyond, dtype=bool)
    if b.ndim == 1:
        b = b[None, :]
    c = np.cumsum(b, axis=1)
    last_false = np.maximum.accumulate(np.where(~b, c, 0), axis=1)
    return (c - last_false).max(axis=1, initial=0).astype(np.float64)


def _has_laser(layout: SensorLayout) -> bool:
    return layout.laser_bearings is not None


@candidate("laser.longest_segment", needs=("laser",), present=_has_laser)
def laser_longest_segment(src: Sources) -> np.ndarray:
    ranges = np.atleast_2d(src.signal("laser"))
    beyond = np.nan_to_num(ranges, nan=0.0, posinf=np.inf) > src.params.laser_threshold
    if not src.layout.laser_circular:
        runs = longest_run(beyond)
    else:
        n = beyond.shape[1]  # all round: a run may wrap past the last beam to the first
        runs = np.minimum(longest_run(np.concatenate([beyond, beyond], axis=1)), float(n))
    return np.where(_blind(ranges), np.nan, runs)


def _blind(ranges: np.ndarray) -> np.ndarray:
    """Rows of a scan with no beam known (every range NaN, REP 117's erroneous reading): a
    feature there is unknown, never a value a guard could fire on."""
    return np.all(np.isnan(ranges), axis=1)


def _bearings(src: Sources, n: int) -> np.ndarray:
    b = src.layout.laser_bearings
    if b is None or len(b) != n:
        described = "no laser" if b is None else f"{len(b)} beams"
        raise ImaError(
            f"the laser signal has {n} beams and the robot's description {described}",
            hint="learn with the description of the robot that was recorded (--robot)",
        )
    return b


def _sector(src: Sources, centre_deg: float) -> np.ndarray:
    """Median range of the known beams within ``laser_sector`` degrees of bearing
    ``centre_deg``; NaN where none of them is known."""
    ranges = np.atleast_2d(src.signal("laser"))
    bearings = _bearings(src, ranges.shape[1])

    def make() -> np.ndarray:
        off = np.remainder(bearings - math.radians(centre_deg) + math.pi, math.tau) - math.pi
        return np.flatnonzero(np.abs(off) <= math.radians(src.params.laser_sector) + 1e-9)

    cols = ranges[:, src.cached(f"sector{centre_deg}", make)]
    cap = min(src.params.laser_max, src.layout.laser_range_max)
    if cols.shape[1] == 0:  # no beam looks that way
        return np.full(ranges.shape[0], np.nan)
    cols = np.minimum(cols, cap)  # +inf (nothing in range) is the cap; NaN stays unknown
    out = np.full(cols.shape[0], np.nan)
    known = ~_blind(cols)
    out[known] = np.nanmedian(cols[known], axis=1)  # over the sector's known beams
    return out


def _sees(centre_deg: float) -> Callable[[SensorLayout], bool]:
    """Whether a robot's laser has a beam within a degree of ``centre_deg``."""

    def sees(layout: SensorLayout) -> bool:
        b = layout.laser_bearings
        if b is None:
            return False
        off = np.remainder(b - math.radians(centre_deg) + math.pi, math.tau) - math.pi
        return bool(np.any(np.abs(off) <= math.radians(1.0)))

    return sees


@candidate("laser.front", needs=("laser",), present=_sees(0.0))
def laser_front(src: Sources) -> np.ndarray:
    return _sector(src, 0.0)


@candidate("laser.left", needs=("laser",), present=_sees(90.0))
def laser_left(src: Sources) -> np.ndarray:
    return _sector(src, 90.0)


@candidate("laser.right", needs=("laser",), present=_sees(-90.0))
def laser_right(src: Sources) -> np.ndarray:
    return _sector(src, -90.0)


# --- every other sensor, component by component ---------------------------------------------

RELATIVE_ODOM = ("x", "y", "theta")
RELATIVE_DMU = ("x", "y", "z", "roll", "pitch", "yaw")
#: the DMU's velocities, accelerations and rates: the robot's own motion, what the motor command
#: does, never what announces it (salient as responses, never guards, never evidence of place)
SELF_MOTION = frozenset(f"dmu.{c}" for c in DMU_COMPONENTS if c not in RELATIVE_DMU)


def _component(
    name: str,
    signal: str,
    index: int | None,
    period: float | None,
    relative: bool = False,
    present: Callable[[SensorLayout], bool] | None = None,
) -> Candidate:
    def component(src: Sources) -> np.ndarray:
        x = src.signal(signal)
        if index is None:
            return x.reshape(-1)
        return np.atleast_2d(x)[:, index]

    return Candidate(name, component, (signal,), period, relative, present)


def _register_component(
    name: str,
    signal: str,
    index: int | None,
    period: float | None,
    relative: bool = False,
    present: Callable[[SensorLayout], bool] | None = None,
) -> None:
    c = _component(name, signal, index, period, relative, present)
    candidate(name, c.needs, c.circular, c.relative, c.present)(c.fn)


family("sonar.", lambda layout: layout.sonar, lambda i: _component(f"sonar.{i}", "sonar", i, None))
for _i, _c in enumerate(("x", "y", "theta")):
    _register_component(
        f"odom.{_c}",
        "odom",
        _i,
        2 * math.pi if _c == "theta" else None,
        _c in RELATIVE_ODOM,
        lambda layout: layout.odom,
    )


def _measures(component: str) -> Callable[[SensorLayout], bool]:
    return lambda layout: component in layout.imu


for _i, _c in enumerate(DMU_COMPONENTS):
    _register_component(
        f"dmu.{_c}",
        "dmu",
        _i,
        2 * math.pi if _c == "yaw" else None,
        _c in RELATIVE_DMU,
        _measures(_c),
    )
_register_component("compass", "compass", None, 360.0, present=lambda layout: layout.compass)
