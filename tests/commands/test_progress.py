"""The commands' one progress bar: drawn on a terminal, silent anywhere else."""

from __future__ import annotations

import io

from commands.progress import Progress, fraction_callback, is_live, trial_callback


class Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_silent_off_a_terminal_and_under_json():
    out = io.StringIO()
    with Progress(3, "teach", out) as bar:
        bar.advance(note="t 1.0 s")
        bar.write("trial_000.mcap reached")
    assert out.getvalue() == "trial_000.mcap reached\n"
    term = Terminal()
    assert not is_live(term, quiet=True) and is_live(term)
    with Progress(3, "evaluate", term, quiet=True) as bar:
        bar.advance()
    assert term.getvalue() == ""


def test_a_terminal_gets_a_bar_with_a_time_estimate_and_the_lines_above_it():
    term = Terminal()
    with Progress(4, "evaluate learned", term, unit="trial") as bar:
        on_done = trial_callback(bar)
        on_done("learned trial 1/4 done")
        on_done("learned trial 2/4 done")
        assert bar.done == 2
        bar.write("a result line")
    text = term.getvalue()
    assert "evaluate learned" in text and "1/4" in text and "<" in text  # elapsed<remaining
    assert "a result line\n" in text


def test_learning_fractions_fill_a_bar_of_a_hundred():
    bar = Progress(100.0, "learn", Terminal())
    fraction_callback(bar)("scoring", 0.5)
    assert bar.done == 50.0
    fraction_callback(bar)("done", 1.0)
    assert bar.done == 100.0
    bar.close()


def test_a_count_of_whole_steps_reads_1_of_3_not_1_0():
    term = Terminal()
    with Progress(3, "teach", term, unit="trial") as bar:
        bar.advance()
        bar.set(2)
    text = term.getvalue()
    assert "| 1/3 [" in text and "| 2/3 [" in text
    assert "1.0/3" not in text and "2.0/3" not in text
