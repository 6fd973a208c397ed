"""Reading a trial recording back: ima messages per topic, the metadata, gaps, completeness.

The file is read front to back with MCAP's non-seeking stream reader, which needs neither the
summary nor the footer, so a recording cut off mid-trial is read up to the damage (the last whole
chunk, whose CRC is checked) and reported as incomplete. A recording is complete only when the
stream reaches the footer and the ``ima.trial.end`` record is there; an MCAP file without the
``ima.trial`` record is no trial at all (:attr:`Recording.trial` is false: another program wrote
it, and ``ima import`` brings it in), which says so rather than calling it incomplete.

A channel the reader cannot decode (another encoding, a schema it does not know) is skipped
with an :class:`~ima.errors.ImaWarning` naming its topic, encoding and schema; its log times are
still counted. A message without an ``ima`` stamp takes its Foxglove ``timestamp``, else its log
time.
"""

from __future__ import annotations

import json
import struct
import warnings
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from mcap.exceptions import McapError
from mcap.records import Channel, Footer, Metadata, Schema
from mcap.records import Message as McapMessage
from mcap.stream_reader import CRCValidationError, StreamReader

from ima.errors import ImaError, ImaWarning
from ima.messages import Message, Status
from ima.recording.gaps import Gap
from ima.recording.schemas import GAPS_TOPIC, MESSAGE_ENCODING, Codec, codec_for_schema
from ima.recording.schemas import decode_metadata as _decode_metadata
from ima.recording.writer import END_RECORD, TRIAL_RECORD

MCAP_MAGIC = b"\x89MCAP0\r\n"


class NotATrial(ImaError):
    """The file is not an ima trial recording (empty, not MCAP, or written by another
    program)."""


@dataclass
class Recording:
    """One trial recording as read: decoded messages, log times of every topic, metadata."""

    path: Path
    metadata: dict[str, Any]
    end: dict[str, Any] | None
    messages: dict[str, list[Message]]
    log_times: dict[str, np.ndarray]
    gaps: list[Gap]
    complete: bool
    damage: str | None = None
    other_metadata: dict[str, dict[str, Any]] = field(default_factory=dict)
    trial: bool = True  # the file has the ima.trial record: an ima recorder wrote it
    skipped: dict[str, str] = field(default_factory=dict)  # topic -> why it was not decoded
    channels: dict[str, tuple[str, str]] = field(default_factory=dict)  # topic -> enc, schema

    @property
    def status(self) -> str:
        """``complete``, ``incomplete`` or ``not an ima trial``."""
        if not self.trial:
            return "not an ima trial"
        return "complete" if self.complete else "incomplete"

    @property
    def name(self) -> str:
        return self.path.stem

    @property
    def topics(self) -> list[str]:
        return sorted(self.log_times)

    def stamps(self, topic: str) -> np.ndarray:
        """Header stamps (s) of a decoded topic, in file order."""
        return np.array([m.header.stamp for m in self.messages.get(topic, [])], dtype=float)

    @property
    def duration(self) -> float:
        times = [t for t in self.log_times.values() if len(t)]
        if not times:
            return 0.0
        return float(max(t.max() for t in times) - min(t.min() for t in times))


TopicChoice = Callable[[dict[str, Any]], Iterable[str]]


class RecordingReader:
    """Reads one MCAP trial file; ``read()`` decodes the chosen topics (all by default)."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if not self.path.is_file():
            raise ImaError(
                "no such recording", file=self.path, hint="give the path of a trial_*.mcap file"
            )
        with self.path.open("rb") as f:
            head = f.read(len(MCAP_MAGIC))
        if head != MCAP_MAGIC and not (len(head) < len(MCAP_MAGIC) and MCAP_MAGIC.startswith(head)):
            raise NotATrial(
                f"not an MCAP file: it starts with {head!r}",
                file=self.path,
                hint=f"a recording starts with the MCAP magic {MCAP_MAGIC!r}; "
                "was it written by the ima recorder?",
            )

    def read(self, topics: Iterable[str] | TopicChoice | None = None) -> Recording:
        """Decode ``topics`` (all by default); a callable chooses them from the trial's
        metadata (which the recorder writes first) when the first message comes."""
        choose = topics if callable(topics) else None
        listed: Iterable[str] | None = None if callable(topics) else topics
        wanted = None if listed is None else {*listed, GAPS_TOPIC}
        messages: dict[str, list[Message]] = {}
        times: dict[str, list[int]] = {}
        metadata: dict[str, dict[str, Any]] = {}
        schemas: dict[int, Schema] = {}
        channels: dict[int, tuple[Channel, Codec | None]] = {}
        skipped: dict[str, str] = {}
        described: dict[str, tuple[str, str]] = {}
        footer = False
        damage: str | None = None
        with self.path.open("rb") as f:
            # no record is longer than the file: a damaged length must not allocate gigabytes
            limit = min(1 << 30, max(self.path.stat().st_size, 1))
            records = StreamReader(f, validate_crcs=True, record_size_limit=limit).records
            try:
                for record in _guarded(records):
                    if isinstance(record, McapMessage):
                        if choose is not None:
                            listed = list(choose(metadata.get(TRIAL_RECORD, {})))
                            wanted, choose = {*listed, GAPS_TOPIC}, None
                        channel, codec = channels[record.channel_id]
                        times.setdefault(channel.topic, []).append(record.log_time)
                        if wanted is None or channel.topic in wanted:
                            if codec is not None:
                                msg = self._decode(codec, channel, record)
                                messages.setdefault(channel.topic, []).append(msg)
                            elif channel.topic not in skipped:
                                skipped[channel.topic] = self._skip(channel, schemas)
                    elif isinstance(record, Schema):
                        schemas[record.id] = record
                    elif isinstance(record, Channel):
                        if record.id not in channels:
                            channels[record.id] = (record, self._codec(record, schemas))
                            times.setdefault(record.topic, [])
                            schema = schemas.get(record.schema_id)
                            name = schema.name if schema is not None else "none"
                            described[record.topic] = (record.message_encoding, name)
                    elif isinstance(record, Metadata):
                        metadata[record.name] = _decode_metadata(record.metadata, str(self.path))
                    elif isinstance(record, Footer):
                        footer = True
            except _Damaged as exc:
                last = max((t[-1] for t in times.values() if t), default=None)
                upto = "" if last is None else f"; readable up to t={last * 1e-9:.3f} s"
                damage = f"{exc}{upto}"
        end = metadata.pop(END_RECORD, None)
        trial = TRIAL_RECORD in metadata
        if damage is None and not footer:
            damage = "the file ends before its footer"
        if damage is None and end is None and trial:
            damage = f"no '{END_RECORD}' record: the recorder did not close the trial"
        gaps = [Gap.from_status(m) for m in messages.get(GAPS_TOPIC, []) if isinstance(m, Status)]
        if listed is not None and GAPS_TOPIC not in set(listed):
            messages.pop(GAPS_TOPIC, None)
        return Recording(
            path=self.path,
            metadata=metadata.pop(TRIAL_RECORD, {}),
            end=end,
            messages=messages,
            log_times={k: np.asarray(v, dtype=np.int64) * 1e-9 for k, v in times.items()},
            gaps=gaps,
            complete=damage is None and trial,
            damage=damage,
            other_metadata=metadata,
            trial=trial,
            skipped=skipped,
            channels=described,
        )

    def _codec(self, channel: Channel, schemas: dict[int, Schema]) -> Codec | None:
        schema = schemas.get(channel.schema_id)
        if schema is None or channel.message_encoding != MESSAGE_ENCODING:
            return None  # not ours to decode; its log times are still counted
        try:
            return codec_for_schema(schema.name, channel.metadata.get("ima.type"))
        except ImaError:
            return None

    def _skip(self, channel: Channel, schemas: dict[int, Schema]) -> str:
        """Why a channel is not decoded, warned once per topic."""
        schema = schemas.get(channel.schema_id)
        name = schema.name if schema is not None else "no schema"
        why = (
            f"channel '{channel.topic}' skipped: encoding '{channel.message_encoding}', "
            f"schema '{name}' is not one an ima trial holds"
        )
        warnings.warn(
            f"{self.path}: {why} (import ROS 2 and Foxglove recordings with `ima import`)",
            ImaWarning,
            stacklevel=4,
        )
        return why

    def _decode(self, codec: Codec, channel: Channel, record: McapMessage) -> Message:
        try:
            return codec.decode(json.loads(record.data), record.log_time * 1e-9)
        except (ValueError, KeyError, TypeError) as exc:
            raise ImaError(
                f"message on '{channel.topic}' at log time {record.log_time * 1e-9:.6f} s "
                f"does not decode as {codec.schema_name}: {exc}",
                file=self.path,
                key=channel.topic,
            ) from None


class _Damaged(Exception):
    """The stream ended or broke before the footer."""


def _guarded(records: Iterator[Any]) -> Iterator[Any]:
    """The stream's records up to the first sign of damage, which becomes :class:`_Damaged`."""
    count = 0
    while True:
        try:
            record = next(records)
        except StopIteration:
            return
        except (McapError, CRCValidationError, struct.error, EOFError, ValueError) as exc:
            what = type(exc).__name__
            detail = str(exc) or "unexpected end of file"
            raise _Damaged(f"damaged after {count} records ({what}: {detail})") from None
        count += 1
        yield record


def read_recording(
    path: str | Path, topics: Iterable[str] | TopicChoice | None = None
) -> Recording:
    """Read a trial recording; ``topics`` limits which are decoded (log times cover all)."""
    return RecordingReader(path).read(topics)
