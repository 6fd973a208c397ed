"""The recorder agent: every topic of a teaching trial into one MCAP file.

Teaching (thesis Ch. VI, step 1) needs every sensor and every command of a trial, sample for
sample, so each input is a deep ``queue``. Each stream is written under the topic the robot's
description gives it (and the description itself goes into the trial's metadata, so the file
says which robot made it): a reflex may skip to the newest scan, the recorder must
not. Camera frames arrive raw (``Image`` rgb8) and are stored as JPEG. The writer checks every
topic's sequence numbers, so a message lost on the way is written down as a gap, never a silent
hole. A clean teardown closes the file (complete); a killed recorder leaves a file that reads up
to its last flushed chunk and is flagged incomplete.

For a ROS or Foxglove user the file is complete: the transform tree (``world -> odom ->
base_link -> each sensor``, :mod:`ima.recording.transforms`) is written beside the streams, and
log times are on the wall-clock epoch (the graph's time at setup is the wall-clock time then)
with each message's own stamp, the simulated time, kept in it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Annotated, Any, ClassVar

from pydantic import Field

from ima.agent import Agent, AgentKind, Input
from ima.config import to_plain
from ima.config.types import Count, PositiveSeconds, Seed
from ima.errors import ImaError
from ima.messages import (
    Compass,
    CompressedImage,
    Contact,
    Dmu,
    Header,
    Image,
    LaserScan,
    Message,
    Odometry,
    Pose2D,
    RangeArray,
    Twist,
)
from ima.recording import FrameTransforms, RecordingWriter, encode_jpeg
from ima.recording.transforms import (
    TF_STATIC_TOPIC,
    TF_TOPIC,
    TransformTree,
    static_transforms,
)
from ima.robot import load_robot
from sequencer.features.signals import recorded_topics

QUEUE_DEPTH = 100_000  # far more than a trial's backlog can reach: nothing is dropped here

#: input name -> message type; each is written under its topic in the robot's description
#: (the simulator's ground truth under /pose and /contact).
RECORDED: dict[str, type[Message]] = {
    "cmd": Twist,
    "teleop": Twist,
    "laser": LaserScan,
    "sonar": RangeArray,
    "odom": Odometry,
    "dmu": Dmu,
    "compass": Compass,
    "camera": Message,  # Image (rgb8, compressed here) or an already compressed frame
    "pose": Pose2D,
    "contact": Contact,
}


class RecorderAgent(Agent):
    """Writes each message it receives under its stream's topic in the trial's MCAP file."""

    kind = AgentKind.SEQUENCE
    inputs: ClassVar[dict[str, Input]] = {
        name: Input(tp, policy="queue", depth=QUEUE_DEPTH) for name, tp in RECORDED.items()
    }

    @dataclass
    class Params:
        path: str = "trial_000.mcap"
        robot: str = "scooter"
        world: str = ""
        route: str = ""
        lighting: str = ""
        seed: Seed = 0
        operator: str = ""
        trial: Count = 0
        sample_period: PositiveSeconds = 1.0 / 3.0
        metadata: dict[str, Any] = field(default_factory=dict)  # anything else about the trial
        jpeg_quality: Annotated[int, Field(ge=1, le=100)] = 90
        flush_period: PositiveSeconds = 1.0  # s of log time between flushes: what a kill loses
        log_epoch: Annotated[float, Field(ge=0)] | None = None  # s; None: from the wall clock
        transforms: bool = True  # write the transform tree (/tf, /tf_static)

    def setup(self) -> None:
        p = self.params
        robot = load_robot(p.robot)
        self.topics = recorded_topics(robot)
        meta = {
            "robot": robot.name,
            "robot_description": to_plain(robot),
            "world": p.world,
            "route": p.route,
            "lighting": p.lighting,
            "seed": p.seed,
            "operator": p.operator,
            "trial": p.trial,
            "sample_period": p.sample_period,
            **p.metadata,
        }
        epoch = p.log_epoch if p.log_epoch is not None else self._wall_epoch()
        self.writer = RecordingWriter(p.path, meta, flush_period=p.flush_period, epoch=epoch)
        for name, sensor in robot.present.items():  # a sensor silent past 3 periods is a gap
            self.writer.expect(self.topics.get(name, f"/{name}"), 1.0 / sensor.rate)
        self.received = 0
        self.robot = robot
        self._tree = TransformTree(robot) if p.transforms else None
        self._static_written = not p.transforms

    def _wall_epoch(self) -> float:
        """Wall-clock time at graph time 0: the offset of a simulated clock, 0 for a graph
        that runs on the wall clock already."""
        offset = time.time() - self.now()
        return offset if offset > 1.0 else 0.0

    def on_input(self, name: str, msg: Message) -> None:
        if name == "camera":
            if isinstance(msg, Image):
                if msg.encoding != "rgb8":
                    raise ImaError(
                        f"camera frame encoding '{msg.encoding}' is not rgb8",
                        key=f"{self.name}.camera",
                        hint="the recorder compresses rgb8 frames to JPEG",
                    )
                msg = encode_jpeg(msg.data, msg.header, self.params.jpeg_quality)
            elif not isinstance(msg, CompressedImage):
                raise ImaError(
                    f"camera input got a {msg.type_name}, not an Image or CompressedImage",
                    key=f"{self.name}.camera",
                )
        self.received += 1
        if not self._static_written:
            self._static_written = True
            static = static_transforms(self.robot)
            self._transforms(TF_STATIC_TOPIC, msg.header.stamp, static)
        self.writer.write(self.topics.get(name, f"/{name}"), msg)
        if self._tree is not None:
            if name == "odom" and isinstance(msg, Odometry):
                moved = self._tree.on_odometry(msg.x, msg.y, msg.theta)
                self._transforms(TF_TOPIC, msg.header.stamp, moved)
            elif name == "pose" and isinstance(msg, Pose2D):
                moved = self._tree.on_truth(msg.x, msg.y, msg.theta)
                self._transforms(TF_TOPIC, msg.header.stamp, moved)

    def _transforms(self, topic: str, stamp: float, transforms: list[dict[str, Any]]) -> None:
        if transforms:
            seq = self.writer.counts[topic]
            header = Header(stamp=stamp, seq=seq, source=self.name)
            self.writer.write(topic, FrameTransforms(header=header, transforms=transforms))

    def teardown(self) -> None:
        writer = getattr(self, "writer", None)
        if writer is None:
            return
        writer.silences(self.now())  # what went unheard until the end is a gap too
        writer.close()
        for gap in writer.gaps:
            self.log.warning("recording gap: %s", gap.describe())
        self.log.info(
            "%s: %d messages, %.2f MB, %d gap(s)",
            writer.path,
            writer.message_count,
            writer.bytes_written / 1e6,
            len(writer.gaps),
        )
