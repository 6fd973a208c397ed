"""Recordings other programs wrote, opened for reading: rosbag2 folders and MCAP files.

* a **rosbag2** folder (its ``metadata.yaml`` beside the storage files), sqlite3 or MCAP
  storage, read with the ``rosbags`` library;
* a **ROS 1 bag** (``.bag``), read with ``rosbags``' ``AnyReader``, each message type as the
  bag's own definition gives it;
* an **MCAP** file, each channel in its own encoding: ROS 2 (``cdr``, its ``ros2msg`` schema
  parsed by ``rosbags``), protobuf (the Foxglove SDK's schemas, decoded by
  ``mcap-protobuf-support``) or JSON (Foxglove's JSON schemas, ROS-shaped objects, or an ima
  trial's own ``ima.*`` channels, read by the trial codecs).

A :class:`Source` lists its channels (topic, message type, encoding, count) and yields the
chosen topics' messages decoded, in file order, with their log times (s). CDR is read with the
message definitions the file carries where it carries them (a bag from another ROS 2 release
reads right), else with those of the release the bag names, else Humble's.
"""

from __future__ import annotations

import json
import struct
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ima.config import read_yaml
from ima.errors import ImaError
from ima.recording.reader import MCAP_MAGIC
from ima.recording.ros_messages import ros_name
from ima.recording.schemas import codec_for_schema

_DISTROS = ("humble", "jazzy", "kilted", "iron", "lyrical", "galactic", "foxy")


@dataclass
class Channel:
    """One topic of a source: its message type (schema name), encoding, and message count."""

    topic: str
    msgtype: str
    encoding: str
    count: int = 0
    readable: bool = True
    why: str = ""  # why it cannot be read, when it cannot


@dataclass
class Source:
    """A recording to import; :meth:`messages` decodes the chosen topics."""

    path: Path
    kind: str
    channels: dict[str, Channel]
    metadata: dict[str, Any] = field(default_factory=dict)
    _iterate: Callable[[set[str], set[str]], Iterator[tuple[str, int, Any]]] | None = None

    def messages(
        self, topics: Iterable[str], raw: Iterable[str] = ()
    ) -> Iterator[tuple[str, int, Any]]:
        """(topic, log time ns, decoded message) of ``topics``, in file order (an ima trial's
        own channels come decoded as ima messages); the CDR bytes as they are for the topics
        in ``raw``."""
        assert self._iterate is not None
        return self._iterate(set(topics), set(raw))


def open_source(path: str | Path) -> Source:
    """A rosbag2 folder or an MCAP file; an error saying what else it is."""
    p = Path(path)
    if p.is_dir():
        if not (p / "metadata.yaml").is_file():
            raise ImaError(
                "a folder without metadata.yaml is not a rosbag2",
                file=p,
                hint="give a rosbag2 folder (ros2 bag record) or an .mcap file",
            )
        return _rosbag2(p)
    if not p.is_file():
        raise ImaError(
            "no such recording", file=p, hint="give a rosbag2 folder, a ROS 1 .bag or an .mcap file"
        )
    with p.open("rb") as f:
        head = f.read(len(MCAP_MAGIC))
    if head == MCAP_MAGIC:
        return _mcap(p)
    if head.startswith(b"#ROSBAG"):
        return _rosbag1(p)
    if p.suffix == ".db3" or head.startswith(b"SQLite format"):
        raise ImaError(
            "a rosbag2 storage file given without its folder",
            file=p,
            hint=f"give the bag's folder ({p.parent}), which holds metadata.yaml",
        )
    raise ImaError(
        f"not a recording this reads: it starts with {head!r}",
        file=p,
        hint="give a rosbag2 folder (sqlite3 or MCAP storage) or an .mcap file",
    )


# --- CDR through rosbags ---------------------------------------------------------------------


_STORES: dict[tuple[str, tuple[tuple[str, str], ...]], Any] = {}


def typestore_for(definitions: dict[str, str], distro: str = "") -> Any:
    """A ``rosbags`` typestore that reads the given ``ros2msg`` definitions (type -> text):
    the first release's store they agree with (the bag's own release first), else one of
    just those definitions. Stores are kept: the bags of one robot share one."""
    key = (distro, tuple(sorted(definitions.items())))
    store = _STORES.get(key)
    if store is None:
        store = _STORES[key] = _typestore(definitions, distro)
    return store


def _typestore(definitions: dict[str, str], distro: str) -> Any:
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    from rosbags.typesys.base import TypesysError

    parsed: dict[str, Any] = {}
    for msgtype, text in definitions.items():
        if text.strip():
            try:
                parsed.update(get_types_from_msg(text, msgtype))
            except Exception:  # a definition rosbags cannot parse: the release's own is used
                continue
    order = [distro, *_DISTROS] if distro in _DISTROS else list(_DISTROS)
    for name in dict.fromkeys(order):
        store = get_typestore(Stores(f"ros2_{name}"))
        try:
            if parsed:
                store.register(parsed)
        except TypesysError:
            continue
        return store
    store = get_typestore(Stores.EMPTY)
    store.register(parsed)
    return store


def _rosbag2(path: Path) -> Source:
    from rosbags.rosbag2 import Reader

    try:
        reader = Reader(path)
        reader.open()
    except Exception as exc:
        raise ImaError(f"rosbag2 cannot be opened: {exc}", file=path) from None
    try:
        meta = read_yaml(path / "metadata.yaml", what="rosbag2 metadata").value
        info = meta.get("rosbag2_bagfile_information", {}) if isinstance(meta, dict) else {}
        storage = str(info.get("storage_identifier", "sqlite3"))
        custom = info.get("custom_data") or {}
        defs: dict[str, str] = {}
        channels: dict[str, Channel] = {}
        for c in reader.connections:
            text = getattr(c.msgdef, "data", "") if c.msgdef is not None else ""
            if text:
                defs[c.msgtype] = text
            ch = channels.get(c.topic)
            if ch is None:
                channels[c.topic] = Channel(c.topic, c.msgtype, "cdr", c.msgcount)
            else:
                ch.count += c.msgcount
        distro = str(getattr(reader, "ros_distro", "") or "")
    finally:
        reader.close()
    store = typestore_for(defs, distro)
    for ch in channels.values():
        if ch.msgtype not in store.types:
            ch.readable, ch.why = False, f"no definition of {ch.msgtype}"

    def iterate(topics: set[str], keep: set[str]) -> Iterator[tuple[str, int, Any]]:
        with Reader(path) as r:
            conns = [c for c in r.connections if c.topic in topics and channels[c.topic].readable]
            deserialize = store.deserialize_cdr
            for conn, timestamp, raw in r.messages(connections=conns):
                topic = conn.topic
                yield topic, timestamp, raw if topic in keep else deserialize(raw, conn.msgtype)

    metadata = {"custom_data": custom} if isinstance(custom, dict) else {}
    return Source(path, f"rosbag2 ({storage})", channels, metadata, iterate)


def _rosbag1(path: Path) -> Source:
    from rosbags.highlevel import AnyReader

    try:
        with AnyReader([path]) as reader:
            channels: dict[str, Channel] = {}
            for c in reader.connections:
                ch = channels.get(c.topic)
                if ch is None:
                    channels[c.topic] = Channel(c.topic, c.msgtype, "ros1", c.msgcount)
                else:
                    ch.count += c.msgcount
    except Exception as exc:
        raise ImaError(f"ROS 1 bag cannot be opened: {exc}", file=path) from None

    def iterate(topics: set[str], keep: set[str]) -> Iterator[tuple[str, int, Any]]:
        with AnyReader([path]) as r:
            conns = [c for c in r.connections if c.topic in topics]
            for conn, timestamp, raw in r.messages(connections=conns):
                yield conn.topic, timestamp, r.deserialize(raw, conn.msgtype)

    return Source(path, "ROS 1 bag", channels, {}, iterate)


# --- MCAP of any encoding --------------------------------------------------------------------


def _mcap(path: Path) -> Source:
    from mcap.exceptions import McapError
    from mcap.reader import NonSeekingReader, make_reader

    schemas: dict[int, Any] = {}
    chans: dict[int, Any] = {}
    counts: dict[int, int] = {}
    metadata: dict[str, Any] = {}
    # what a cut, flipped or foreign file makes the mcap library raise
    damage = (McapError, OSError, EOFError, ValueError, struct.error)
    limit = min(1 << 30, max(path.stat().st_size, 1))  # a damaged length allocates no more
    with path.open("rb") as f:
        try:
            summary = make_reader(f).get_summary()
        except damage:
            summary = None
        if summary is not None and summary.statistics is not None:
            schemas, chans = dict(summary.schemas), dict(summary.channels)
            counts = dict(summary.statistics.channel_message_counts)
            f.seek(0)
            try:
                metadata = {m.name: dict(m.metadata) for m in make_reader(f).iter_metadata()}
            except damage:
                metadata = {}
        else:  # no summary (a cut file): one pass to learn the channels
            f.seek(0)
            reader = NonSeekingReader(f, record_size_limit=limit)
            try:
                for schema, channel, _ in reader.iter_messages():
                    if schema is not None:
                        schemas[schema.id] = schema
                    chans[channel.id] = channel
                    counts[channel.id] = counts.get(channel.id, 0) + 1
            except damage:
                pass
    decoders: dict[int, Decode | None] = {}
    channels: dict[str, Channel] = {}
    ros_defs = {
        ros_name(s.name): s.data.decode("utf-8", "replace")
        for s in schemas.values()
        if s.encoding == "ros2msg"
    }
    store = typestore_for(ros_defs) if ros_defs else None
    for cid, ch in chans.items():
        schema = schemas.get(ch.schema_id)
        name = schema.name if schema is not None else ""
        decode, why = _decoder(ch, schema, store)
        decoders[cid] = decode
        entry = channels.get(ch.topic)
        if entry is None:
            channels[ch.topic] = Channel(
                ch.topic, name, ch.message_encoding, counts.get(cid, 0), decode is not None, why
            )
        else:
            entry.count += counts.get(cid, 0)

    def iterate(topics: set[str], keep: set[str]) -> Iterator[tuple[str, int, Any]]:
        with path.open("rb") as f:
            reader = make_reader(f) if summary is not None else NonSeekingReader(f)
            try:
                for _, channel, message in reader.iter_messages(
                    topics=list(topics), log_time_order=False
                ):
                    decode = decoders.get(channel.id)
                    if channel.topic in keep and channel.message_encoding == "cdr":
                        yield channel.topic, message.log_time, message.data
                    elif decode is not None:
                        t = message.log_time
                        yield channel.topic, t, decode(message.data, t * 1e-9)
            except McapError as exc:
                raise ImaError(f"MCAP damaged: {exc}", file=path) from None

    return Source(path, "MCAP", channels, metadata, iterate)


Decode = Callable[[bytes, float], Any]  # (data, log time s) -> message


def _decoder(channel: Any, schema: Any, store: Any) -> tuple[Decode | None, str]:
    """How to decode a channel's messages, or why it cannot be decoded."""
    enc = channel.message_encoding
    name = schema.name if schema is not None else "none"
    if enc == "cdr":
        msgtype = ros_name(name)
        if store is None or msgtype not in store.types:
            return None, f"no ros2msg definition of {name}"
        return (lambda data, _, t=msgtype: store.deserialize_cdr(data, t)), ""
    if enc == "protobuf":
        from mcap_protobuf.decoder import DecoderFactory

        try:
            fn = DecoderFactory().decoder_for(enc, schema)
        except Exception as exc:
            return None, f"protobuf schema {name} does not load ({exc})"
        if fn is None:
            return None, f"protobuf schema {name} is missing"
        return (lambda data, _: fn(data)), ""
    if enc == "json":
        if name.startswith("ima."):
            try:
                codec = codec_for_schema(name, channel.metadata.get("ima.type"))
            except ImaError as exc:
                return None, exc.what
            return (lambda data, t: codec.decode(json.loads(data), t)), ""
        return (lambda data, _: json.loads(data)), ""
    return None, f"message encoding '{enc}' is not read (cdr, protobuf and json are)"
