"""Trial recordings: one MCAP file per teleoperated trial, every topic, with its metadata.

The recorder agent writes with :class:`RecordingWriter`; the learning pipeline reads with
:func:`read_recording` (and :mod:`sequencer.learn.dataset` on top of it). The layout of the file is
in :mod:`ima.recording.schemas`.
"""

from ima.recording.gaps import Gap
from ima.recording.images import decode_image, encode_jpeg, image_rgb
from ima.recording.reader import NotATrial, Recording, RecordingReader, read_recording
from ima.recording.schemas import CANONICAL_TOPICS, GAPS_TOPIC, FrameTransforms
from ima.recording.writer import END_RECORD, TRIAL_RECORD, RecordingWriter

__all__ = [
    "CANONICAL_TOPICS",
    "END_RECORD",
    "GAPS_TOPIC",
    "TRIAL_RECORD",
    "FrameTransforms",
    "Gap",
    "NotATrial",
    "Recording",
    "RecordingReader",
    "RecordingWriter",
    "decode_image",
    "encode_jpeg",
    "image_rgb",
    "read_recording",
]
