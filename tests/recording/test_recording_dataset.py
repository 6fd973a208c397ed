"""Recordings to aligned trials: a 10 Hz stream resampled to 3 Hz against the known answer."""

from __future__ import annotations

import contextlib
import shutil
import warnings

import numpy as np
import pytest
from recording_streams import METADATA, record, stream

from ima.errors import ImaError, ImaWarning
from ima.recording import RecordingWriter
from sequencer.learn.dataset import load_trial, load_trials


def held(j: np.ndarray) -> np.ndarray:
    """Index of the 10 Hz sample a 3 Hz tick j holds: the last one at or before j / 3 s."""
    return np.floor(10 * j / 3 + 1e-9).astype(int)


def write(path, messages) -> None:
    with RecordingWriter(path, METADATA) as w:
        for topic, msg in messages:
            w.write(topic, msg)


def test_ten_hertz_resampled_to_three_hertz_by_zero_order_hold(recorded):
    path, _ = recorded
    trial = load_trial(path)
    j = np.arange(15)  # ticks 100 + j/3 up to the last sample at 104.9 s
    k = held(j)
    assert len(trial) == 15 and trial.t0 == 100.0 and trial.tau == 1 / 3
    np.testing.assert_allclose(trial.times, 100.0 + j / 3)
    np.testing.assert_allclose(trial.signals["cmd"], np.c_[0.01 * k, -0.001 * k])
    np.testing.assert_allclose(trial.signals["odom"], np.c_[0.05 * k, 0 * k, 0.02 * k])
    np.testing.assert_allclose(trial.signals["dmu"], np.arange(15.0) + k[:, None])
    shapes = {n: v.shape for n, v in trial.signals.items()}
    assert shapes == {
        "cmd": (15, 2),
        "laser": (15, 181),
        "sonar": (15, 17),
        "odom": (15, 3),
        "dmu": (15, 15),
        "compass": (15,),
        "pose": (15, 3),
    }
    assert np.isinf(trial.signals["laser"][j, k % 181]).all()  # the no-return beam of sample k
    assert trial.metadata["route"] == "route1" and trial.metadata["complete"] is True


def test_compass_wraps_without_passing_through_south(recorded):
    path, _ = recorded
    compass = load_trial(path).signals["compass"]
    k = held(np.arange(15))
    np.testing.assert_allclose(compass, (350.0 + k) % 360.0)  # 350, 353, ..., 359, 0, 3, ...
    assert compass.min() >= 0.0 and compass.max() < 360.0
    assert not np.any((compass > 90) & (compass < 270))


def test_yaw_is_unwrapped_along_the_trial(recorded):
    path, _ = recorded
    pose = load_trial(path).signals["pose"]
    k = held(np.arange(15))
    np.testing.assert_allclose(pose[:, 2], 0.3 * k - np.pi, atol=1e-9)
    np.testing.assert_allclose(pose[:, :2], np.c_[0.05 * k, np.ones_like(k)])


def test_frames_are_the_held_camera_images_in_rgb(recorded):
    path, _ = recorded
    trial = load_trial(path)
    assert trial.frames is not None and trial.frames.shape == (15, 120, 160, 3)
    assert trial.frames.dtype == np.uint8
    k = held(np.arange(15))
    right = trial.frames[:, 40:80, 152:160].astype(float).mean(axis=(1, 2))
    np.testing.assert_allclose(right[:, 0], (10 * k) % 256, atol=8)  # red, not swapped to blue
    assert right[:, 2].max() < 8
    left = trial.frames[:, 40:80, 0:4].astype(float).mean(axis=(1, 2))
    np.testing.assert_allclose(left, np.tile([0, 200, 50], (15, 1)), atol=8)
    assert load_trial(path, frames=False).frames is None


def test_a_silent_signal_names_trial_signal_and_time(tmp_path):
    path = tmp_path / "trial_003.mcap"
    write(
        path,
        [(t, m) for t, m in stream(6.0) if not (t == "/laser" and 102.0 < m.header.stamp < 103.6)],
    )
    with pytest.raises(ImaError, match=r"trial_003.*'laser'.*1\.60 s from t=2\.00 s") as err:
        load_trial(path)
    assert err.value.key == "laser"
    assert len(load_trial(path, max_gap=2.0)) == 18  # tolerated when allowed


def test_a_late_or_early_ending_signal_is_a_gap_too(tmp_path):
    late = tmp_path / "trial_000.mcap"
    write(late, [(t, m) for t, m in stream(6.0) if t != "/sonar" or m.header.stamp > 102.0])
    with pytest.raises(ImaError, match=r"'sonar'.*from t=0\.00 s"):
        load_trial(late)
    early = tmp_path / "trial_001.mcap"
    write(early, [(t, m) for t, m in stream(6.0) if t != "/camera" or m.header.stamp < 103.0])
    with pytest.raises(ImaError, match="'frames'"):
        load_trial(early)
    assert load_trial(early, frames=False).frames is None


def test_a_missing_required_topic_is_a_clear_error(tmp_path):
    path = tmp_path / "trial_000.mcap"
    write(path, [(t, m) for t, m in stream(3.0) if t != "/laser"])
    with pytest.raises(ImaError, match=r"no 'laser' signal \(topic /laser\)") as err:
        load_trial(path, require=("cmd", "laser"))
    assert "/cmd" in str(err.value)  # says what is there instead
    assert "laser" not in load_trial(path).signals
    with pytest.raises(ImaError, match="unknown required"):
        load_trial(path, require=("lidar",))
    write(path, [(t, m) for t, m in stream(3.0) if t != "/cmd"])
    with pytest.raises(ImaError, match="'cmd'"):
        load_trial(path)


def test_incomplete_recordings_warn_or_fail(recorded, tmp_path):
    path, _ = recorded
    cut = tmp_path / "trial_000.mcap"
    data = path.read_bytes()
    cut.write_bytes(data[: len(data) * 2 // 3])
    with pytest.warns(ImaWarning, match="incomplete"):
        trial = load_trial(cut)
    assert 0 < len(trial) < 15 and trial.metadata["complete"] is False
    with pytest.raises(ImaError, match="incomplete recording"):
        load_trial(cut, allow_incomplete=False)


def test_a_folder_loads_sorted_and_skips_foreign_files(tmp_path):
    for i in (2, 0, 1):
        record(tmp_path / f"trial_{i:03d}.mcap", seconds=2.0 + i, seed=i)
    (tmp_path / "notes.txt").write_text("not a trial")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        trials = load_trials(tmp_path, frames=False)
    assert [t.name for t in trials] == ["trial_000", "trial_001", "trial_002"]
    assert [len(t) for t in trials] == [6, 9, 12]
    (tmp_path / "trial_003.mcap").write_bytes(b"PK\x03\x04zip")
    (tmp_path / "trial_004.mcap").write_bytes(b"")
    with mcap_file(tmp_path / "trial_005.mcap") as w:  # an MCAP another program wrote
        w.start(profile="", library="elsewhere")
        schema = w.register_schema("std.Float", "jsonschema", b"{}")
        channel = w.register_channel("/x", "json", schema)
        w.add_message(channel, 5, b'{"data": 1}', 5)
        w.finish()
    with pytest.warns(ImaWarning) as caught:
        trials = load_trials(tmp_path, frames=False)
    assert [t.name for t in trials] == ["trial_000", "trial_001", "trial_002"]
    said = [str(w.message) for w in caught]
    assert any("trial_003.mcap: skipped, not an MCAP file" in m for m in said)
    assert any("trial_004.mcap: skipped, an empty file" in m for m in said)
    assert any("trial_005.mcap: skipped, an MCAP file no ima recorder wrote" in m for m in said)
    for name in ("trial_000", "trial_001", "trial_002"):
        (tmp_path / f"{name}.mcap").unlink()
    with pytest.raises(ImaError, match="none of the 3 trial_"), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        load_trials(tmp_path)
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ImaError, match="no trial_"):
        load_trials(empty)
    shutil.rmtree(empty)


@contextlib.contextmanager
def mcap_file(path):
    from mcap.writer import Writer

    with path.open("wb") as f:
        yield Writer(f)
