"""One trial to one MCAP file, written so that a recorder killed mid-trial loses little.

Messages are collected in small chunks; a chunk goes to the operating system as soon as it is
full or a second of log time has passed (``flush_period``), so a SIGKILL or a full disk leaves a
file that the reader can read up to the last chunk written. Only a clean :meth:`close` writes the
``ima.trial.end`` record and the MCAP summary; a file without them is read as incomplete.

Log times are on the wall-clock epoch: ``epoch`` (s, written into the metadata as
``log_epoch``) is added to every stamp, so a simulated trial, whose stamps count from 0, plays
back in a viewer at the time it was recorded, its simulated stamps kept in each message.
"""

from __future__ import annotations

import os
import time
from collections import Counter, deque
from collections.abc import Mapping
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from types import TracebackType
from typing import Any, BinaryIO, cast

import msgspec
import numpy as np
from mcap.writer import CompressionType, Writer

from ima.errors import ImaError
from ima.messages import Message
from ima.recording.gaps import Gap, SequenceCheck, silence
from ima.recording.schemas import (
    CANONICAL_TOPICS,
    GAPS_TOPIC,
    MESSAGE_ENCODING,
    SCHEMA_ENCODING,
    codec_for,
    encode_metadata,
    stamp_ns,
)

TRIAL_RECORD = "ima.trial"
END_RECORD = "ima.trial.end"
FORMAT_VERSION = "1"


def software_version() -> str:
    try:
        return version("ima-scooter")
    except PackageNotFoundError:
        return "unknown"


def _plain(value: Any) -> Any:
    """numpy scalars (a heading computed with numpy, say) as the Python numbers they hold."""
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"{type(value).__name__} is not JSON serialisable")


_ENCODE = msgspec.json.Encoder(enc_hook=_plain).encode  # compact JSON, as json.dumps writes it


class _Unbuffered:
    """A file the MCAP writer writes through: every record reaches the OS when it is written."""

    def __init__(self, path: Path) -> None:
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        self._pos = 0

    def write(self, data: bytes | bytearray | memoryview) -> int:
        view = memoryview(data)
        while view:
            n = os.write(self._fd, view)
            view = view[n:]
            self._pos += n
        return len(data)

    def tell(self) -> int:
        return self._pos

    def flush(self) -> None:
        pass

    def close(self) -> None:
        os.close(self._fd)


class RecordingWriter:
    """Writes one trial: ``write(topic, msg)`` per message, then ``close()`` (or use ``with``).

    ``metadata`` is the trial's description (world, route, lighting, seed, operator, trial,
    sample_period, ...); ``start_time`` and ``software`` are filled in when absent.
    """

    def __init__(
        self,
        path: str | Path,
        metadata: Mapping[str, Any],
        *,
        chunk_size: int = 256 * 1024,
        flush_period: float = 1.0,
        epoch: float = 0.0,
    ) -> None:
        self.path = Path(path)
        if not (np.isfinite(epoch) and epoch >= 0):
            raise ImaError(f"log epoch {epoch!r} must be a time >= 0 s", file=self.path)
        self.epoch = float(epoch)
        if not hasattr(Writer, "flush"):  # added to the Python mcap writer in 1.6
            raise ImaError(
                "the installed mcap package cannot flush a chunk on demand",
                hint="pip install 'mcap>=1.6'",
            )
        self.metadata: dict[str, Any] = {
            "start_time": time.time(),
            "software": software_version(),
            "format": FORMAT_VERSION,
            **metadata,
            "log_epoch": self.epoch,
        }
        encoded = encode_metadata(self.metadata)
        self.flush_period = flush_period
        self.counts: Counter[str] = Counter()
        self.gaps: list[Gap] = []
        self.periods: dict[str, float] = {}  # topic -> its expected period (s)
        self._heard: dict[str, tuple[int, float]] = {}  # topic -> (seq, stamp) last written
        self._intervals: dict[str, deque[float]] = {}  # topic -> its last intervals (s)
        self._seq = SequenceCheck()
        self._channels: dict[str, tuple[int, type[Message]]] = {}
        self._schemas: dict[str, int] = {}
        self._first: float | None = None
        self._last: float | None = None
        self._flushed_at: float | None = None
        self._closed = False
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._stream = _Unbuffered(self.path)
        except OSError as exc:
            raise ImaError(f"cannot create recording: {exc.strerror}", file=self.path) from None
        stream = cast(BinaryIO, self._stream)  # write, tell and flush are all the writer uses
        self._mcap = Writer(stream, chunk_size=chunk_size, compression=CompressionType.NONE)
        self._guard(lambda: self._start(encoded))

    def _start(self, encoded: dict[str, str]) -> None:
        self._mcap.start(profile="", library=f"ima-scooter/{self.metadata['software']}")
        self._mcap.add_metadata(TRIAL_RECORD, encoded)

    @property
    def bytes_written(self) -> int:
        return self._stream.tell()

    @property
    def message_count(self) -> int:
        return sum(self.counts.values())

    def write(self, topic: str, msg: Message) -> None:
        """Record ``msg`` on ``topic``; a jump in its ``seq``, or a silence longer than its
        expected period allows (:meth:`expect`), is written to ``/ima/gaps``."""
        if self._closed:
            raise ImaError(f"write to '{topic}' after the recording was closed", file=self.path)
        if topic != GAPS_TOPIC:
            heard = self._heard.get(topic)
            if heard is not None and topic in self.periods:
                seen = self._intervals[topic]
                if len(seen) >= 3:  # its own pace known: judged against the longer of the two
                    period = self.period(topic)
                    quiet = silence(topic, heard[0], heard[1], msg.header.stamp, period)
                    if quiet is not None:
                        self.add_gap(quiet)
                seen.append(msg.header.stamp - heard[1])
            gap = self._seq.check(topic, msg.header)
            if gap is not None:
                self.add_gap(gap)
            self._heard[topic] = (msg.header.seq, msg.header.stamp)
        self._put(topic, msg)

    def expect(self, topic: str, period: float) -> None:
        """Say that ``topic`` comes every ``period`` s (at least: a publisher slower than its
        description sets its own, :meth:`period`); a silence of several is a gap."""
        self.periods[topic] = float(period)
        self._intervals[topic] = deque(maxlen=20)

    def period(self, topic: str) -> float:
        """The period ``topic`` is held to: the expected one, or the median of its last 20
        intervals if that is longer (a stream published slower than described)."""
        seen = self._intervals.get(topic)
        typical = float(np.median(seen)) if seen else 0.0
        return max(self.periods[topic], typical)

    def add_gap(self, gap: Gap) -> None:
        """Write ``gap`` down on ``/ima/gaps`` (and count it in the end record)."""
        self.gaps.append(gap)
        self._put(GAPS_TOPIC, gap.to_status(seq=len(self.gaps) - 1))

    def silences(self, now: float) -> list[Gap]:
        """Write down every expected topic silent from its last message until ``now`` (the
        recording's end) for longer than its period allows; the gaps written."""
        out = []
        for topic in self.periods:
            heard = self._heard.get(topic)
            if heard is None:
                continue
            quiet = silence(topic, heard[0], heard[1], now, self.period(topic))
            if quiet is not None:
                self.add_gap(quiet)
                out.append(quiet)
        return out

    def _put(self, topic: str, msg: Message) -> None:
        channel = self._channel(topic, type(msg))
        log_time = stamp_ns(self.epoch + msg.header.stamp)
        try:
            obj = codec_for(type(msg)).encode(msg, self.epoch)
            data = _ENCODE(obj)
        except (TypeError, ValueError, OverflowError, msgspec.EncodeError) as exc:
            raise ImaError(
                f"a {msg.type_name} on '{topic}' cannot be recorded: {exc}",
                file=self.path,
                key=topic,
            ) from None
        self._guard(
            lambda: self._mcap.add_message(
                channel, log_time, data, log_time, msg.header.seq & 0xFFFFFFFF
            )
        )
        self.counts[topic] += 1
        stamp = msg.header.stamp
        self._first = stamp if self._first is None else min(self._first, stamp)
        self._last = stamp if self._last is None else max(self._last, stamp)
        if self._flushed_at is None:
            self._flushed_at = stamp
        elif stamp - self._flushed_at >= self.flush_period:
            self.flush()
            self._flushed_at = stamp

    def _channel(self, topic: str, cls: type[Message]) -> int:
        known = self._channels.get(topic)
        if known is not None:
            if known[1] is not cls:
                raise ImaError(
                    f"topic '{topic}' carries {known[1].type_name}, got a {cls.type_name}",
                    file=self.path,
                    key=topic,
                )
            return known[0]
        expected = CANONICAL_TOPICS.get(topic)
        if expected is not None and expected is not cls:
            raise ImaError(
                f"topic '{topic}' is for {expected.type_name}, got a {cls.type_name}",
                file=self.path,
                key=topic,
                hint="record other types under a topic name of their own",
            )
        codec = codec_for(cls)
        schema_id = self._schemas.get(codec.schema_name)
        if schema_id is None:
            schema_id = self._mcap.register_schema(
                codec.schema_name, SCHEMA_ENCODING, codec.schema_bytes
            )
            self._schemas[codec.schema_name] = schema_id
        channel_id = self._mcap.register_channel(
            topic, MESSAGE_ENCODING, schema_id, {"ima.type": cls.type_name}
        )
        self._channels[topic] = (channel_id, cls)
        return channel_id

    def flush(self) -> None:
        """Close the chunk in progress so everything written so far survives a crash."""
        self._guard(self._mcap.flush)

    def end_record(self) -> dict[str, Any]:
        duration = 0.0 if self._first is None or self._last is None else self._last - self._first
        return {
            "duration": duration,
            "messages": dict(self.counts),
            "gaps": len(self.gaps),
            "lost": sum(g.missing for g in self.gaps),
            "complete": True,
        }

    def close(self) -> None:
        """Finish the trial: the end record, the summary and the footer."""
        if self._closed:
            return
        self._closed = True
        try:
            self._guard(
                lambda: self._mcap.add_metadata(END_RECORD, encode_metadata(self.end_record()))
            )
            self._guard(self._mcap.finish)
        finally:
            self._stream.close()

    def abandon(self) -> None:
        """Stop without an end record: what was written stays readable, flagged incomplete."""
        if self._closed:
            return
        self._closed = True
        try:
            self.flush()
        finally:
            self._stream.close()

    def _guard(self, action: Any) -> None:
        try:
            action()
        except OSError as exc:
            raise ImaError(
                f"cannot write recording: {exc.strerror}",
                file=self.path,
                hint="free disk space; the file is readable up to the last "
                "chunk written and will read as incomplete",
            ) from None

    def __enter__(self) -> RecordingWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abandon()
