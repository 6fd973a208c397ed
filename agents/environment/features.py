"""The live candidate features: the learner's own feature code, run on the latest readings.

An ENVIRONMENT agent: it holds the newest message of every sensor and, at the FSM's sample
period, turns them into the signals a recorded trial holds (same names, shapes and units as
:mod:`sequencer.learn.dataset` makes them: odometry yaw unwrapped, compass in [0, 360), camera
frames through the recorder's JPEG round trip) and calls
:func:`sequencer.features.candidates.compute_features` over one sample. One implementation of
every feature, offline and live, so a guard learned on
recordings sees the same numbers on the road.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Annotated, ClassVar

import numpy as np
from pydantic import Field

from ima.agent import Agent, AgentKind, Input
from ima.config import ParamError
from ima.config.types import Hz
from ima.messages import (
    Compass,
    CompressedImage,
    Dmu,
    Features,
    Image,
    LaserScan,
    Message,
    Odometry,
    RangeArray,
)
from ima.recording.images import decode_image, encode_jpeg
from sequencer.features.candidates import FeatureParams, available, compute_features, is_candidate
from sequencer.learn.dataset import SIGNALS

LIVE_SIGNALS = ("laser", "sonar", "odom", "dmu", "compass")


class FeaturesAgent(Agent):
    """Sensors in (latest of each), ``features`` (every available candidate) out at ``rate``."""

    kind = AgentKind.ENVIRONMENT
    inputs: ClassVar[dict[str, Input]] = {
        "laser": Input(LaserScan),
        "sonar": Input(RangeArray),
        "odom": Input(Odometry),
        "dmu": Input(Dmu),
        "compass": Input(Compass),
        "camera": Input(Message),  # Image from the simulator, CompressedImage from a camera
    }
    outputs: ClassVar[dict[str, type[Message]]] = {"features": Features}

    @dataclass
    class Params:
        """``rate`` is 1 / tau of the FSM (3 Hz, as the thesis logged); ``names`` limits the
        features computed (all available ones when empty); ``jpeg_quality`` repeats the
        recorder's compression on raw frames (0: use them as they come)."""

        rate: Hz = 3.0
        names: list[str] = field(default_factory=list)
        jpeg_quality: Annotated[int, Field(ge=0, le=100)] = 90

        def __post_init__(self) -> None:
            for i, n in enumerate(self.names):
                if not is_candidate(n):
                    raise ParamError(f"unknown candidate feature '{n}'", f"names[{i}]")

    def setup(self) -> None:
        self._theta: float | None = None  # odometry yaw, unwrapped as the dataset does
        self.samples = 0

    def on_odom(self, msg: Odometry) -> None:
        if self._theta is None:
            self._theta = msg.theta
        else:
            self._theta += math.remainder(msg.theta - self._theta, 2 * math.pi)

    def signals(self) -> tuple[dict[str, np.ndarray], np.ndarray | None]:
        """The latest readings as one-sample trial signals, and the frame (1, H, W, 3).

        Each message becomes a signal row by the same extraction the recordings are loaded
        with (:data:`~sequencer.learn.dataset.SIGNALS`), so live and offline features see one
        input."""
        s: dict[str, np.ndarray] = {}
        for name in LIVE_SIGNALS:
            _, cls, extract = SIGNALS[name]
            msg = self.latest.get(name)
            if isinstance(msg, cls):
                s[name] = np.atleast_1d(np.asarray(extract(msg), dtype=np.float64))[None, :]
        if "odom" in s:
            if self._theta is None:
                del s["odom"]
            else:
                s["odom"][0, 2] = self._theta
        if "compass" in s:
            s["compass"] = np.mod(s["compass"][0], 360.0)
        return s, self._frame()

    def _frame(self) -> np.ndarray | None:
        cam = self.latest.get("camera")
        if isinstance(cam, CompressedImage):
            rgb = decode_image(cam)
        elif isinstance(cam, Image) and cam.data.ndim == 3 and cam.data.size:
            rgb = np.asarray(cam.data, dtype=np.uint8)
            if self.params.jpeg_quality:
                rgb = decode_image(encode_jpeg(rgb, quality=self.params.jpeg_quality))
        else:
            return None
        return rgb[None, ...]

    def tick(self) -> None:
        signals, frames = self.signals()
        if not signals and frames is None:
            return  # nothing heard yet
        names = self.params.names or None
        if names is not None:
            have = set(available(signals, frames is not None))
            names = [n for n in names if n in have]
        table = compute_features(signals, frames, names, FeatureParams())
        self.samples += 1
        values = np.array([float(v[0]) for v in table.values.values()], dtype=np.float64)
        self.publish("features", Features(names=table.names, values=values))
