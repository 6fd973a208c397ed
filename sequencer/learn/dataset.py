"""From a folder of trial recordings to :class:`~sequencer.learn.trial.Trial` objects on one time
base.

Which topic holds which signal comes from the description of the robot that was recorded
(written into the recording's metadata; Scooter's when a file names none). Each message becomes
a row by :mod:`sequencer.features.signals`, the mapping the live features agent uses too. Each
signal is resampled onto ``t0 + k * tau`` by zero-order hold: a tick takes the last sample at or
before it, as the thesis's 3 Hz logger did. Nothing is interpolated, so a heading that wraps
from 359 to 0 degrees never passes through 180 on the way; odometry and ground-truth yaw are
unwrapped so the angle is continuous along the trial. ``t0`` is the first instant
every signal has a sample; the trial ends at the last sample of any signal.

A signal that falls silent for longer than ``max_gap`` (or starts or stops that much away from
the others) is an error naming the trial, the signal and the time: aligning across such a hole
would quietly repeat a stale reading for seconds.

A file of the folder that is not a trial (empty, not MCAP, or an MCAP that no ima recorder
wrote: import those with ``ima import``) is skipped with a warning naming it, so one stray file
does not keep the intact trials from being learned. Each trial carries its robot's
:class:`~sequencer.features.candidates.SensorLayout` in its metadata (``sensor_layout``): the
candidate features are those its sensors give.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from ima.config import validate
from ima.errors import ImaError, ImaWarning
from ima.messages import CompressedImage, Image
from ima.recording import NotATrial, Recording, image_rgb, read_recording
from ima.robot import Robot, load_robot
from sequencer.features.candidates import SensorLayout
from sequencer.features.signals import SignalStream, recorded_topics
from sequencer.learn.trial import Trial

#: the signals a trial may hold, in this order (streams of :mod:`sequencer.features.signals`)
SIGNALS = ("cmd", "teleop", "laser", "sonar", "odom", "dmu", "compass", "pose")
FRAMES = "frames"
DEFAULT_ROBOT = "scooter"  # the robot of a recording that names none
_EPS = 1e-6  # a tick this close after a sample's stamp still sees it (float stamps)


def load_trials(
    folder: str | Path,
    tau: float = 1 / 3,
    max_gap: float = 1.0,
    require: Iterable[str] = ("cmd",),
    frames: bool = True,
    allow_incomplete: bool = True,
    robot: Robot | str | None = None,
) -> list[Trial]:
    """Every ``trial_*.mcap`` in ``folder``, sorted by name, as aligned trials; ``robot``
    (a description, a built-in's name or a file) overrides the one each recording names."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ImaError("no such data folder", file=folder, hint="give the folder of trial_*.mcap")
    paths = sorted(folder.glob("trial_*.mcap"))
    if not paths:
        raise ImaError(
            "no trial_*.mcap recordings in the folder",
            file=folder,
            hint="record trials with `ima teach ... --out` first",
        )
    trials = []
    for p in paths:
        try:
            trials.append(load_trial(p, tau, max_gap, require, frames, allow_incomplete, robot))
        except NotATrial as exc:
            warnings.warn(f"{p}: skipped, {exc.what}", ImaWarning, stacklevel=2)
    if not trials:
        raise ImaError(
            f"none of the {len(paths)} trial_*.mcap file(s) in the folder is a trial recording",
            file=folder,
            hint="record trials with `ima teach`, or bring ROS 2 / Foxglove recordings in with "
            "`ima import SOURCE... --robot NAME --out DIR`",
        )
    return trials


def load_trial(
    path: str | Path,
    tau: float = 1 / 3,
    max_gap: float = 1.0,
    require: Iterable[str] = ("cmd",),
    frames: bool = True,
    allow_incomplete: bool = True,
    robot: Robot | str | None = None,
) -> Trial:
    """One recording as a trial; see :func:`load_trials`. A file that is not a trial recording
    raises :class:`~ima.recording.NotATrial`."""
    path = Path(path)
    given = load_robot(robot) if isinstance(robot, (str, Path)) else robot
    require = tuple(require)
    if not tau > 0 or not max_gap > 0:
        raise ImaError(f"tau ({tau}) and max_gap ({max_gap}) must be positive seconds")
    unknown = [r for r in require if r not in SIGNALS and r != FRAMES]
    if unknown:
        known = ", ".join([*SIGNALS, FRAMES])
        raise ImaError(f"unknown required signal(s) {unknown}", hint=f"known: {known}")

    def robot_of(metadata: dict[str, Any]) -> Robot:
        return given if given is not None else recorded_robot(metadata, path)

    def wanted(metadata: dict[str, Any]) -> list[str]:
        chosen = recorded_topics(robot_of(metadata))
        keep = [chosen[s] for s in SIGNALS if s in chosen]
        if (frames or FRAMES in require) and "camera" in chosen:
            keep.append(chosen["camera"])
        return keep

    if path.is_file() and path.stat().st_size == 0:
        raise NotATrial("an empty file (0 bytes)", file=path)
    rec = read_recording(path, wanted)
    if not rec.trial:
        raise NotATrial(
            "an MCAP file no ima recorder wrote (it has no 'ima.trial' record)",
            file=path,
            hint=f"bring it in with `ima import {path} --robot NAME --out DIR`",
        )
    trial_robot = robot_of(rec.metadata)
    topics = recorded_topics(trial_robot)
    if not rec.complete:
        if not allow_incomplete:
            raise ImaError(
                f"incomplete recording: {rec.damage}",
                file=path,
                hint="re-record the trial or pass allow_incomplete=True",
            )
        warnings.warn(
            f"{path}: incomplete recording ({rec.damage}); using what was written",
            ImaWarning,
            stacklevel=2,
        )
    series = _series(rec, topics, require, path)
    camera_topic = topics.get("camera")
    camera = _camera(rec, camera_topic) if frames and camera_topic else None
    if camera is None and FRAMES in require:
        raise ImaError(f"trial '{rec.name}' has no camera frames on {camera_topic}", file=path)
    stamps = {name: s for name, (s, _) in series.items()}
    if camera is not None:
        stamps[FRAMES] = camera[0]
    if not stamps:
        raise ImaError(f"trial '{rec.name}' holds none of the signals {[*SIGNALS]}", file=path)
    t0, t_end = _time_base(stamps, path, max_gap)
    ticks = t0 + tau * np.arange(int(np.floor((t_end - t0) / tau + _EPS)) + 1)
    signals = {name: values[_hold(s, ticks)] for name, (s, values) in series.items()}
    images = None if camera is None else _frames(rec, camera, ticks, path, str(camera_topic))
    metadata: dict[str, Any] = {
        **rec.metadata,
        "path": str(path),
        "complete": rec.complete,
        "damage": rec.damage,
        "gaps": rec.gaps,
        "end": rec.end,
        "robot": trial_robot.name,
        "sensor_layout": SensorLayout.of(trial_robot),
    }
    return Trial(rec.name, tau, signals, images, metadata, t0=float(t0))


def recorded_robot(metadata: dict[str, Any], path: str | Path) -> Robot:
    """The robot a recording says it was made with: its description as written into the file,
    else the built-in robot it names, else Scooter."""
    described = metadata.get("robot_description")
    if isinstance(described, dict):
        return validate(Robot, described, file=path)
    name = metadata.get("robot", DEFAULT_ROBOT)
    return load_robot(name if isinstance(name, str) and name else DEFAULT_ROBOT)


def _series(
    rec: Recording, topics: dict[str, str], require: tuple[str, ...], path: Path
) -> dict[str, Any]:
    """Per signal: (stamps, values) sorted by stamp, headings continuous."""
    out: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for name in SIGNALS:
        topic = topics.get(name)
        stream = SignalStream(name)
        msgs = (
            [m for m in rec.messages.get(topic, []) if isinstance(m, stream.type)] if topic else []
        )
        if not msgs:
            if name in require:
                present = ", ".join(t for t in rec.topics if rec.log_times[t].size) or "none"
                raise ImaError(
                    f"trial '{rec.name}' has no '{name}' signal (topic {topic})",
                    file=path,
                    key=topic,
                    hint=f"topics present: {present}",
                )
            continue
        msgs.sort(key=lambda m: m.header.stamp)
        stamps = np.array([m.header.stamp for m in msgs], dtype=float)
        out[name] = (stamps, stream.rows(msgs))
    return out


def _time_base(stamps: dict[str, np.ndarray], path: Path, max_gap: float) -> tuple[float, float]:
    first = min(s[0] for s in stamps.values())
    t0 = max(s[0] for s in stamps.values())
    t_end = max(s[-1] for s in stamps.values())
    for name, s in stamps.items():
        _check_gaps(path, name, s, first, t_end, max_gap)
    return t0, t_end


def _check_gaps(
    path: Path, name: str, stamps: np.ndarray, first: float, t_end: float, max_gap: float
) -> None:
    edges = np.concatenate([[first], stamps, [t_end]])
    holes = np.diff(edges)
    worst = int(np.argmax(holes))
    if holes[worst] > max_gap:
        start = edges[worst] - first
        raise ImaError(
            f"trial '{path.stem}': signal '{name}' has no sample for {holes[worst]:.2f} s "
            f"from t={start:.2f} s (into the trial)",
            file=path,
            key=name,
            hint=f"max_gap is {max_gap} s; re-record the trial or raise max_gap",
        )


def _hold(stamps: np.ndarray, ticks: np.ndarray) -> np.ndarray:
    """Index of the last sample at or before each tick (zero-order hold)."""
    return np.clip(np.searchsorted(stamps, ticks + _EPS, side="right") - 1, 0, len(stamps) - 1)


def _camera(rec: Recording, topic: str) -> tuple[np.ndarray, list[CompressedImage | Image]] | None:
    msgs = [m for m in rec.messages.get(topic, []) if isinstance(m, (CompressedImage, Image))]
    if not msgs:
        return None
    msgs.sort(key=lambda m: m.header.stamp)
    return np.array([m.header.stamp for m in msgs], dtype=float), msgs


def _frames(
    rec: Recording,
    camera: tuple[np.ndarray, list[CompressedImage | Image]],
    ticks: np.ndarray,
    path: Path,
    topic: str,
) -> np.ndarray:
    """The frame held at each tick, each JPEG decoded once."""
    stamps, msgs = camera
    picked = _hold(stamps, ticks)
    decoded = {int(i): image_rgb(msgs[i]) for i in np.unique(picked)}
    shapes = {f.shape for f in decoded.values()}
    if len(shapes) != 1:
        raise ImaError(
            f"trial '{rec.name}': camera frames change size {sorted(shapes)}",
            file=path,
            key=topic,
        )
    return np.stack([decoded[int(i)] for i in picked])
