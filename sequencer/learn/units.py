"""The physical unit of every candidate feature and motor component, for axis labels.

Read off what each candidate in :mod:`sequencer.features.candidates` measures: the camera
candidates count pixels (hue bands, saturated, bright, edge pixels), ``laser.longest_segment``
counts beams, the other laser and the sonar candidates are ranges, odometry is a planar pose, the
DMU's components are in SI units and radians (:class:`ima.messages.Dmu`) and the compass is in
degrees. A name none of these rules knows (a candidate registered elsewhere, such as the
benchmark's ``extra.*``) is in arbitrary units: nothing says what it measures.
"""

from __future__ import annotations

UNKNOWN = "a.u."

MOTOR_UNITS = {"v": "m/s", "omega": "rad/s"}

_DMU = {
    "x": "m",
    "y": "m",
    "z": "m",
    "vx": "m/s",
    "vy": "m/s",
    "vz": "m/s",
    "ax": "m/s²",
    "ay": "m/s²",
    "az": "m/s²",
    "roll": "rad",
    "pitch": "rad",
    "yaw": "rad",
    "roll_rate": "rad/s",
    "pitch_rate": "rad/s",
    "yaw_rate": "rad/s",
}
_ODOM = {"x": "m", "y": "m", "theta": "rad"}
_CAMERA = {"saturation", "brightness", "edges.vertical", "edges.horizontal"}


def feature_unit(name: str) -> str:
    """The unit a candidate feature's values are in, from its name."""
    head, _, tail = name.partition(".")
    if head == "hue" or name in _CAMERA:
        return "pixels"
    if name == "laser.longest_segment":
        return "beams"
    if head in ("laser", "sonar"):
        return "m"
    if head == "odom":
        return _ODOM.get(tail, UNKNOWN)
    if head == "dmu":
        return _DMU.get(tail, UNKNOWN)
    if name == "compass":
        return "deg"
    return UNKNOWN
