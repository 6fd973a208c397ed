"""What was lost on the way to the recorder, found from each topic's header sequence numbers.

Every publisher numbers its messages; the recorder remembers the last ``seq`` per topic. A jump
forward means messages were dropped between publisher and recorder (a slow subscriber, a full
queue); a step backwards means the publisher restarted. Both are written down as a :class:`Gap`
on ``/ima/gaps`` so that a hole in a signal is always explained, never silent.

A recorder that stops *hearing* a topic (it froze, its input died) sees no jump at all: the
numbers simply stop. So a topic with an expected period that goes unheard for longer than
:data:`SILENCE_PERIODS` periods is written down too, as a *silence* (``silent``; ``missing``
then the messages the period says were due), when it speaks again or when the recording closes.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from ima.messages import Header, Status

SILENCE_PERIODS = 3.0  # expected periods a topic may go unheard before it is a gap


@dataclass(frozen=True)
class Gap:
    """``missing`` messages of ``topic`` between ``after_seq`` and ``next_seq``."""

    topic: str
    after_seq: int
    next_seq: int
    missing: int
    stamp_before: float
    stamp_after: float
    silent: bool = False  # nothing heard for longer than the topic's period allows

    @property
    def restart(self) -> bool:
        """The publisher's numbering went backwards (it restarted); nothing is known lost."""
        return not self.silent and self.next_seq <= self.after_seq

    def describe(self) -> str:
        if self.silent:
            return (
                f"{self.topic}: nothing heard for {self.stamp_after - self.stamp_before:.3f} s "
                f"after seq {self.after_seq} (t={self.stamp_before:.3f}..{self.stamp_after:.3f} "
                f"s, about {self.missing} message(s) due)"
            )
        if self.restart:
            return (
                f"{self.topic}: sequence restarted at {self.next_seq} after "
                f"{self.after_seq} (t={self.stamp_after:.3f} s)"
            )
        return (
            f"{self.topic}: {self.missing} message(s) lost between seq {self.after_seq} "
            f"and {self.next_seq} (t={self.stamp_before:.3f}..{self.stamp_after:.3f} s)"
        )

    def to_status(self, seq: int, source: str = "recorder") -> Status:
        header = Header(stamp=self.stamp_after, seq=seq, source=source)
        return Status(header=header, level="warning", text=self.describe(), data=asdict(self))

    @classmethod
    def from_status(cls, status: Status) -> Gap:
        d: dict[str, Any] = status.data
        return cls(
            topic=str(d["topic"]),
            after_seq=int(d["after_seq"]),
            next_seq=int(d["next_seq"]),
            missing=int(d["missing"]),
            stamp_before=float(d["stamp_before"]),
            stamp_after=float(d["stamp_after"]),
            silent=bool(d.get("silent", False)),
        )


class SequenceCheck:
    """Per-topic memory of the last sequence number seen."""

    def __init__(self) -> None:
        self._last: dict[str, tuple[int, float]] = {}

    def check(self, topic: str, header: Header) -> Gap | None:
        previous = self._last.get(topic)
        self._last[topic] = (header.seq, header.stamp)
        if previous is None:
            return None
        seq, stamp = previous
        if header.seq == seq + 1:
            return None
        missing = max(header.seq - seq - 1, 0)
        return Gap(topic, seq, header.seq, missing, stamp, header.stamp)


def silence(topic: str, seq: int, last: float, now: float, period: float) -> Gap | None:
    """The gap of a topic last heard (``seq``) at ``last`` and silent until ``now``, if that is
    longer than :data:`SILENCE_PERIODS` of its ``period``."""
    if not period > 0.0 or not now - last > SILENCE_PERIODS * period:
        return None
    due = max(round((now - last) / period) - 1, 1)
    return Gap(topic, seq, seq, due, last, now, silent=True)
