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

``laser.longest_segment`` is the longest run of consecutive beams beyond ``laser_threshold``
(the thesis: 3 m), in beams. Not in the thesis, added because its set gives no trigger that fires
at a consistent *place*: ``laser.front``, ``laser.left`` and ``laser.right``, the median range of
the beams within ``laser_sector`` of straight ahead, of 90 degrees left and of 90 degrees right,
capped at ``laser_max``. The range ahead is the distance to the wall that ends the corridor, a
monotonic function of position along it; a side range jumps where a side corridor opens. A
level crossing of either happens at the same place whatever the operator's speed or timing.

Every other sensor contributes each component on its own. Headings are declared circular
(``compass`` period 360, ``odom.theta`` / ``dmu.yaw`` period 2 pi).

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
    laser_sector: int = 5
    laser_max: float = 8.0


@dataclass(frozen=True)
class Candidate:
    name: str
    fn: Callable[[Sources], np.ndarray]
    needs: tuple[str, ...]
    circular: float | None
    relative: bool = False


_REGISTRY: dict[str, Candidate] = {}


def candidate(
    name: str, needs: tuple[str, ...] = (), circular: float | None = None, relative: bool = False
) -> Callable[[Callable[[Sources], np.ndarray]], Callable[[Sources], np.ndarray]]:
    """Register ``fn(sources) -> (T,)`` as candidate ``name``; ``circular`` is its period,
    ``relative`` marks an integrated quantity whose zero is wherever the robot started."""

    def register(fn: Callable[[Sources], np.ndarray]) -> Callable[[Sources], np.ndarray]:
        if name in _REGISTRY:
            raise ValueError(f"candidate feature '{name}' registered twice")
        _REGISTRY[name] = Candidate(name, fn, tuple(needs), circular, relative)
        return fn

    return register


def candidates() -> dict[str, Candidate]:
    return dict(_REGISTRY)


def is_candidate(name: str) -> bool:
    return name in _REGISTRY


def period_of(name: str) -> float | None:
    """The circular period of a registered candidate (None for a linear one)."""
    return _REGISTRY[name].circular


def is_relative(name: str) -> bool:
    """Whether a registered candidate is relative (guarded only as a change since entry)."""
    return _REGISTRY[name].relative


@dataclass
class Sources:
    """What candidates read: the raw signals, the frames, the parameters, and a per-call cache."""

    signals: Mapping[str, np.ndarray]
    frames: np.ndarray | None
    params: FeatureParams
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


def available(signals: Iterable[str], has_frames: bool) -> list[str]:
    """Candidates whose every need is present."""
    have = set(signals) | ({FRAMES} if has_frames else set())
    return [c.name for c in _REGISTRY.values() if set(c.needs) <= have]


def compute_features(
    signals: Mapping[str, np.ndarray],
    frames: np.ndarray | None = None,
    names: Iterable[str] | None = None,
    params: FeatureParams | None = None,
) -> FeatureTable:
    """Evaluate candidates over T samples; all available ones when ``names`` is None.

    A requested name that is not registered, or whose signal is missing, is an :class:`ImaError`.
    """
    if names is None:
        wanted = available(signals, frames is not None)
    else:
        wanted = list(names)
        for n in wanted:
            if n not in _REGISTRY:
                raise ImaError(
                    f"unknown candidate feature '{n}'",
                    hint=f"registered: {', '.join(sorted(_REGISTRY)[:8])}, ...",
                )
            missing = [s for s in _REGISTRY[n].needs if s not in signals and s != FRAMES]
            if FRAMES in _REGISTRY[n].needs and frames is None:
                missing.append("camera frames")
            if missing:
                raise ImaError(
                    f"feature '{n}' needs {', '.join(missing)}, which the recording lacks",
                    key=n,
                    hint="record that sensor or leave the feature out",
                )
    src = Sources(signals, frames, params or FeatureParams())
    values: dict[str, np.ndarray] = {}
    periods: dict[str, float | None] = {}
    for n in wanted:
        c = _REGISTRY[n]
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
            strong = cv2.compare(cv2.add(ax, ay), thr, cv2.CMP_GT)
            strong = cv2.bitwise_and(strong, _inner(h, w, n))  # rows across frames: no edges
            vertical = cv2.bitwise_and(strong, cv2.compare(ax, ay, cv2.CMP_GT))
            nv = np.count_nonzero(vertical.reshape(n, -1), axis=1)
            out["vertical"][c0:c1] = nv
            out["horizontal"][c0:c1] = np.count_nonzero(strong.reshape(n, -1), axis=1) - nv
        return out

    return src.cached("camera", make)


def _register_hue(k: int) -> None:
    @candidate(f"hue.{k}", needs=(FRAMES,))
    def hue(src: Sources) -> np.ndarray:
        return _camera(src)["hue"][:, k]


for _k in range(10):
    _register_hue(_k)


@candidate("saturation", needs=(FRAMES,))
def saturation(src: Sources) -> np.ndarray:
    return _camera(src)["saturation"]


@candidate("brightness", needs=(FRAMES,))
def brightness(src: Sources) -> np.ndarray:
    return _camera(src)["brightness"]


@candidate("edges.vertical", needs=(FRAMES,))
def edges_vertical(src: Sources) -> np.ndarray:
    return _camera(src)["vertical"]


@candidate("edges.horizontal", needs=(FRAMES,))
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


@candidate("laser.longest_segment", needs=("laser",))
def laser_longest_segment(src: Sources) -> np.ndarray:
    ranges = np.atleast_2d(src.signal("laser"))
    return longest_run(np.nan_to_num(ranges, nan=0.0, posinf=np.inf) > src.params.laser_threshold)


def _sector(src: Sources, centre: int) -> np.ndarray:
    ranges = np.atleast_2d(src.signal("laser"))
    w = src.params.laser_sector
    cols = ranges[:, max(0, centre - w) : min(ranges.shape[1], centre + w + 1)]
    cols = np.minimum(np.nan_to_num(cols, nan=src.params.laser_max), src.params.laser_max)
    return np.median(cols, axis=1)


@candidate("laser.front", needs=("laser",))
def laser_front(src: Sources) -> np.ndarray:
    return _sector(src, np.atleast_2d(src.signal("laser")).shape[1] // 2)


@candidate("laser.left", needs=("laser",))
def laser_left(src: Sources) -> np.ndarray:
    return _sector(src, np.atleast_2d(src.signal("laser")).shape[1] - 1)


@candidate("laser.right", needs=("laser",))
def laser_right(src: Sources) -> np.ndarray:
    return _sector(src, 0)


# --- every other sensor, component by component ---------------------------------------------

RELATIVE_ODOM = ("x", "y", "theta")
RELATIVE_DMU = ("x", "y", "z", "roll", "pitch", "yaw")


def _register_component(
    name: str, signal: str, index: int | None, period: float | None, relative: bool = False
) -> None:
    @candidate(name, needs=(signal,), circular=period, relative=relative)
    def component(src: Sources) -> np.ndarray:
        x = src.signal(signal)
        if index is None:
            return x.reshape(-1)
        return np.atleast_2d(x)[:, index]


for _i in range(17):
    _register_component(f"sonar.{_i}", "sonar", _i, None)
for _i, _c in enumerate(("x", "y", "theta")):
    _register_component(
        f"odom.{_c}", "odom", _i, 2 * math.pi if _c == "theta" else None, _c in RELATIVE_ODOM
    )
for _i, _c in enumerate(DMU_COMPONENTS):
    _register_component(
        f"dmu.{_c}", "dmu", _i, 2 * math.pi if _c == "yaw" else None, _c in RELATIVE_DMU
    )
_register_component("compass", "compass", None, 360.0)
