"""How ima messages are laid out in an MCAP recording: JSON messages with jsonschema schemas.

Where Foxglove has a well-known schema (``foxglove.LaserScan``, ``foxglove.CompressedImage``,
``foxglove.RawImage``, ``foxglove.PoseInFrame`` for the ground truth, ``foxglove.Odometry``,
``foxglove.FrameTransforms`` for the transform tree) the message uses its name and shape, so the
Foxglove app shows a recording as it is, the robot in 3D included. Every other ima type gets a
schema of its own (``ima.Twist``, ...), derived from the dataclass. Either way each JSON message
also carries an ``ima`` object with the header (stamp, seq, source, frame_id), the fields
Foxglove has no place for and each array's dtype and shape, so that reading back yields the
exact message that was written: ``seq`` is what gap checks run on, and float32 ranges come back
as the same float32 values.

JSON has no NaN or infinity: non-finite array entries are written as ``null`` and listed by flat
index under ``ima.special``.

Time: a message's MCAP log time and its Foxglove ``timestamp`` are on the wall-clock epoch (the
writer's ``epoch`` plus the stamp: a simulated run's stamps count from 0), while ``ima.stamp``
keeps the stamp itself. A message read back without an ``ima`` stamp takes its ``timestamp``,
else its log time.
"""

from __future__ import annotations

import base64
import dataclasses
import json
import math
import typing
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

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
    Status,
    Twist,
    message_type,
)


@dataclass
class FrameTransforms(Message):
    """Transforms of the tree at one instant, each ``{parent, child, x, y, z, yaw}`` (m, rad):
    what a recording holds so that a viewer places the robot and its sensors. Recording only
    (no wire codec): the recorder makes them from the description and the odometry."""

    type_name = "ima/FrameTransforms"
    header: Header = field(default_factory=Header)
    transforms: list[dict[str, Any]] = field(default_factory=list)


MESSAGE_ENCODING = "json"
SCHEMA_ENCODING = "jsonschema"
GAPS_TOPIC = "/ima/gaps"

#: The topics a trial recording is expected to hold, and the message type each one carries.
CANONICAL_TOPICS: dict[str, type[Message]] = {
    "/cmd": Twist,
    "/laser": LaserScan,
    "/sonar": RangeArray,
    "/odom": Odometry,
    "/dmu": Dmu,
    "/compass": Compass,
    "/camera": CompressedImage,
    "/pose": Pose2D,
    "/contact": Contact,
    "/tf": FrameTransforms,
    "/tf_static": FrameTransforms,
    GAPS_TOPIC: Status,
}

Json = dict[str, Any]

# --- Foxglove building blocks ---------------------------------------------------------------

_NUMBER = {"type": "number"}
_TIME = {
    "type": "object",
    "title": "time",
    "properties": {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999},
    },
}
_POSE = {
    "type": "object",
    "title": "foxglove.Pose",
    "properties": {
        "position": {
            "type": "object",
            "title": "foxglove.Vector3",
            "properties": {"x": _NUMBER, "y": _NUMBER, "z": _NUMBER},
        },
        "orientation": {
            "type": "object",
            "title": "foxglove.Quaternion",
            "properties": {"x": _NUMBER, "y": _NUMBER, "z": _NUMBER, "w": _NUMBER},
        },
    },
}
_IMA = {
    "type": "object",
    "description": "ima header (stamp s, seq, source, frame_id), extra fields, array dtypes",
}


def _timestamp(stamp: float, epoch: float = 0.0) -> Json:
    ns = stamp_ns(epoch + stamp)
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _planar_pose(x: float, y: float, theta: float) -> Json:
    return {
        "position": {"x": x, "y": y, "z": 0.0},
        "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(theta / 2), "w": math.cos(theta / 2)},
    }


def stamp_ns(stamp: float) -> int:
    """MCAP log time (ns) of a message stamp (s); stamps before the epoch cannot be logged."""
    if not math.isfinite(stamp) or stamp < 0:
        raise ImaError(
            f"message stamp {stamp!r} cannot be an MCAP log time",
            hint="stamps are seconds from the graph clock's epoch, finite and >= 0",
        )
    return round(stamp * 1e9)


# --- arrays ---------------------------------------------------------------------------------


def array_to_json(a: np.ndarray, name: str, meta: Json) -> Any:
    """A JSON value for an array; its dtype, shape and any non-finite entries go into ``meta``."""
    a = np.asarray(a)
    meta.setdefault("arrays", {})[name] = [a.dtype.str, list(a.shape)]
    if a.dtype == np.uint8:
        return base64.b64encode(np.ascontiguousarray(a).tobytes()).decode("ascii")
    if a.dtype.kind == "f" and a.size and not np.isfinite(a).all():
        flat = a.reshape(-1)
        bad = np.flatnonzero(~np.isfinite(flat)).tolist()
        values = flat[bad].tolist()
        special = dict(zip(map(str, bad), map(repr, values), strict=True))
        meta.setdefault("special", {})[name] = special
        if a.ndim != 1:
            obj = a.astype(object)
            obj[~np.isfinite(a)] = None
            return obj.tolist()
        out = flat.tolist()
        for i in bad:
            out[i] = None
        return out
    return a.tolist()


def array_from_json(value: Any, name: str, meta: Json, default: str = "<f8") -> np.ndarray:
    dtype_str, shape = meta.get("arrays", {}).get(name, [default, None])
    dtype = np.dtype(dtype_str)
    if isinstance(value, str):
        out = np.frombuffer(base64.b64decode(value), dtype=dtype).copy()
    else:
        out = np.array(value, dtype=np.float64 if dtype.kind == "f" else dtype)
        for index, text in meta.get("special", {}).get(name, {}).items():
            out.reshape(-1)[int(index)] = float(text)
        out = out.astype(dtype, copy=False)
    return out.reshape(shape) if shape is not None else out


# --- codecs ---------------------------------------------------------------------------------


@dataclass(frozen=True)
class Codec:
    """One message type's channel schema and its JSON mapping both ways."""

    schema_name: str
    schema: Json
    encode: Callable[..., Json]  # (msg, epoch=0.0): epoch s added to the Foxglove timestamps
    decode: Callable[..., Message]  # (obj, log_time=0.0): the stamp when the object has none

    @property
    def schema_bytes(self) -> bytes:
        return json.dumps(self.schema, separators=(",", ":")).encode()


def _ima_meta(msg: Message) -> Json:
    h = msg.header
    return {
        "type": msg.type_name,
        "stamp": h.stamp,
        "seq": h.seq,
        "source": h.source,
        "frame_id": h.frame_id,
    }


def _header(obj: Json, log_time: float = 0.0) -> tuple[Header, Json]:
    """The header: the ``ima`` object's stamp, else the Foxglove ``timestamp``, else the
    message's log time (s)."""
    meta = obj.get("ima")
    if not isinstance(meta, dict):
        meta = {}
    ts = obj.get("timestamp")
    if "stamp" in meta:
        stamp = float(meta["stamp"])
    elif isinstance(ts, dict) and ("sec" in ts or "nsec" in ts):
        stamp = int(ts.get("sec", 0)) + int(ts.get("nsec", 0)) * 1e-9
    else:
        stamp = log_time
    header = Header(
        stamp=stamp,
        seq=int(meta.get("seq", 0)),
        source=str(meta.get("source", "")),
        frame_id=str(meta.get("frame_id", obj.get("frame_id", ""))),
    )
    return header, meta


def _encode_laser(msg: Message, epoch: float = 0.0) -> Json:
    assert isinstance(msg, LaserScan)
    meta = _ima_meta(msg)
    meta["fields"] = {
        "angle_increment": msg.angle_increment,
        "range_min": msg.range_min,
        "range_max": msg.range_max,
    }
    ranges = array_to_json(msg.ranges, "ranges", meta)
    return {
        "timestamp": _timestamp(msg.header.stamp, epoch),
        "frame_id": msg.header.frame_id,
        "pose": _planar_pose(0.0, 0.0, 0.0),
        "start_angle": msg.angle_min,
        "end_angle": msg.angle_max,
        "ranges": ranges,
        "intensities": [],
        "ima": meta,
    }


def _decode_laser(obj: Json, log_time: float = 0.0) -> Message:
    header, meta = _header(obj, log_time)
    ranges = array_from_json(obj.get("ranges", []), "ranges", meta, default="<f4")
    start, end = float(obj.get("start_angle", 0.0)), float(obj.get("end_angle", 0.0))
    fields = meta.get("fields", {})
    step = (end - start) / (len(ranges) - 1) if len(ranges) > 1 else 0.0
    return LaserScan(
        header=header,
        angle_min=start,
        angle_max=end,
        angle_increment=float(fields.get("angle_increment", step)),
        range_min=float(fields.get("range_min", 0.0)),
        range_max=float(fields.get("range_max", np.nanmax(ranges, initial=0.0))),
        ranges=ranges,
    )


def _encode_image(msg: Message, epoch: float = 0.0) -> Json:
    assert isinstance(msg, CompressedImage)
    meta = _ima_meta(msg)
    data = np.asarray(msg.data, dtype=np.uint8)
    return {
        "timestamp": _timestamp(msg.header.stamp, epoch),
        "frame_id": msg.header.frame_id,
        "data": base64.b64encode(data.tobytes()).decode("ascii"),
        "format": msg.format,
        "ima": meta,
    }


def _decode_image(obj: Json, log_time: float = 0.0) -> Message:
    header, _ = _header(obj, log_time)
    data = np.frombuffer(base64.b64decode(obj.get("data", "")), dtype=np.uint8).copy()
    return CompressedImage(header=header, format=str(obj.get("format", "jpeg")), data=data)


def _encode_pose(msg: Message, epoch: float = 0.0) -> Json:
    assert isinstance(msg, Pose2D)
    meta = _ima_meta(msg)
    meta["fields"] = {"theta": msg.theta}
    return {
        "timestamp": _timestamp(msg.header.stamp, epoch),
        "frame_id": msg.header.frame_id,
        "pose": _planar_pose(msg.x, msg.y, msg.theta),
        "ima": meta,
    }


def _decode_pose(obj: Json, log_time: float = 0.0) -> Message:
    header, meta = _header(obj, log_time)
    pose = obj.get("pose", {})
    pos, q = pose.get("position", {}), pose.get("orientation", {})
    yaw = 2.0 * math.atan2(float(q.get("z", 0.0)), float(q.get("w", 1.0)))
    theta = float(meta.get("fields", {}).get("theta", math.remainder(yaw, math.tau)))
    return Pose2D(
        header=header, x=float(pos.get("x", 0.0)), y=float(pos.get("y", 0.0)), theta=theta
    )


def _encode_odometry(msg: Message, epoch: float = 0.0) -> Json:
    assert isinstance(msg, Odometry)
    meta = _ima_meta(msg)
    meta["fields"] = {"theta": msg.theta}
    return {
        "timestamp": _timestamp(msg.header.stamp, epoch),
        "frame_id": msg.header.frame_id,
        "body_frame_id": meta.get("child_frame_id", ""),
        "pose": _planar_pose(msg.x, msg.y, msg.theta),
        "linear_velocity": {"x": msg.v, "y": 0.0, "z": 0.0},
        "angular_velocity": {"x": 0.0, "y": 0.0, "z": msg.omega},
        "ima": meta,
    }


def _decode_odometry(obj: Json, log_time: float = 0.0) -> Message:
    p = _decode_pose(obj, log_time)
    assert isinstance(p, Pose2D)
    return Odometry(
        header=p.header,
        x=p.x,
        y=p.y,
        theta=p.theta,
        v=float((obj.get("linear_velocity") or {}).get("x", 0.0)),
        omega=float((obj.get("angular_velocity") or {}).get("z", 0.0)),
    )


#: channels per pixel of the raw image encodings read back
RAW_CHANNELS = {"rgb8": 3, "bgr8": 3, "rgba8": 4, "bgra8": 4, "mono8": 1, "8UC1": 1, "8UC3": 3}


def _encode_raw_image(msg: Message, epoch: float = 0.0) -> Json:
    assert isinstance(msg, Image)
    data = np.ascontiguousarray(msg.data, dtype=np.uint8)
    height, width = data.shape[:2] if data.ndim >= 2 else (0, 0)
    return {
        "timestamp": _timestamp(msg.header.stamp, epoch),
        "frame_id": msg.header.frame_id,
        "width": int(width),
        "height": int(height),
        "encoding": msg.encoding,
        "step": int(data.strides[0]) if data.ndim >= 2 else 0,
        "data": base64.b64encode(data.tobytes()).decode("ascii"),
        "ima": _ima_meta(msg),
    }


def _decode_raw_image(obj: Json, log_time: float = 0.0) -> Message:
    header, _ = _header(obj, log_time)
    encoding = str(obj.get("encoding", "rgb8"))
    width, height = int(obj.get("width", 0)), int(obj.get("height", 0))
    step = int(obj.get("step", 0))
    raw = np.frombuffer(base64.b64decode(obj.get("data", "")), dtype=np.uint8)
    return Image(header=header, encoding=encoding, data=raw_pixels(raw, width, height, step,
                                                                  encoding))  # fmt: skip


def raw_pixels(raw: np.ndarray, width: int, height: int, step: int, encoding: str) -> np.ndarray:
    """(height, width, channels) ``uint8`` pixels of a raw image's rows of ``step`` bytes."""
    channels = RAW_CHANNELS.get(encoding)
    if channels is None:
        known = ", ".join(RAW_CHANNELS)
        raise ImaError(f"raw image encoding '{encoding}' is not read", hint=f"known: {known}")
    step = step or width * channels
    if width <= 0 or height <= 0 or step < width * channels or raw.size < step * height:
        raise ImaError(
            f"raw image of {width}x{height} {encoding}, step {step}, holds {raw.size} bytes"
        )
    rows = raw[: step * height].reshape(height, step)[:, : width * channels]
    return rows.reshape(height, width, channels).copy()


def _encode_transforms(msg: Message, epoch: float = 0.0) -> Json:
    assert isinstance(msg, FrameTransforms)
    ts = _timestamp(msg.header.stamp, epoch)
    out = []
    for t in msg.transforms:
        yaw = float(t.get("yaw", 0.0))
        out.append(
            {
                "timestamp": ts,
                "parent_frame_id": t["parent"],
                "child_frame_id": t["child"],
                "translation": {
                    "x": float(t.get("x", 0.0)),
                    "y": float(t.get("y", 0.0)),
                    "z": float(t.get("z", 0.0)),
                },
                "rotation": {"x": 0.0, "y": 0.0, "z": math.sin(yaw / 2), "w": math.cos(yaw / 2)},
            }
        )
    return {"transforms": out, "ima": _ima_meta(msg)}


def _decode_transforms(obj: Json, log_time: float = 0.0) -> Message:
    header, _ = _header(obj, log_time)
    out = []
    for t in obj.get("transforms", []):
        tr, q = t.get("translation", {}), t.get("rotation", {})
        yaw = 2.0 * math.atan2(float(q.get("z", 0.0)), float(q.get("w", 1.0)))
        out.append(
            {
                "parent": str(t.get("parent_frame_id", "")),
                "child": str(t.get("child_frame_id", "")),
                "x": float(tr.get("x", 0.0)),
                "y": float(tr.get("y", 0.0)),
                "z": float(tr.get("z", 0.0)),
                "yaw": math.remainder(yaw, math.tau),
            }
        )
    return FrameTransforms(header=header, transforms=out)


_VECTOR3 = {
    "type": "object",
    "title": "foxglove.Vector3",
    "properties": {"x": _NUMBER, "y": _NUMBER, "z": _NUMBER},
}
_QUATERNION = {
    "type": "object",
    "title": "foxglove.Quaternion",
    "properties": {"x": _NUMBER, "y": _NUMBER, "z": _NUMBER, "w": _NUMBER},
}


def _foxglove_schema(name: str, props: Json) -> Json:
    return {
        "title": name,
        "type": "object",
        "properties": {"timestamp": _TIME, "frame_id": {"type": "string"}, **props, "ima": _IMA},
    }


_FOXGLOVE: dict[type[Message], Codec] = {
    LaserScan: Codec(
        "foxglove.LaserScan",
        _foxglove_schema(
            "foxglove.LaserScan",
            {
                "pose": _POSE,
                "start_angle": _NUMBER,
                "end_angle": _NUMBER,
                "ranges": {"type": "array", "items": {"type": ["number", "null"]}},
                "intensities": {"type": "array", "items": _NUMBER},
            },
        ),
        _encode_laser,
        _decode_laser,
    ),
    CompressedImage: Codec(
        "foxglove.CompressedImage",
        _foxglove_schema(
            "foxglove.CompressedImage",
            {
                "data": {"type": "string", "contentEncoding": "base64"},
                "format": {"type": "string"},
            },
        ),
        _encode_image,
        _decode_image,
    ),
    Pose2D: Codec(
        "foxglove.PoseInFrame",
        _foxglove_schema("foxglove.PoseInFrame", {"pose": _POSE}),
        _encode_pose,
        _decode_pose,
    ),
    Odometry: Codec(
        "foxglove.Odometry",
        _foxglove_schema(
            "foxglove.Odometry",
            {
                "body_frame_id": {"type": "string"},
                "pose": _POSE,
                "linear_velocity": _VECTOR3,
                "angular_velocity": _VECTOR3,
            },
        ),
        _encode_odometry,
        _decode_odometry,
    ),
    Image: Codec(
        "foxglove.RawImage",
        _foxglove_schema(
            "foxglove.RawImage",
            {
                "width": {"type": "integer"},
                "height": {"type": "integer"},
                "encoding": {"type": "string"},
                "step": {"type": "integer"},
                "data": {"type": "string", "contentEncoding": "base64"},
            },
        ),
        _encode_raw_image,
        _decode_raw_image,
    ),
    FrameTransforms: Codec(
        "foxglove.FrameTransforms",
        {
            "title": "foxglove.FrameTransforms",
            "type": "object",
            "properties": {
                "transforms": {
                    "type": "array",
                    "items": {
                        "type": "object",
                        "title": "foxglove.FrameTransform",
                        "properties": {
                            "timestamp": _TIME,
                            "parent_frame_id": {"type": "string"},
                            "child_frame_id": {"type": "string"},
                            "translation": _VECTOR3,
                            "rotation": _QUATERNION,
                        },
                    },
                },
                "ima": _IMA,
            },
        },
        _encode_transforms,
        _decode_transforms,
    ),
}
#: the class a Foxglove schema is read as when the channel does not say (``ima.type``)
_FOXGLOVE_DEFAULT: dict[str, type[Message]] = {"foxglove.PoseInFrame": Pose2D}


def _json_type(tp: Any) -> Json:
    if tp is bool:
        return {"type": "boolean"}
    if tp is int:
        return {"type": "integer"}
    if tp is float:
        return _NUMBER
    if tp is str:
        return {"type": "string"}
    if tp is np.ndarray:
        return {"type": ["array", "string"], "description": "nested lists; uint8 as base64"}
    if typing.get_origin(tp) is list or tp is list:
        return {"type": "array"}
    return {"type": "object"}


def _generic(cls: type[Message]) -> Codec:
    """A codec for any registered ima message type: its fields, one JSON property each."""
    hints = typing.get_type_hints(cls)
    fields = [f.name for f in dataclasses.fields(typing.cast(Any, cls)) if f.name != "header"]
    arrays = {n for n in fields if hints[n] is np.ndarray}
    schema_name = cls.type_name.replace("/", ".")
    schema = {
        "title": schema_name,
        "type": "object",
        "properties": {"ima": _IMA, **{n: _json_type(hints[n]) for n in fields}},
    }

    def encode(msg: Message, epoch: float = 0.0) -> Json:
        meta = _ima_meta(msg)
        out: Json = {}
        for n in fields:
            value = getattr(msg, n)
            out[n] = array_to_json(value, n, meta) if n in arrays else value
        out["ima"] = meta
        return out

    def decode(obj: Json, log_time: float = 0.0) -> Message:
        header, meta = _header(obj, log_time)
        kwargs = {
            n: array_from_json(obj[n], n, meta) if n in arrays else obj[n]
            for n in fields
            if n in obj
        }
        msg: Message = typing.cast(Any, cls)(header=header, **kwargs)  # a registered dataclass
        return msg

    return Codec(schema_name, schema, encode, decode)


_CODEC_OF: dict[type[Message], Codec] = {}


def codec_for(cls: type[Message]) -> Codec:
    """The codec a message class is recorded with (Foxglove's where one exists)."""
    codec = _CODEC_OF.get(cls)
    if codec is None:
        codec = _CODEC_OF[cls] = _FOXGLOVE.get(cls) or _generic(cls)
    return codec


def codec_for_schema(schema_name: str, ima_type: str | None = None) -> Codec:
    """The codec that reads a channel of ``schema_name`` (an ``ima.*`` or known Foxglove name);
    ``ima_type`` (the channel's ``ima.type``) says which ima message a Foxglove schema that
    several share (``foxglove.PoseInFrame``: ground truth or odometry) holds."""
    matches = [cls for cls, codec in _FOXGLOVE.items() if codec.schema_name == schema_name]
    if matches:
        for cls in matches:
            if cls.type_name == ima_type:
                return codec_for(cls)
        return codec_for(_FOXGLOVE_DEFAULT.get(schema_name, matches[0]))
    if not schema_name.startswith("ima."):
        known = sorted({c.schema_name for c in _FOXGLOVE.values()})
        raise ImaError(
            f"no reader for schema '{schema_name}'",
            hint=f"recordings hold ima.* or {', '.join(known)}",
        )
    return codec_for(message_type(schema_name.replace(".", "/", 1)))


# --- metadata records ------------------------------------------------------------------------

_JSON_KEYS = "ima.json_keys"


def encode_metadata(values: Mapping[str, Any]) -> dict[str, str]:
    """MCAP metadata is str -> str: strings stay readable, other values are stored as JSON."""
    out: dict[str, str] = {}
    json_keys = []
    for key, value in values.items():
        if isinstance(value, str):
            out[key] = value
            continue
        try:
            out[key] = json.dumps(value, separators=(",", ":"), allow_nan=False)
        except (TypeError, ValueError) as exc:
            raise ImaError(
                f"metadata value cannot be recorded: {exc}",
                key=key,
                hint="use strings, numbers, booleans, lists or dicts",
            ) from None
        json_keys.append(key)
    if json_keys:
        out[_JSON_KEYS] = ",".join(json_keys)
    return out


def decode_metadata(values: Mapping[str, str], file: str | None = None) -> dict[str, Any]:
    """The metadata :func:`encode_metadata` wrote; a value that no longer parses (a corrupted
    byte) is a clear error naming the key, not a traceback."""
    json_keys = set(filter(None, values.get(_JSON_KEYS, "").split(",")))
    out: dict[str, Any] = {}
    for k, v in values.items():
        if k == _JSON_KEYS:
            continue
        if k not in json_keys:
            out[k] = v
            continue
        try:
            out[k] = json.loads(v)
        except (ValueError, TypeError) as exc:
            raise ImaError(
                f"the recording's metadata '{k}' is corrupted: {exc}",
                file=file,
                key=k,
                hint="the file is damaged; record the trial again or restore it from a copy",
            ) from None
    return out
