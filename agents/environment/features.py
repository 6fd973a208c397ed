"""The live candidate features: the learner's own feature code, run on the latest readings.

An ENVIRONMENT agent: every message of the robot's sensors becomes a row of its signal by
:mod:`sequencer.features.signals`, exactly as a recording does when it is loaded (odometry yaw
unwrapped, compass in [0, 360)); at the FSM's sample period the newest rows, with the camera
frame through the recorder's JPEG round trip, go through
:func:`sequencer.features.candidates.compute_features` as one sample. One implementation of
every feature, offline and live, so a guard learned on recordings sees the same numbers on the
road.
"""

from __future__ import annotations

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
from ima.robot import load_robot
from sequencer.features.candidates import (
    FeatureParams,
    SensorLayout,
    available,
    compute_features,
    is_candidate,
)
from sequencer.features.signals import SignalStream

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
        """``robot`` says which sensors there are; ``rate`` is 1 / tau of the FSM (3 Hz, as the
        thesis logged); ``names`` limits the features computed (all available ones when
        empty); ``jpeg_quality`` repeats the recorder's compression on raw frames (0: use them
        as they come)."""

        robot: str = "scooter"
        rate: Hz = 3.0
        names: list[str] = field(default_factory=list)
        jpeg_quality: Annotated[int, Field(ge=0, le=100)] = 90

        def __post_init__(self) -> None:
            for i, n in enumerate(self.names):
                if not is_candidate(n):
                    raise ParamError(f"unknown candidate feature '{n}'", f"names[{i}]")

    def setup(self) -> None:
        self.robot = robot = load_robot(self.params.robot)
        present = robot.present
        self.layout = SensorLayout.of(robot)  # which candidates the robot's sensors give
        self.streams = {n: SignalStream(n) for n in LIVE_SIGNALS if n in present}
        self.rows: dict[str, np.ndarray] = {}
        self.samples = 0

    def check(self, name: str, msg: Message) -> str | None:
        """Drop a scan or sweep whose length is not the robot's beam or transducer count: the
        feature code indexes beams by the description."""
        why = super().check(name, msg)
        laser, sonar = self.robot.sensors.laser, self.robot.sensors.sonar
        if why is None and isinstance(msg, LaserScan) and laser is not None:
            n = laser.beams
        elif why is None and isinstance(msg, RangeArray) and sonar is not None:
            n = len(sonar.transducers)
        else:
            return why
        if np.size(msg.ranges) != n:
            why = f"{np.size(msg.ranges)} ranges where the robot's {name} has {n}"
        return why

    def on_input(self, name: str, msg: Message) -> None:
        stream = self.streams.get(name)
        if stream is not None and isinstance(msg, stream.type):
            self.rows[name] = stream.row(msg)  # every message: headings stay continuous

    def signals(self) -> tuple[dict[str, np.ndarray], np.ndarray | None]:
        """The latest readings as one-sample trial signals, and the frame (1, H, W, 3): each
        message made a row by :mod:`sequencer.features.signals`, as the recordings are."""
        return {n: row[None, ...] for n, row in self.rows.items()}, self._frame()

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
            have = set(available(signals, frames is not None, self.layout))
            names = [n for n in names if n in have]
        table = compute_features(signals, frames, names, FeatureParams(), self.layout)
        self.samples += 1
        values = np.array([float(v[0]) for v in table.values.values()], dtype=np.float64)
        self.publish("features", Features(names=table.names, values=values))
