"""``ima inspect``: the table of trials, tested through its argparse registration."""

from __future__ import annotations

import argparse
import json

import pytest
from recording_streams import record

from commands.inspect import register
from ima.errors import ImaError
from ima.messages import Header, Twist
from ima.recording import RecordingWriter


def run(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="ima")
    register(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return args.func(args)


def test_inspect_lists_each_trial(tmp_path, capsys):
    record(tmp_path / "trial_000.mcap", seconds=3.0)
    with RecordingWriter(tmp_path / "trial_001.mcap", {}) as w:
        for s in [0, 1, 4, 5]:
            w.write("/cmd", Twist(header=Header(stamp=10 + 0.5 * s, seq=s)))
    data = (tmp_path / "trial_000.mcap").read_bytes()
    (tmp_path / "trial_002.mcap").write_bytes(data[: len(data) // 2])
    (tmp_path / "trial_003.mcap").write_text("hello")

    assert run(["inspect", str(tmp_path)]) == 1
    out = capsys.readouterr().out
    lines = out.splitlines()
    first = next(line for line in lines if line.startswith("trial_000"))
    assert "2.9 s" in first and "complete" in first and "/camera" in first
    assert "30" in first and "10.0 Hz" in first
    assert sum("/laser" in line for line in lines) == 2  # the whole and the cut trial
    row = next(line for line in lines if line.startswith("trial_001"))
    assert row.split()[3:6] == ["complete", "1", "2"]  # one gap, two messages lost
    assert "1.2 Hz" in row  # 4 samples over 2.5 s: the rate received, gaps included
    assert any(line.startswith("trial_002") and "incomplete" in line for line in lines)
    assert "trial_003: unreadable: not an MCAP file" in out
    assert "4 trial(s), 2 complete" in out


def test_inspect_json_and_a_clean_folder(tmp_path, capsys):
    record(tmp_path / "trial_000.mcap", seconds=2.0)
    assert run(["inspect", str(tmp_path), "--json"]) == 0
    (summary,) = json.loads(capsys.readouterr().out)
    assert summary["status"] == "complete" and summary["gaps"] == 0
    counts = {t["topic"]: t["samples"] for t in summary["topics"]}
    assert counts["/cmd"] == 20 and len(counts) == 8


def test_inspect_of_nothing_is_an_error(tmp_path):
    with pytest.raises(ImaError, match="no trial_"):
        run(["inspect", str(tmp_path)])
    with pytest.raises(ImaError, match="no such data folder"):
        run(["inspect", str(tmp_path / "nope")])
