"""Typed messages and their wire encoding.

Every message carries a :class:`Header` (stamp from the graph's clock, a per-output sequence
number, the source agent). Shapes follow ROS / Foxglove semantics: x forward, y left, angles
counter-clockwise in radians, a laser scan from ``angle_min`` to ``angle_max``.

On the wire a message is one small struct-packed *meta* frame followed by one raw frame per array
field, so a laser scan or a camera image crosses ZeroMQ as its own buffer, never as a list. The bus
may fold arrays below a size into the meta frame instead (:func:`pack`), raw and 8-byte aligned:
on a loaded machine each extra frame of a small message costs more than copying its bytes.
A message of scalars only (a Twist, a Pose2D, a Clock) has a msgpack meta frame after its type
code instead: msgspec reads it and builds the dataclass in C, twice as fast as the struct.
Codecs are compiled once per class when it is registered with :func:`message`.
"""

from __future__ import annotations

import dataclasses
import json
import struct
import typing
import zlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from operator import attrgetter
from typing import Any, ClassVar, TypeVar

import msgspec
import numpy as np

from ima.errors import ImaError

_MAX_DIMS = 4  # an array descriptor: dtype string, ndim (| INLINE when folded in), four dims
_INLINE = 0x80  # ndim flag: the array's bytes follow the descriptors inside the meta frame
_ZEROS = [(0,) * (_MAX_DIMS - n) for n in range(_MAX_DIMS + 1)]
_CODE = struct.Struct("<I")
Buffer = bytes | memoryview


@dataclass(slots=True)
class Header:
    """ROS ``std_msgs/Header`` plus the sequence number and source IMA needs to see drops."""

    stamp: float = 0.0
    seq: int = 0
    source: str = ""
    frame_id: str = ""


class Message:
    """Base of all message types; subclasses are dataclasses registered with :func:`message`."""

    type_name: ClassVar[str] = ""
    header: Header

    def encode(self) -> list[Buffer]:
        return _CODECS[type(self)].encode(self)


M = TypeVar("M", bound=Message)

_REGISTRY: dict[int, type[Message]] = {}
_BY_NAME: dict[str, type[Message]] = {}
_CODECS: dict[type[Message], _Codec] = {}
_BY_CODE: dict[int, _Codec] = {}


@typing.dataclass_transform(field_specifiers=(dataclasses.field, field))
def message(name: str) -> Callable[[type[M]], type[M]]:
    """Register a message dataclass under a stable wire name such as ``"ima/LaserScan"``: the
    class becomes a slotted dataclass (type checkers know it as one) with its codec."""

    def register(cls: type[M]) -> type[M]:
        cls = dataclass(slots=True)(cls)
        cls.type_name = name
        code = zlib.crc32(name.encode()) & 0xFFFFFFFF
        if code in _REGISTRY and _REGISTRY[code].type_name != name:
            raise ImaError(f"message type '{name}' collides with '{_REGISTRY[code].type_name}'")
        _REGISTRY[code] = cls
        _BY_NAME[name] = cls
        _CODECS[cls] = _BY_CODE[code] = _Codec(cls, code)
        return cls

    return register


def message_type(name: str) -> type[Message]:
    """The registered class for a wire name; a clear error for an unknown one."""
    try:
        return _BY_NAME[name]
    except KeyError:
        known = ", ".join(sorted(_BY_NAME))
        raise ImaError(f"unknown message type '{name}'", hint=f"known types: {known}") from None


def registered_types() -> dict[str, type[Message]]:
    return dict(_BY_NAME)


def encode(msg: Message) -> list[Buffer]:
    """Frames for one message: the meta frame, then one raw frame per array field."""
    return _CODECS[type(msg)].encode(msg)


def decode(frames: Sequence[bytes | memoryview | Any]) -> Message:
    """Inverse of :func:`encode` (and of :func:`pack`). Arrays are read-only views on the
    received buffers."""
    first = frames[0]
    raw = first if type(first) is bytes else bytes(_as_buffer(first))
    return decode_at(raw, 0, len(raw), frames[1:])


def pack(msg: Message, into: list[Buffer], inline: int) -> Sequence[Buffer]:
    """The bus's form of :func:`encode`: appends the meta frame's pieces to ``into`` (which may
    already hold a prefix; the meta frame is then ``b"".join(into)``), folding in every array of
    fewer than ``inline`` bytes, and returns the frames of the others."""
    return _CODECS[type(msg)].pack(msg, into, inline)


def decode_at(raw: Buffer, start: int, stop: int, buffers: Sequence[Any]) -> Message:
    """Decode the meta frame ``raw[start:stop]`` (followed by ``buffers``) without slicing it."""
    if stop - start < 4:
        raise ImaError("truncated message: meta frame shorter than its type code")
    codec = _BY_CODE.get(_CODE.unpack_from(raw, start)[0])
    if codec is None:
        code = _CODE.unpack_from(raw, start)[0]
        raise ImaError(f"unknown message type code {code:#010x}", hint="is the sender newer?")
    return codec.decode(raw, start, stop, buffers)


def _scalar(obj: Any) -> Any:
    """A numpy scalar (``np.float32(0.5)``) in a message field, as the Python number it holds."""
    item = getattr(obj, "item", None)
    if item is None:
        raise TypeError(f"a {type(obj).__name__} is not a number")
    return item()


_ENCODE = msgspec.msgpack.Encoder(enc_hook=_scalar).encode


def _as_buffer(frame: Any) -> memoryview:
    buf = getattr(frame, "buffer", frame)  # zmq.Frame exposes .buffer
    return memoryview(buf)


def _getter(names: list[str]) -> Callable[[Any], tuple[Any, ...]]:
    """A C-speed getter of several fields that always returns a tuple."""
    if not names:
        return lambda msg: ()
    if len(names) == 1:
        one = attrgetter(names[0])
        return lambda msg: (one(msg),)
    return attrgetter(*names)


class _Codec:
    """One struct call packs the fixed part: type code, seq, stamp, scalars, text lengths, the
    padding before folded-in array bytes and each array's descriptor. The texts follow, then the
    folded-in array bytes (8-byte aligned within the frame)."""

    def __init__(self, cls: type[Message], code: int) -> None:
        hints = typing.get_type_hints(cls)
        self.cls = cls
        self.code = code
        scalars: list[str] = []
        self.strings: list[str] = []
        self.arrays: list[str] = []
        self.jsons: list[str] = []
        fmt = "<IQd"  # type code, seq, stamp
        for f in dataclasses.fields(typing.cast(Any, cls)):
            if f.name == "header":
                continue
            tp = hints[f.name]
            if tp is float:
                scalars.append(f.name)
                fmt += "d"
            elif tp is int:
                scalars.append(f.name)
                fmt += "q"
            elif tp is bool:
                scalars.append(f.name)
                fmt += "?"
            elif tp is str:
                self.strings.append(f.name)
            elif tp is np.ndarray:
                self.arrays.append(f.name)
            elif typing.get_origin(tp) in (dict, list) or tp in (dict, list):
                self.jsons.append(f.name)
            else:
                raise TypeError(f"{cls.__name__}.{f.name}: unsupported field type {tp!r}")
        self.scalars = scalars
        n_str = 2 + len(self.strings) + len(self.jsons)  # source and frame_id first
        # text lengths, padding before the array bytes, then (dtype, ndim | INLINE, 4 dims) each
        fmt += "I" * n_str + "B" + "4sB4I" * len(self.arrays)
        self.fixed = struct.Struct(fmt)
        self.size = self.fixed.size
        self.n_str = n_str
        self.k = 3 + len(scalars)
        # scalars only: the fast path, msgpack (msgspec reads and builds the dataclass in C,
        # twice as fast as struct plus Python construction here)
        self.plain = n_str == 2 and not self.arrays
        self.code_bytes = _CODE.pack(code)
        self.msgpack = msgspec.msgpack.Decoder(cls) if self.plain else None
        self.get_scalars = _getter(scalars)
        self.get_strings = _getter(self.strings)
        self.get_jsons = _getter(self.jsons)
        self.get_arrays = _getter(self.arrays)
        # decoded values come in this order; positional construction when it is the field order
        self.order = [*scalars, *self.strings, *self.jsons, *self.arrays]
        declared = dataclasses.fields(typing.cast(Any, cls))
        names = [f.name for f in declared if f.name != "header"]
        self.positional = names == self.order and declared[0].name == "header"

    # --- encoding ---------------------------------------------------------------------------
    def encode(self, msg: Message) -> list[Buffer]:
        parts: list[Buffer] = []
        frames = self.pack(msg, parts, 0)
        return [b"".join(parts), *frames]

    def pack(self, msg: Message, into: list[Buffer], inline: int) -> Sequence[Buffer]:
        if self.plain:
            try:
                into += (self.code_bytes, _ENCODE(msg))
            except (TypeError, OverflowError) as exc:  # a field of a type msgpack cannot say
                raise ImaError(f"{self.cls.type_name}: cannot encode: {exc}") from None
            return ()
        h = msg.header
        src = h.source.encode()
        fid = h.frame_id.encode()
        texts = [src, fid]
        if self.n_str > 2:
            texts += [s.encode() for s in self.get_strings(msg)]
            texts += [json.dumps(v, separators=(",", ":")).encode() for v in self.get_jsons(msg)]
        descs: list[Any] = []
        folded: list[np.ndarray] = []
        frames: list[Buffer] = []
        for a in self.get_arrays(msg):
            if type(a) is not np.ndarray or not a.flags.c_contiguous:
                a = _contiguous(a)
            shape = a.shape
            ndim = len(shape)
            if ndim > _MAX_DIMS:
                raise ImaError(f"{self.cls.type_name}: arrays of at most {_MAX_DIMS} dimensions")
            descs.append(_dtype_code(a.dtype))
            if a.nbytes < inline:
                folded.append(a)
                descs.append(ndim | _INLINE)
            else:
                frames.append(memoryview(a).cast("B") if a.size else b"")
                descs.append(ndim)
            descs += shape
            descs += _ZEROS[ndim]
        lengths = [len(t) for t in texts]
        pad = -(sum(map(len, into)) + self.size + sum(lengths)) % 8 if folded else 0
        into.append(self.fixed.pack(self.code, h.seq, h.stamp, *self.get_scalars(msg), *lengths,
                                    pad, *descs))  # fmt: skip
        into += texts
        if folded:
            into.append(_PADS[pad])
            into += typing.cast(list[Buffer], folded)  # arrays are buffers: joined as bytes
        return frames

    # --- decoding ---------------------------------------------------------------------------
    def decode(self, raw: Buffer, start: int, stop: int, buffers: Sequence[Any]) -> Message:
        if self.plain:  # the fast path of scalar-only messages: msgpack, built in C
            if buffers:
                raise ImaError(f"damaged {self.cls.type_name} message: frames after its meta")
            assert self.msgpack is not None
            try:
                return self.msgpack.decode(memoryview(raw)[start + 4 : stop])
            except msgspec.DecodeError as exc:
                raise ImaError(f"damaged {self.cls.type_name} message: {exc}") from None
        try:
            return self._decode(raw, start, stop, buffers)
        except (struct.error, ValueError, TypeError) as exc:  # UnicodeDecodeError, bad shapes
            raise ImaError(f"damaged {self.cls.type_name} message: {exc}") from None

    def _decode(self, raw: Buffer, start: int, stop: int, buffers: Sequence[Any]) -> Message:
        v = self.fixed.unpack_from(raw, start)
        k = self.k
        pos = start + self.size
        fields: list[Any] = list(v[3:k])
        texts = []
        for n in v[k : k + self.n_str]:
            texts.append(str(raw[pos : pos + n], "utf-8"))
            pos += n
        if pos > stop:
            raise ImaError(f"damaged {self.cls.type_name} message: texts cut short")
        header = Header(v[2], v[1], texts[0], texts[1])
        if self.n_str > 2:
            fields += texts[2 : 2 + len(self.strings)]
            fields += [json.loads(t) for t in texts[2 + len(self.strings) :]]
        data = pos + v[k + self.n_str]  # where the folded-in array bytes start
        d = k + self.n_str + 1  # the first array descriptor
        taken = 0
        for _ in self.arrays:
            dt = _dtype(v[d])
            ndim = v[d + 1]
            shape = v[d + 2 : d + 2 + (ndim & ~_INLINE)]
            d += 6
            if ndim & _INLINE:
                arr = np.ndarray(shape, dt, raw, data)  # one call: a read-only view, shaped
                data += arr.nbytes
                if data > stop:
                    raise ImaError(f"damaged {self.cls.type_name} message: array bytes cut short")
            else:
                if taken == len(buffers):
                    raise ImaError(f"{self.cls.type_name}: array frames missing")
                arr = np.frombuffer(_as_buffer(buffers[taken]), dt)
                taken += 1
                if len(shape) != 1 or arr.shape[0] != shape[0]:
                    arr = arr.reshape(shape)
            fields.append(arr)
        if data != stop or taken != len(buffers):
            raise ImaError(
                f"damaged {self.cls.type_name} message: meta frame or array frames of a wrong "
                f"length ({len(buffers)} frames, {taken} expected)"
            )
        build: Any = self.cls
        if self.positional:
            return typing.cast(Message, build(header, *fields))
        return typing.cast(
            Message, build(header=header, **dict(zip(self.order, fields, strict=True)))
        )


_PADS = [bytes(n) for n in range(8)]
_DTYPES: dict[bytes, np.dtype[Any]] = {}
_DTYPE_CODES: dict[np.dtype[Any], bytes] = {}


def _dtype(code: bytes) -> np.dtype[Any]:
    dt = _DTYPES.get(code)
    if dt is None:
        dt = np.dtype(code.decode().rstrip("\x00"))
        if dt.hasobject:
            raise ValueError(f"arrays of {dt} cannot cross the wire")
        _DTYPES[code] = dt
    return dt


def _dtype_code(dt: np.dtype[Any]) -> bytes:
    code = _DTYPE_CODES.get(dt)
    if code is None:
        code = _DTYPE_CODES[dt] = dt.str.encode()
    return code


def _contiguous(a: Any) -> np.ndarray:
    a = np.asarray(a)
    return a if a.flags.c_contiguous else np.ascontiguousarray(a).reshape(a.shape)


def _header() -> Header:
    return Header()


def _empty() -> np.ndarray:
    return np.zeros(0, dtype=np.float32)


# --- the robot's message types -------------------------------------------------------------


@message("ima/Twist")
class Twist(Message):
    """A planar ``geometry_msgs/Twist``: ``v`` is linear.x (m/s), ``omega`` angular.z (rad/s)."""

    header: Header = field(default_factory=_header)
    v: float = 0.0
    omega: float = 0.0


@message("ima/LaserScan")
class LaserScan(Message):
    """``sensor_msgs/LaserScan``: beam i points at ``angle_min + i * angle_increment``."""

    header: Header = field(default_factory=_header)
    angle_min: float = 0.0
    angle_max: float = 0.0
    angle_increment: float = 0.0
    range_min: float = 0.0
    range_max: float = 0.0
    ranges: np.ndarray = field(default_factory=_empty)


@message("ima/RangeArray")
class RangeArray(Message):
    """A ring of sonar transducers: ``ranges[i]`` along ``angles[i]`` from the robot's x axis."""

    header: Header = field(default_factory=_header)
    range_min: float = 0.0
    range_max: float = 0.0
    field_of_view: float = 0.0
    ranges: np.ndarray = field(default_factory=_empty)
    angles: np.ndarray = field(default_factory=_empty)


@message("ima/Pose2D")
class Pose2D(Message):
    """A planar pose in ``header.frame_id`` (``world`` for ground truth, ``odom`` for odometry)."""

    header: Header = field(default_factory=_header)
    x: float = 0.0
    y: float = 0.0
    theta: float = 0.0


@message("ima/Odometry")
class Odometry(Message):
    """``nav_msgs/Odometry`` in the plane: integrated pose and the measured body twist."""

    header: Header = field(default_factory=_header)
    x: float = 0.0
    y: float = 0.0
    theta: float = 0.0
    v: float = 0.0
    omega: float = 0.0


DMU_COMPONENTS: tuple[str, ...] = (
    "x", "y", "z",
    "vx", "vy", "vz",
    "ax", "ay", "az",
    "roll", "pitch", "yaw",
    "roll_rate", "pitch_rate", "yaw_rate",
)  # fmt: skip


@message("ima/Dmu")
class Dmu(Message):
    """The DMU's 15 components in the order of :data:`DMU_COMPONENTS` (SI units, radians)."""

    header: Header = field(default_factory=_header)
    values: np.ndarray = field(default_factory=lambda: np.zeros(15))


@message("ima/Compass")
class Compass(Message):
    """Absolute heading in degrees, clockwise from magnetic north, in [0, 360)."""

    header: Header = field(default_factory=_header)
    heading_deg: float = 0.0


@message("ima/Image")
class Image(Message):
    """``sensor_msgs/Image``; ``data`` is (height, width, channels) ``uint8``."""

    header: Header = field(default_factory=_header)
    encoding: str = "rgb8"
    data: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 3), np.uint8))


@message("ima/CompressedImage")
class CompressedImage(Message):
    """``sensor_msgs/CompressedImage``: ``format`` is ``jpeg`` or ``png``."""

    header: Header = field(default_factory=_header)
    format: str = "jpeg"
    data: np.ndarray = field(default_factory=lambda: np.zeros(0, np.uint8))


@message("ima/Contact")
class Contact(Message):
    """A bumper contact: ``active`` while touching, with the contact point in the world frame."""

    header: Header = field(default_factory=_header)
    active: bool = False
    x: float = 0.0
    y: float = 0.0
    other: str = ""


@message("ima/Clock")
class Clock(Message):
    """The graph's time, published by the agent that owns it (the simulator)."""

    header: Header = field(default_factory=_header)
    time: float = 0.0


@message("ima/Features")
class Features(Message):
    """Named candidate-feature values computed from one instant of the sensor streams."""

    header: Header = field(default_factory=_header)
    names: list[str] = field(default_factory=list)
    values: np.ndarray = field(default_factory=lambda: np.zeros(0))


@message("ima/StateEvent")
class StateEvent(Message):
    """The sequencer's state, and on a transition what fired it and the evidence seen."""

    header: Header = field(default_factory=_header)
    state: str = ""
    previous: str = ""
    trigger: str = ""
    evidence: dict[str, Any] = field(default_factory=dict)


@message("ima/Status")
class Status(Message):
    """Free-form structured status (gaps seen, a failure report, a query's answer)."""

    header: Header = field(default_factory=_header)
    level: str = "info"
    text: str = ""
    data: dict[str, Any] = field(default_factory=dict)


def shape_problem(msg: Message) -> str | None:
    """Why a message's arrays cannot be what its type says (``None``: they can): a scan's
    ranges not one row, a sonar sweep whose ranges and angles differ in length, a DMU reading
    of other than 15 values, a raw frame not (height, width, 3) of its encoding, feature values
    that do not match their names. A runner drops such a message rather than let it crash the
    agent it was meant for (:meth:`ima.agent.Agent.check`)."""
    if isinstance(msg, LaserScan):
        if np.ndim(msg.ranges) != 1:
            return f"laser ranges of shape {np.shape(msg.ranges)}, not one row"
    elif isinstance(msg, RangeArray):
        r, a = np.shape(msg.ranges), np.shape(msg.angles)
        if len(r) != 1 or (np.size(msg.angles) and a != r):
            return f"sonar ranges of shape {r} with angles of shape {a}"
    elif isinstance(msg, Dmu):
        if np.shape(msg.values) != (len(DMU_COMPONENTS),):
            return f"DMU values of shape {np.shape(msg.values)}, not ({len(DMU_COMPONENTS)},)"
    elif isinstance(msg, Image):
        shape = np.shape(msg.data)
        if np.size(msg.data) and (len(shape) != 3 or shape[2] != 3):
            return f"an {msg.encoding} frame of shape {shape}, not (height, width, 3)"
    elif isinstance(msg, Features) and np.shape(msg.values) != (len(msg.names),):
        return f"{np.size(msg.values)} feature values for {len(msg.names)} names"
    return None
