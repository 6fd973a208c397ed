"""The filter's belief over time in the report: a line per state, placed by the numbers."""

from __future__ import annotations

import re

from sequencer.learn.report_belief import HEIGHT, PAD, WIDTH, belief_chart


def test_a_line_per_state_from_sure_of_the_first_to_sure_of_the_end():
    belief = [
        [0.0, {"e1": 1.0, "e2": 0.0, "done": 0.0}],
        [10.0, {"e1": 0.0, "e2": 0.5, "done": 0.5}],
    ]
    svg = belief_chart(belief, "learned trial 0")
    lines = re.findall(r'data-state="([^"]+)" points="([^"]+)"', svg)
    assert [n for n, _ in lines] == ["e1", "e2", "done"]
    e1 = [tuple(map(float, p.split(","))) for p in dict(lines)["e1"].split()]
    assert e1[0] == (PAD, PAD)  # p = 1 at the start: the top left
    assert e1[1] == (WIDTH - PAD, HEIGHT - PAD)  # p = 0 at the end: the bottom right
    half = float(dict(lines)["e2"].split()[1].split(",")[1])
    assert half == (HEIGHT - PAD + PAD) / 2
    assert "learned trial 0" in svg and "10 s" in svg


def test_no_chart_without_two_samples():
    assert belief_chart([]) == "" and belief_chart([[0.0, {"e1": 1.0}]]) == ""
