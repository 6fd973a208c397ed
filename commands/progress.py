"""The one progress bar of the commands: teach, learn, evaluate, the demo and the experiments.

A :class:`Progress` is a tqdm bar with a time estimate on a terminal, and silent otherwise
(output to a file or a pipe, ``--json``, CI): a command's lines and results never depend on it.
Lines a command prints while a bar is up go through :meth:`Progress.write`, above the bar.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any, TextIO

from tqdm import tqdm


def is_live(stream: TextIO | None, quiet: bool = False) -> bool:
    """Whether a bar shows: a terminal, and not asked to be quiet."""
    isatty = getattr(stream, "isatty", None)
    return not quiet and stream is not None and callable(isatty) and bool(isatty())


class Progress:
    """``total`` steps of ``what``; ``stream`` is where the bar goes (stderr by default)."""

    def __init__(
        self,
        total: float,
        what: str,
        stream: TextIO | None = None,
        quiet: bool = False,
        unit: str = "it",
    ) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.live = is_live(self.stream, quiet)
        self.total = total
        self.done = 0.0
        self._bar: Any = None
        if self.live:
            self._bar = tqdm(
                total=total,
                desc=what,
                unit=unit,
                file=self.stream,
                dynamic_ncols=True,
                leave=False,
                bar_format="{desc} {percentage:3.0f}%|{bar}| {n_fmt}/{total_fmt} "
                "[{elapsed}<{remaining}]{postfix}",
            )

    def advance(self, steps: float = 1.0, note: str | None = None) -> None:
        """``steps`` more done; ``note`` shown after the bar."""
        self.set(self.done + steps, note)

    def set(self, done: float, note: str | None = None) -> None:
        """Progress at ``done`` of ``total``."""
        self.done = min(max(done, 0.0), self.total)
        if self._bar is not None:
            # a count of whole steps reads 1/3, not 1.0/3; a fraction keeps its decimals
            whole = isinstance(self.total, int) and float(self.done).is_integer()
            self._bar.n = int(self.done) if whole else round(self.done, 3)
            if note is not None:
                self._bar.set_postfix_str(note, refresh=False)
            self._bar.refresh()

    def retotal(self, total: float) -> None:
        """A new total, once it is known (the report's figures, say)."""
        self.total = total
        if self._bar is not None:
            self._bar.total = total

    def note(self, text: str) -> None:
        """Text after the bar, the count unchanged (a trial's time, the metres to go)."""
        if self._bar is not None:
            self._bar.set_postfix_str(text)

    def describe(self, what: str) -> None:
        if self._bar is not None:
            self._bar.set_description_str(what)

    def write(self, line: str, stream: TextIO | None = None) -> None:
        """A line of the command's own output (``stream``, the bar's by default), above the
        bar."""
        out = stream if stream is not None else self.stream
        if self._bar is not None and out is self.stream:
            self._bar.write(line, file=out)
        else:
            out.write(line + "\n")
            out.flush()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def fraction_callback(progress: Progress) -> Callable[[str, float], None]:
    """The learning pipeline's ``progress(step, fraction)`` on a bar of 100 steps."""

    def on_step(step: str, frac: float) -> None:
        progress.set(round(100.0 * frac, 1), step)

    return on_step


def trial_callback(progress: Progress) -> Callable[[str], None]:
    """An evaluation's ``progress(text)``, called as each trial finishes (in whatever order a
    pool of workers finishes them): one more done."""
    done = [0]

    def on_done(text: str) -> None:
        done[0] += 1
        progress.set(done[0], text)

    return on_done
