"""The mean demonstration of a taught route, stored beside its FSM file as ``exemplar.npz``.

The FSM file holds the learned chain, not the demonstrations themselves. Evaluation measures path
deviation against the mean demonstrated path, and the baselines a user would otherwise try (an
open-loop replay, odometry teach-and-repeat) follow it:

* the **mean demonstrated path**: the teach trials' ground-truth poses, and their odometry
  relative to where each trial set off, time-normalised episode by episode like the features and
  averaged (heading by the circular mean). A real robot has no ground truth: its path is its
  odometry, in the odom frame (``frame: odom``), put down at the trial's recorded start when its
  metadata has one (``frame: world``). The ground truth serves evaluation only; nothing learned
  reads it;
* the **mean motor commands** (v, omega) at the sample period, which an open-loop replay plays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ima.errors import ImaError
from ima.geometry import circular_mean
from sequencer.learn.normalise import resample

if TYPE_CHECKING:
    from sequencer.learn.pipeline import LearnResult

EXEMPLAR_FILE = "exemplar.npz"
_PERIODS = np.array([np.nan, np.nan, 2 * np.pi])  # x, y linear; theta circular


@dataclass(frozen=True)
class ExemplarPath:
    """The mean demonstration: ``path`` (L, 3) poses in ``frame`` (``world``: the teach world,
    ``odom``: the first trial's odometry frame, when no trial knew where it was), ``path_odom``
    (L, 3) odometry relative to the start, ``motor`` (L, 2) commands, one row per ``tau``."""

    world: str
    route: str
    tau: float
    route_start: tuple[float, float, float]
    path: np.ndarray
    path_odom: np.ndarray
    motor: np.ndarray
    offsets: tuple[int, ...]  # first row of each episode
    frame: str = "world"

    @property
    def episodes(self) -> int:
        return len(self.offsets)

    def episode(self, k: int) -> slice:
        """Rows of episode ``k`` (0-based)."""
        stop = self.offsets[k + 1] if k + 1 < len(self.offsets) else len(self.path)
        return slice(self.offsets[k], stop)

    def row(self, k: int, fraction: float) -> int:
        """The row ``fraction`` of the way along episode ``k`` (0-based): where a profile's
        place (:meth:`~sequencer.fsm.runtime.FsmRuntime.locate`) lies on the mean path."""
        rows = self.episode(k)
        n = rows.stop - rows.start
        return int(min(rows.stop - 1, rows.start + round(float(np.clip(fraction, 0, 1)) * n)))

    def in_world(self, start: tuple[float, float, float]) -> np.ndarray:
        """The mean path moved onto a route that starts at ``start`` (another floor's route 1):
        the same path relative to the route's start pose."""
        rel = relative(self.route_start, self.path)
        return compose(start, rel)


def relative(origin: tuple[float, float, float] | np.ndarray, poses: np.ndarray) -> np.ndarray:
    """Poses (N, 3) expressed in the frame of ``origin``."""
    x0, y0, t0 = (float(v) for v in origin)
    p = np.asarray(poses, dtype=float).reshape(-1, 3)
    c, s = math.cos(t0), math.sin(t0)
    dx, dy = p[:, 0] - x0, p[:, 1] - y0
    return np.column_stack([c * dx + s * dy, -s * dx + c * dy, p[:, 2] - t0])


def compose(origin: tuple[float, float, float] | np.ndarray, poses: np.ndarray) -> np.ndarray:
    """Poses (N, 3) given in the frame of ``origin``, expressed in origin's parent frame."""
    x0, y0, t0 = (float(v) for v in origin)
    p = np.asarray(poses, dtype=float).reshape(-1, 3)
    c, s = math.cos(t0), math.sin(t0)
    return np.column_stack(
        [x0 + c * p[:, 0] - s * p[:, 1], y0 + s * p[:, 0] + c * p[:, 1], p[:, 2] + t0]
    )


def _mean_poses(stack: np.ndarray) -> np.ndarray:
    """Mean over axis 0 of (M, L, 3) poses; heading circular, then unwrapped along the path."""
    out = stack.mean(axis=0)
    out[:, 2] = np.unwrap(circular_mean(stack[:, :, 2], 2 * np.pi, axis=0))
    return out


def exemplar_path(result: LearnResult) -> ExemplarPath:
    """The mean demonstrated path and motor profile of a learned route."""
    norm = result.normalised
    lengths = norm.lengths
    poses, odoms = [], []
    frame = "world"
    odom_start: np.ndarray | None = None
    for name, eps in result.alignment.episodes.items():
        trial = result.trials[name]
        a0 = eps[0][0]
        odom = trial.signals.get("odom")
        pose = trial.signals.get("pose")
        if odom is None and pose is None:
            raise ImaError(
                f"trial '{name}' has neither 'odom' nor 'pose': no path to follow",
                hint="record the odometry (and in simulation the ground-truth pose)",
            )
        if pose is None:  # a real robot: the odometry, put down at the recorded start if any
            assert odom is not None  # one of the two is there (checked above)
            start = trial.metadata.get("start") or trial.metadata.get("route_start")
            if start is None:
                frame = "odom"
                pose = np.asarray(odom, dtype=float)
            else:
                pose = compose(start, relative(odom[a0], odom))
        src = np.asarray(odom if odom is not None else pose, dtype=float)
        if odom_start is None:
            odom_start = src[a0]
        rel = relative(src[a0], src)
        cut = [(a, b) for a, b in eps]
        poses.append(_normalised(np.asarray(pose, dtype=float), cut, lengths))
        odoms.append(_normalised(rel, cut, lengths))
    first = next(iter(result.alignment.episodes))
    meta = result.trials[first].metadata
    route_start = meta.get("route_start") if frame == "world" else None
    path_odom = _mean_poses(np.stack(odoms))
    if frame == "odom":  # each trial from where it set off, laid in the first one's odom frame
        assert odom_start is not None
        path = compose(odom_start, path_odom)
    else:
        path = _mean_poses(np.stack(poses))
    if route_start is None:
        route_start = path[0]
    return ExemplarPath(
        world=str(meta.get("world", "")),
        route=str(meta.get("route", "")),
        tau=float(result.trials[first].tau),
        route_start=tuple(float(v) for v in route_start),  # type: ignore[arg-type]
        path=path,
        path_odom=path_odom,
        motor=np.asarray(result.exemplar.motor, dtype=float),
        offsets=tuple(int(o) for o in norm.offsets),
        frame=frame,
    )


def _normalised(x: np.ndarray, eps: list[tuple[int, int]], lengths: tuple[int, ...]) -> np.ndarray:
    return np.concatenate(
        [resample(x[a:b], n, "linear", _PERIODS) for (a, b), n in zip(eps, lengths, strict=True)]
    )


def write_exemplar(folder: str | Path, ex: ExemplarPath) -> Path:
    """``exemplar.npz`` in the model folder (next to ``fsm.yaml``)."""
    path = Path(folder) / EXEMPLAR_FILE
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(
        path,
        world=np.array(ex.world),
        route=np.array(ex.route),
        tau=np.array(ex.tau),
        route_start=np.asarray(ex.route_start, dtype=float),
        path=ex.path,
        path_odom=ex.path_odom,
        motor=ex.motor,
        offsets=np.asarray(ex.offsets, dtype=int),
        frame=np.array(ex.frame),
    )
    return path


def read_exemplar(path: str | Path) -> ExemplarPath:
    """The stored mean demonstration; a folder means its ``exemplar.npz``."""
    path = Path(path)
    if path.is_dir():
        path = path / EXEMPLAR_FILE
    if not path.exists():
        raise ImaError(
            "no mean demonstration (exemplar.npz) in the model folder",
            file=path,
            hint="learn the route with `ima learn`, which writes it beside fsm.yaml",
        )
    try:
        with np.load(path, allow_pickle=False) as z:
            ex = ExemplarPath(
                world=str(z["world"]),
                route=str(z["route"]),
                tau=float(z["tau"]),
                route_start=tuple(float(v) for v in z["route_start"]),  # type: ignore[arg-type]
                path=np.asarray(z["path"], dtype=float),
                path_odom=np.asarray(z["path_odom"], dtype=float),
                motor=np.asarray(z["motor"], dtype=float),
                offsets=tuple(int(o) for o in z["offsets"]),
                frame=str(z["frame"]) if "frame" in z.files else "world",
            )
    except (KeyError, ValueError, OSError) as exc:
        raise ImaError(f"damaged exemplar file: {exc}", file=path) from None
    if ex.path.ndim != 2 or ex.path.shape[1] != 3 or len(ex.path) != len(ex.motor):
        raise ImaError("exemplar file: path and motor shapes disagree", file=path)
    return ex
