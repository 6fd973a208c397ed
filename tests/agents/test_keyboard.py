"""Keyboard teleoperation: keys to commands, and `ima teach --keyboard` driven through a pty."""

from __future__ import annotations

import math
import os
import pty
import select
import sys
import termios
import time
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from agents.sequence.keyboard import KeyDecoder, TeleopState
from ima.recording import read_recording

UP, DOWN, RIGHT, LEFT = b"\x1b[A", b"\x1b[B", b"\x1b[C", b"\x1b[D"


def test_arrows_and_wasd_are_the_same_keys() -> None:
    d = KeyDecoder()
    assert d.feed(UP + DOWN + LEFT + RIGHT) == ["up", "down", "left", "right"]
    assert d.feed(b"wsadW q") == ["up", "down", "left", "right", "up", "stop", "quit"]
    assert d.feed(b"\x1bOA") == ["up"]  # application cursor mode
    assert d.feed(b"xyz\x1b[5~") == []  # unused keys and sequences are ignored


def test_an_escape_sequence_split_across_reads_is_kept() -> None:
    d = KeyDecoder()
    assert d.feed(b"w\x1b") == ["up"]
    assert d.feed(b"[") == []
    assert d.feed(b"Dd") == ["left", "right"]


@given(st.lists(st.sampled_from([UP, DOWN, LEFT, RIGHT, b"w", b"a", b" ", b"q", b"z"])), st.data())
def test_any_split_of_the_input_gives_the_same_keys(chunks: list[bytes], data) -> None:
    whole = b"".join(chunks)
    cut = sorted(data.draw(st.lists(st.integers(0, len(whole)), max_size=4)))
    pieces = [whole[a:b] for a, b in zip([0, *cut], [*cut, len(whole)], strict=True)]
    split = KeyDecoder()
    assert [k for p in pieces for k in split.feed(p)] == KeyDecoder().feed(whole)


@given(st.binary(max_size=64))
def test_arbitrary_bytes_never_break_the_decoder(data: bytes) -> None:
    keys = KeyDecoder().feed(data)
    assert set(keys) <= {"up", "down", "left", "right", "stop", "quit"}


def test_presses_step_and_hold_the_command_within_limits() -> None:
    s = TeleopState(v_step=0.05, omega_step=0.1, max_v=0.5, max_omega=1.0)
    for _ in range(3):
        s.press("up")
    assert s.v == pytest.approx(0.15) and s.omega == 0.0
    s.press("left")
    s.press("left")
    assert s.omega == pytest.approx(0.2)
    for _ in range(30):
        s.press("up")
        s.press("right")
    assert s.v == 0.5 and s.omega == -1.0
    s.press("stop")
    assert (s.v, s.omega, s.quit) == (0.0, 0.0, False)
    s.press("down")
    assert s.v == pytest.approx(-0.05)
    s.press("quit")
    assert (s.v, s.omega, s.quit) == (0.0, 0.0, True)


@given(st.lists(st.sampled_from(["up", "down", "left", "right"]), max_size=200))
def test_the_command_stays_on_the_key_grid(keys: list[str]) -> None:
    s = TeleopState(v_step=0.05, omega_step=0.1, max_v=0.5, max_omega=1.0)
    for k in keys:
        s.press(k)  # type: ignore[arg-type]
    level = 0  # the expected v in steps: a press past the limit is lost
    for k in keys:
        level = max(-10, min(10, level + {"up": 1, "down": -1}.get(k, 0)))
    assert s.v == pytest.approx(0.05 * level, abs=1e-12)
    assert abs(s.v / 0.05 - round(s.v / 0.05)) < 1e-9
    assert abs(s.omega / 0.1 - round(s.omega / 0.1)) < 1e-9
    assert -0.5 <= s.v <= 0.5 and -1.0 <= s.omega <= 1.0


def read_until(fd: int, needle: bytes, timeout: float, seen: bytearray) -> None:
    deadline = time.monotonic() + timeout
    while needle not in seen:
        left = deadline - time.monotonic()
        if left <= 0:
            raise AssertionError(f"{needle!r} not shown in {timeout} s: {bytes(seen[-400:])!r}")
        if select.select([fd], [], [], min(left, 0.2))[0]:
            try:
                seen += os.read(fd, 4096)
            except OSError:  # the child closed the terminal
                raise AssertionError(f"terminal closed: {bytes(seen[-400:])!r}") from None


@pytest.mark.slow
def test_ima_teach_keyboard_driven_through_a_pseudo_terminal(tmp_path: Path) -> None:
    out = tmp_path / "kb"
    ima = str(Path(sys.executable).with_name("ima"))
    args = [ima, "teach", "--keyboard", "--trials", "1", "--no-camera", "--out", str(out)]
    pid, fd = pty.fork()
    if pid == 0:  # the child: a person's terminal running ima teach
        os.execv(ima, args)
    seen = bytearray()
    try:
        read_until(fd, b"t    0.", 30.0, seen)  # the status line is up: the trial runs
        os.write(fd, UP + UP + b"ww")  # 4 presses: 0.2 m/s forward
        read_until(fd, b"v +0.20 m/s", 5.0, seen)
        time.sleep(1.5)
        os.write(fd, LEFT + b"a")
        read_until(fd, b"w +0.20 rad/s", 5.0, seen)
        time.sleep(1.0)
        os.write(fd, b" ")
        read_until(fd, b"v +0.00 m/s  w +0.00 rad/s", 5.0, seen)
        time.sleep(0.5)
        os.write(fd, b"q")
        read_until(fd, b"trial(s) reached the target", 15.0, seen)
    finally:
        _, status = os.waitpid(pid, 0)
        try:
            attrs = termios.tcgetattr(fd)
        except termios.error:
            attrs = None
        os.close(fd)
    assert os.waitstatus_to_exitcode(status) == 0, bytes(seen[-600:])
    assert b"ended by the operator" in seen
    assert attrs is None or attrs[3] & termios.ICANON  # cooked mode is back
    rec = read_recording(out / "trial_000.mcap")
    assert rec.complete and rec.metadata["operator"] == "keyboard"
    teleop = [(m.v, m.omega) for m in rec.messages["/teleop"]]
    assert (0.2, 0.0) in [(round(v, 6), round(w, 6)) for v, w in teleop]
    assert (0.2, 0.2) in [(round(v, 6), round(w, 6)) for v, w in teleop]
    assert teleop[-1] == (0.0, 0.0)
    poses = rec.messages["/pose"]
    moved = math.hypot(poses[-1].x - poses[0].x, poses[-1].y - poses[0].y)
    assert moved > 0.3  # 0.2 m/s for at least 1.5 s, then a turn
    turned = abs(math.remainder(poses[-1].theta - poses[0].theta, math.tau))
    assert turned > 0.1
    wall = rec.duration
    assert 3.0 < wall < 30.0  # real time: the trial lasted as long as the person drove
