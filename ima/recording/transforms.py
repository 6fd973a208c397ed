"""The transform tree of a recording, from the robot's description: ``world -> odom ->
base_link -> each sensor``.

A viewer (Foxglove's 3D panel, RViz) needs it to place the scan, the camera and the robot:
the sensors' frames hang off the base at their mounts (static, written once, on
``/tf_static``), the base moves in the odometry frame as the odometry says, and the odometry
frame sits in the world where the ground truth puts it (both on ``/tf``). A robot without
odometry hangs its base straight from the world.
"""

from __future__ import annotations

import math
from typing import Any

from ima.geometry import compose
from ima.robot import Robot

TF_TOPIC = "/tf"
TF_STATIC_TOPIC = "/tf_static"
WORLD_FRAME = "world"

Transform = dict[str, Any]  # {parent, child, x, y, z, yaw}


def transform(parent: str, child: str, x: float = 0.0, y: float = 0.0, z: float = 0.0,
              yaw: float = 0.0) -> Transform:  # fmt: skip
    return {"parent": parent, "child": child, "x": x, "y": y, "z": z, "yaw": yaw}


def inverse(pose: tuple[float, float, float]) -> tuple[float, float, float]:
    """The planar pose ``(x, y, theta)`` undone: ``compose(p, inverse(p))`` is the identity."""
    x, y, theta = pose
    c, s = math.cos(theta), math.sin(theta)
    return (-c * x - s * y, s * x - c * y, -theta)


def base_frame(robot: Robot) -> str:
    """The frame the odometry moves: its ``child_frame_id``, else the base's own."""
    odom = robot.sensors.odom
    return odom.child_frame_id if odom is not None else robot.base.frame_id


def static_transforms(robot: Robot) -> list[Transform]:
    """Base -> every sensor frame at its mount (each sonar transducer in a frame of its own);
    the base's own frame under the odometry's child frame when the two differ."""
    base = base_frame(robot)
    out: list[Transform] = []
    if robot.base.frame_id != base:
        out.append(transform(base, robot.base.frame_id))
    for name, sensor in robot.present.items():
        if name == "odom":
            continue
        m = sensor.mount
        out.append(transform(base, sensor.frame_id, m.x, m.y, m.z, m.yaw))
    sonar = robot.sensors.sonar
    if sonar is not None:
        for i, m in enumerate(sonar.transducers):
            out.append(transform(base, sonar.frame_of(i), m.x, m.y, m.z, m.yaw))
    return out


class TransformTree:
    """The moving part of the tree, message by message: ``odom -> base`` from each odometry
    pose, ``world -> odom`` from each ground-truth pose and the newest odometry."""

    def __init__(self, robot: Robot) -> None:
        odom = robot.sensors.odom
        self.odom_frame = odom.frame_id if odom is not None else None
        self.base = base_frame(robot)
        self._odom: tuple[float, float, float] | None = None

    def on_odometry(self, x: float, y: float, theta: float) -> list[Transform]:
        self._odom = (x, y, theta)
        if self.odom_frame is None:
            return []
        return [transform(self.odom_frame, self.base, x, y, 0.0, theta)]

    def on_truth(self, x: float, y: float, theta: float) -> list[Transform]:
        if self.odom_frame is None:
            return [transform(WORLD_FRAME, self.base, x, y, 0.0, theta)]
        if self._odom is None:
            return []  # where the odometry frame lies is known once the odometry has spoken
        ox, oy, otheta = compose((x, y, theta), inverse(self._odom))
        return [transform(WORLD_FRAME, self.odom_frame, ox, oy, 0.0, otheta)]
