"""Keyboard teleoperation, as robotics users know it from teleop_twist_keyboard.

Arrow keys or WASD step the forward speed and the turn rate, both held until changed; space
stops; ``q`` ends the trial. One status line shows the standing command, the robot's state and
the trial's time. The terminal is read in cbreak mode without blocking (``select`` with a zero
timeout at every tick), so the agent keeps publishing at its rate and the drive's deadman stays
fed; the terminal's settings are restored on teardown, on exit and on a crash.

:class:`KeyDecoder` and :class:`TeleopState` are the plain core (bytes to keys, keys to a
command); :class:`KeyboardTeleopAgent` adds the terminal and the graph.
"""

from __future__ import annotations

import atexit
import contextlib
import math
import os
import select
import sys
import termios
import tty
from dataclasses import dataclass
from typing import ClassVar, Literal, TextIO

from ima.agent import Agent, AgentKind, Input
from ima.config.types import Hz, PositiveSeconds, Speed, TurnRate
from ima.errors import ImaError
from ima.messages import Message, Odometry, Pose2D, Twist
from ima.robot import load_robot

Key = Literal["up", "down", "left", "right", "stop", "quit"]

_ESCAPES: dict[bytes, Key] = {
    b"\x1b[A": "up",
    b"\x1b[B": "down",
    b"\x1b[C": "right",
    b"\x1b[D": "left",
    b"\x1bOA": "up",  # application cursor mode
    b"\x1bOB": "down",
    b"\x1bOC": "right",
    b"\x1bOD": "left",
}
_PLAIN: dict[int, Key] = {
    ord("w"): "up",
    ord("s"): "down",
    ord("a"): "left",
    ord("d"): "right",
    ord(" "): "stop",
    ord("q"): "quit",
    ord("Q"): "quit",
    3: "quit",  # Ctrl-C, which cbreak mode still turns into SIGINT; here for raw terminals
}


class KeyDecoder:
    """Bytes from the terminal to keys; an escape sequence split across reads is kept."""

    def __init__(self) -> None:
        self._pending = b""

    def feed(self, data: bytes) -> list[Key]:
        buf = self._pending + data
        keys: list[Key] = []
        i = 0
        while i < len(buf):
            byte = buf[i]
            if byte == 0x1B:
                seq = buf[i : i + 3]
                if len(seq) < 3 and any(e.startswith(seq) for e in _ESCAPES):
                    break  # wait for the rest of the sequence
                key = _ESCAPES.get(seq)
                if key is not None:
                    keys.append(key)
                    i += 3
                    continue
                i += 1  # a lone escape or a sequence we do not use
                continue
            key = _PLAIN.get(byte) or _PLAIN.get(ord(chr(byte).lower()))
            if key is not None:
                keys.append(key)
            i += 1
        self._pending = buf[i:]
        return keys


@dataclass
class TeleopState:
    """The standing command: each key press steps it, as teleop_twist_keyboard does."""

    v_step: float
    omega_step: float
    max_v: float
    max_omega: float
    v: float = 0.0
    omega: float = 0.0
    presses: int = 0
    quit: bool = False

    def press(self, key: Key) -> None:
        self.presses += 1
        if key == "up":
            self.v = _step(self.v, self.v_step, self.max_v)
        elif key == "down":
            self.v = _step(self.v, -self.v_step, self.max_v)
        elif key == "left":
            self.omega = _step(self.omega, self.omega_step, self.max_omega)
        elif key == "right":
            self.omega = _step(self.omega, -self.omega_step, self.max_omega)
        elif key == "stop":
            self.v = self.omega = 0.0
        elif key == "quit":
            self.v = self.omega = 0.0
            self.quit = True


def _step(value: float, step: float, limit: float) -> float:
    out = round((value + step) / abs(step)) * abs(step)  # stay on the key grid: no float creep
    return max(-limit, min(limit, out)) + 0.0


class KeyboardTeleopAgent(Agent):
    """A person at the keyboard; ``cmd`` goes to the drive's ``teleop`` layer."""

    kind = AgentKind.SEQUENCE
    inputs: ClassVar[dict[str, Input]] = {"pose": Input(Pose2D), "odom": Input(Odometry)}
    outputs: ClassVar[dict[str, type[Message]]] = {"cmd": Twist}

    @dataclass
    class Params:
        robot: str = "scooter"  # whose speed limits the keys drive up to
        rate: Hz = 10.0
        v_step: Speed = 0.05  # m/s per up/down press
        omega_step: TurnRate = 0.1  # rad/s per left/right press
        terminal: str = ""  # a tty device to read; empty: standard input
        status_period: PositiveSeconds = 0.2  # s of graph time between two status lines

    def setup(self) -> None:
        p = self.params
        base = load_robot(p.robot).base
        self.state = TeleopState(p.v_step, p.omega_step, base.max_v, base.max_omega)
        self.decoder = KeyDecoder()
        self._terminal = _Terminal.open(p.terminal)
        self._start: float | None = None
        self._next_status = -math.inf
        self._stopped = False

    def tick(self) -> None:
        t = self.now()
        if self._start is None:
            self._start = t
        if self._stopped:
            self.publish("cmd", Twist(v=0.0, omega=0.0))
            return
        for key in self.decoder.feed(self._terminal.read()):
            self.state.press(key)
        self.publish("cmd", Twist(v=self.state.v, omega=self.state.omega))
        if t >= self._next_status or self.state.quit:
            self._next_status = t + self.params.status_period
            self._terminal.status(self.status_line(t - self._start))
        if self.state.quit:
            self._stopped = True
            self._terminal.write("\r\n")
            self.stop_graph("the operator pressed q")

    def status_line(self, elapsed: float) -> str:
        s = self.state
        parts = [f"v {s.v:+.2f} m/s  w {s.omega:+.2f} rad/s"]
        pose = self.latest.get("pose")
        if isinstance(pose, Pose2D):
            parts.append(f"pose {pose.x:6.2f} {pose.y:6.2f} {math.degrees(pose.theta):+6.1f} deg")
        odom = self.latest.get("odom")
        if isinstance(odom, Odometry):
            parts.append(f"odom {odom.x:6.2f} {odom.y:6.2f} {odom.v:+.2f} m/s")
        parts.append(f"t {elapsed:6.1f} s")
        return " | ".join(parts) + "   [arrows/WASD, space stop, q end]"

    def teardown(self) -> None:
        terminal = getattr(self, "_terminal", None)
        if terminal is not None:
            terminal.close()


class _Terminal:
    """A terminal in cbreak mode, read without blocking; restored however the process ends."""

    def __init__(self, fd: int, out: TextIO, owned: bool) -> None:
        self.fd = fd
        self.out = out
        self._owned = owned
        self._saved: list | None = termios.tcgetattr(fd)
        tty.setcbreak(fd)
        atexit.register(self.close)

    @classmethod
    def open(cls, device: str) -> _Terminal:
        if device:
            try:
                fd = os.open(device, os.O_RDWR | os.O_NOCTTY)
            except OSError as exc:
                raise ImaError(f"cannot open terminal: {exc.strerror}", file=device) from None
            out = os.fdopen(os.dup(fd), "w", buffering=1)
            return cls(fd, out, owned=True)
        fd = sys.stdin.fileno()
        if not os.isatty(fd):
            raise ImaError(
                "keyboard teleoperation needs a terminal, and standard input is not one",
                hint="run `ima teach --keyboard` in a terminal (it runs the graph inline there)",
            )
        return cls(fd, sys.stdout, owned=False)

    def read(self) -> bytes:
        data = b""
        while select.select([self.fd], [], [], 0.0)[0]:
            chunk = os.read(self.fd, 256)
            if not chunk:
                break
            data += chunk
        return data

    def status(self, line: str) -> None:
        self.write("\r" + line + "\x1b[K")

    def write(self, text: str) -> None:
        try:
            self.out.write(text)
            self.out.flush()
        except (OSError, ValueError):
            pass  # the terminal went away; the trial still ends cleanly

    def close(self) -> None:
        if self._saved is None:
            return
        saved, self._saved = self._saved, None
        with contextlib.suppress(termios.error):
            termios.tcsetattr(self.fd, termios.TCSADRAIN, saved)
        if self._owned:
            os.close(self.fd)
            self.out.close()
        atexit.unregister(self.close)
