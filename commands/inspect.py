"""``ima inspect DATA_DIR``: what a folder of trial recordings holds, before learning from it.

One block per trial: its duration, whether the recording is complete, how many gaps the
recorder wrote down (and how many messages they lost), then per topic the number of samples and
their rate. A file that cannot be read is listed, not fatal, so one bad trial does not hide the
others; the exit status is 1 when any trial is incomplete or unreadable. A recording another
program wrote (a rosbag2 folder, an MCAP of ROS 2, protobuf or JSON channels) is "not an ima
trial": it is listed with its topics' types and encodings, which is no failure, and with
``--robot`` each stream the description names is matched to its topic, a missing one named.
"""

from __future__ import annotations

import argparse
import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from ima.errors import ImaError
from ima.recording import GAPS_TOPIC, read_recording
from ima.robot import Robot, load_robot


@dataclass
class TopicSummary:
    topic: str
    samples: int
    rate_hz: float
    type: str = ""
    encoding: str = ""
    stream: str = ""  # the robot's stream read from it (with --robot)


@dataclass
class TrialSummary:
    name: str
    path: str
    status: str  # complete, incomplete or unreadable
    duration: float = 0.0
    gaps: int = 0
    lost: int = 0
    topics: list[TopicSummary] = field(default_factory=list)
    note: str | None = None
    robot: str = ""
    missing: list[str] = field(default_factory=list)  # described streams without their topic


FOREIGN = "not an ima trial"


def summarize(path: Path, robot: Robot | None = None) -> TrialSummary:
    """One recording's summary; reading decodes only the gap records."""
    if path.is_dir():
        return foreign(path, robot)
    try:
        rec = read_recording(path, topics=[])
    except ImaError as exc:
        return TrialSummary(path.stem, str(path), "unreadable", note=exc.what)
    if not rec.trial:
        return foreign(path, robot)
    topics = []
    for topic in rec.topics:
        if topic == GAPS_TOPIC:
            continue
        t = rec.log_times[topic]
        span = float(t.max() - t.min()) if len(t) > 1 else 0.0
        enc, schema = rec.channels.get(topic, ("", ""))
        topics.append(
            TopicSummary(topic, len(t), (len(t) - 1) / span if span > 0 else 0.0, schema, enc)
        )
    from ima.recording.importer import LONGEST

    status, note = ("complete" if rec.complete else "incomplete"), rec.damage
    if rec.duration > LONGEST:  # streams on two clocks (simulated and wall): never complete
        status = "mixed clocks"
        note = (
            f"its streams span {rec.duration / 86400:.0f} days: some are stamped on another "
            "clock; import the source again (ima import picks one clock, --clock header|log)"
        )
    return TrialSummary(
        name=rec.name,
        path=str(path),
        status=status,
        duration=rec.duration,
        gaps=len(rec.gaps),
        lost=sum(g.missing for g in rec.gaps),
        topics=topics,
        note=note,
        robot=str(rec.metadata.get("robot", "")),
    )


def foreign(path: Path, robot: Robot | None) -> TrialSummary:
    """A recording another program wrote: its topics, and how a robot's streams map onto them."""
    from ima.recording.importer import stream_topics
    from ima.recording.sources import open_source

    try:
        src = open_source(path)
    except ImaError as exc:
        return TrialSummary(path.stem, str(path), "unreadable", note=exc.what)
    streams = {t: s for s, t in stream_topics(robot).items()} if robot is not None else {}
    spans = _log_spans(src)
    topics = []
    for c in src.channels.values():
        first, last, n = spans.get(c.topic, (0.0, 0.0, 0))
        rate = (n - 1) / (last - first) if n > 1 and last > first else 0.0
        topics.append(
            TopicSummary(
                c.topic, n or c.count, rate, c.msgtype, c.encoding, streams.get(c.topic, "")
            )
        )
    duration = 0.0
    if spans:
        duration = max(v[1] for v in spans.values()) - min(v[0] for v in spans.values())
    missing = []
    if robot is not None:
        missing = [f"{s} ({t})" for t, s in streams.items() if t not in src.channels]
        missing = [m for m in missing if not m.startswith(("teleop", "pose"))]
    hint = "import it with `ima import " + str(path) + " --robot NAME --out DIR`"
    if missing:
        hint = f"the recording lacks {', '.join(missing)}; " + hint
    return TrialSummary(
        path.name,
        str(path),
        FOREIGN,
        duration=duration,
        topics=topics,
        note=f"{src.kind}: {hint}",
        robot=robot.name if robot is not None else "",
        missing=missing,
    )


def _log_spans(src: Any) -> dict[str, tuple[float, float, int]]:
    """Per topic: first and last log time (s) and the message count, read without decoding
    where the storage allows; an unreadable stretch ends the count there."""
    spans: dict[str, tuple[float, float, int]] = {}
    readable = [c.topic for c in src.channels.values() if c.readable]
    try:
        for topic, log_ns, _ in src.messages(readable, raw=readable):
            t = log_ns * 1e-9
            first, last, n = spans.get(topic, (t, t, 0))
            spans[topic] = (min(first, t), max(last, t), n + 1)
    except (ImaError, ValueError, EOFError, OSError, KeyError, IndexError):
        pass  # damaged bytes (UnicodeDecodeError is a ValueError) end the count where they begin
    return spans


def trial_paths(data: Path) -> list[Path]:
    if data.is_file() or (data / "metadata.yaml").is_file():
        return [data]
    if not data.is_dir():
        raise ImaError("no such data folder or recording", file=data)
    paths = sorted(data.glob("trial_*.mcap"))
    if not paths:  # a folder of bags or other MCAP files
        paths = sorted(p for p in data.iterdir() if p.suffix == ".mcap" or
                       (p / "metadata.yaml").is_file())  # fmt: skip
    if not paths:
        raise ImaError(
            "no trial_*.mcap recordings in the folder",
            file=data,
            hint="record trials with `ima teach ... --out` first",
        )
    return paths


def format_table(summaries: list[TrialSummary]) -> str:
    head = f"{'trial':<12}{'duration':>10}  {'status':<11}{'gaps':>5}{'lost':>6}  "
    head += f"{'topic':<10}{'samples':>8}{'rate':>10}"
    lines = [head, "-" * len(head)]
    notes = []
    for s in summaries:
        left = f"{s.name:<12}{s.duration:>8.1f} s  {s.status:<11}{s.gaps:>5}{s.lost:>6}  "
        rows = s.topics or [TopicSummary("-", 0, 0.0)]
        for i, t in enumerate(rows):
            prefix = left if i == 0 else " " * len(left)
            what = f"  {t.type} ({t.encoding})" if s.status == FOREIGN else ""
            if t.stream:
                what += f" -> {t.stream}"
            lines.append(f"{prefix}{t.topic:<10}{t.samples:>8}{t.rate_hz:>7.1f} Hz{what}")
        if s.note:
            notes.append(f"{s.name}: {s.status}: {s.note}")
    complete = sum(s.status == "complete" for s in summaries)
    lines.append(f"{len(summaries)} trial(s), {complete} complete")
    return "\n".join(lines + notes)


def run(args: argparse.Namespace) -> int:
    robot = load_robot(args.robot) if args.robot else None
    summaries = [summarize(p, robot) for p in trial_paths(Path(args.data))]
    if args.json:
        print(json.dumps([asdict(s) for s in summaries], indent=2))
    else:
        print(format_table(summaries))
    return 0 if all(s.status in ("complete", FOREIGN) and not s.missing for s in summaries) else 1


def register(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Add ``inspect`` to the ``ima`` command; it runs ``args.func(args)`` -> exit status."""
    parser = subparsers.add_parser(
        "inspect",
        help="list the trials of a data folder: duration, samples and rate per topic, gaps",
        description=__doc__.splitlines()[0] if __doc__ else None,
    )
    parser.add_argument("data", metavar="DATA_DIR", help="folder of trial_*.mcap (or one file)")
    parser.add_argument("--json", action="store_true", help="print the summaries as JSON")
    parser.add_argument(
        "--robot", default=None, help="match a ROS 2 / Foxglove recording's topics to this robot"
    )
    parser.set_defaults(func=run)
    return parser
