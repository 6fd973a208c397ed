"""The filter sequencer's belief over time, drawn for the report: one line per state.

A trial run by the filter sequencer keeps its belief every half second (each state's
probability, and ``done``'s). Drawn as lines over time, it shows where the robot was sure of
its place, where two states competed, and when the evidence moved the route on: what a reader
needs to see before asking why a boundary fired where it did. Plain SVG, no script, no network.
"""

from __future__ import annotations

from collections.abc import Sequence
from html import escape
from typing import Any

WIDTH, HEIGHT, PAD = 420.0, 110.0, 24.0
COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2")


def belief_chart(belief: Sequence[Sequence[Any]], title: str = "") -> str:
    """An SVG chart of ``belief``: ``[[t, {state: p}], ...]`` in time order.

    Args:
        belief: the trial's belief samples, as ``evaluation.json`` keeps them.
        title: a caption for the chart (the trial).

    Returns:
        The ``<svg>`` element, or an empty string when there are fewer than two samples.
    """
    if len(belief) < 2:
        return ""
    times = [float(b[0]) for b in belief]
    names: list[str] = []
    for _, p in belief:
        names.extend(n for n in p if n not in names)
    t0, t1 = times[0], times[-1]
    span = (t1 - t0) or 1.0

    def px(t: float, p: float) -> str:
        x = PAD + (t - t0) / span * (WIDTH - 2 * PAD)
        y = HEIGHT - PAD + p * (2 * PAD - HEIGHT)
        return f"{x:.1f},{y:.1f}"

    lines, keys = [], []
    for i, name in enumerate(names):
        colour = COLOURS[i % len(COLOURS)]
        pts = " ".join(
            px(t, float(p.get(name, 0.0))) for t, (_, p) in zip(times, belief, strict=True)
        )
        lines.append(
            f'<polyline class="belief" data-state="{escape(name)}" points="{pts}" '
            f'fill="none" stroke="{colour}" stroke-width="1.5"/>'
        )
        keys.append(
            f'<text x="{PAD + 52 * i:.0f}" y="12" font-size="10" fill="{colour}">'
            f"{escape(name)}</text>"
        )
    axes = (
        f'<line x1="{PAD}" y1="{HEIGHT - PAD}" x2="{WIDTH - PAD}" y2="{HEIGHT - PAD}" '
        'stroke="#888"/>'
        f'<line x1="{PAD}" y1="{PAD}" x2="{PAD}" y2="{HEIGHT - PAD}" stroke="#888"/>'
        f'<text x="2" y="{PAD + 4}" font-size="9">1</text>'
        f'<text x="2" y="{HEIGHT - PAD + 3}" font-size="9">0</text>'
        f'<text x="{WIDTH - PAD}" y="{HEIGHT - 6}" font-size="9" text-anchor="end">'
        f"{t1 - t0:.0f} s</text>"
        f'<text x="{PAD}" y="{HEIGHT - 6}" font-size="9">{escape(title)}</text>'
    )
    return (
        f'<svg class="belief-chart" width="{WIDTH:.0f}" height="{HEIGHT:.0f}" '
        f'viewBox="0 0 {WIDTH:.0f} {HEIGHT:.0f}" xmlns="http://www.w3.org/2000/svg">'
        + axes
        + "".join(lines)
        + "".join(keys)
        + "</svg>"
    )
