"""A recorder that stops hearing a topic writes the silence down: the file admits it, and
``ima inspect`` reports it as a gap with the messages that were due."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from commands.inspect import summarize
from ima.messages import Header, LaserScan
from ima.recording.gaps import silence
from ima.recording.reader import read_recording
from ima.recording.writer import RecordingWriter


def scan(t: float, seq: int) -> LaserScan:
    return LaserScan(Header(t, seq, "sim", "laser"), ranges=np.full(5, 2.0, np.float32))


def test_a_topic_silent_to_the_end_is_a_gap_in_the_file_and_in_inspect(tmp_path: Path) -> None:
    path = tmp_path / "trial_000.mcap"
    writer = RecordingWriter(path, {"robot": "scooter", "trial": 0})
    writer.expect("/laser", 0.1)
    for k in range(421):  # 42 s at 10 Hz, then nothing more is heard for 21 s
        writer.write("/laser", scan(0.1 * k, k))
    gaps = writer.silences(63.0)
    writer.close()
    assert len(gaps) == 1 and gaps[0].silent and gaps[0].missing == 209
    rec = read_recording(path)
    assert [g.silent for g in rec.gaps] == [True]
    assert "nothing heard for 21.000 s" in rec.gaps[0].describe()
    summary = summarize(path)
    assert summary.gaps == 1 and summary.lost == 209


def test_a_silence_in_the_middle_is_written_when_the_topic_speaks_again(tmp_path: Path) -> None:
    writer = RecordingWriter(tmp_path / "t.mcap", {"robot": "scooter"})
    writer.expect("/laser", 0.1)
    for k, t in enumerate([0.0, 0.1, 0.2, 0.3, 1.3, 1.4]):  # 1 s unheard, numbering unbroken
        writer.write("/laser", scan(t, k))
    writer.close()
    assert [(g.silent, g.stamp_before, g.stamp_after) for g in writer.gaps] == [(True, 0.3, 1.3)]


def test_a_period_late_by_less_than_three_periods_is_no_gap() -> None:
    assert silence("/laser", 4, 1.0, 1.29, 0.1) is None
    assert silence("/laser", 4, 1.0, 1.31, 0.1) is not None
