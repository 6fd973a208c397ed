"""report.html as a person opens it: headless Chromium loads the page from disk, and what it
shows is checked against the data it was drawn from: the map's marks counted, its axes and scale
bar read back in metres, the legend's marks the same as the map's, the trials table's rows and
cells, the colours on a screenshot, and not one network request."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from chromium import Browser, needs_chromium

from sequencer.learn.report_html import render

pytestmark = [pytest.mark.slow, needs_chromium()]


def _data() -> dict:
    return {
        "world": "fgh3",
        "route": "route1",
        "tau": 0.5,
        "trials": ["trial_000", "trial_001"],
        "initial": "S0",
        "accepting": "S1",
        "states": [
            {
                "name": n,
                "label": n,
                "behavior": "corridor",
                "params": {},
                "duration": 10.0,
                "distance": 5.0,
            }
            for n in ("S0", "S1")
        ],
        "transitions": [{"source": "S0", "dest": "S1", "boundary": 1, "vote": 0.5, "guards": []}],
        "boundaries": [],
    }


def _evaluation() -> dict:
    line = [[x, 0.1 * x] for x in np.linspace(0.0, 12.0, 40)]
    bent = [[x, 0.1 * x + 0.4 * math.sin(x)] for x in np.linspace(0.5, 9.0, 40)]
    trial = {"index": 0, "success": True, "final_error": 0.3, "ending": "route-done",
             "trajectory": line, "start": [0.0, 0.0, 0.1], "deviation_mean": 0.12,
             "deviation_std": 0.05, "collisions": 0, "time": 41.0,
             "changes": [
                 {"time": 0.0, "state": "S0", "previous": "", "trigger": "start",
                  "boundary": None, "fired": [], "x": 0.0, "y": 0.0},
                 {"time": 20.0, "state": "S1", "previous": "S0", "trigger": "guards",
                  "boundary": 1, "fired": ["laser.left"], "x": 6.0, "y": 0.6}]}  # fmt: skip
    missed = {**trial, "index": 1, "success": False, "final_error": 3.1, "ending": "time-limit",
              "trajectory": bent, "start": [0.5, 0.05, 0.0], "deviation_mean": 0.4,
              "collisions": 2,
              "changes": [{**trial["changes"][1], "trigger": "distance",
                           "x": 5.0, "y": 0.5}]}  # fmt: skip
    return {
        "world": "fgh3",
        "route": "route1",
        "target": [12.0, 1.2],
        "radius": 1.5,
        "walls": [[-2.0, -2.0, 14.0, -2.0], [-2.0, 4.0, 14.0, 4.0]],
        "posts": [[3.0, 2.0, 0.3], [8.0, -1.0, 0.25]],
        "exemplar_path": line,
        "policies": [{"policy": "learned", "trials": [trial, missed]}],
    }


def test_the_page_shows_what_the_data_says(tmp_path: Path):
    page = tmp_path / "report.html"
    evaluation = _evaluation()
    page.write_text(render(_data(), evaluation), encoding="utf-8")
    with Browser(width=1200, height=900) as browser:
        browser.open(page.as_uri())
        seen = browser.evaluate(
            """(() => {
              const map = document.querySelector('.map svg');
              const q = (s) => Array.from(map.querySelectorAll(s));
              const mark = (el) => ['r', 'fill', 'stroke'].map((a) => el.getAttribute(a));
              const ticks = q('.tick.x').map((t) => t.getBBox().x);
              const tickText = q('g.axes text').map((t) => t.textContent);
              const xLabels = q('.tick-label.x').map((t) => Number(t.textContent));
              const bar = map.querySelector('.scale-bar line').getBBox();
              const legend = Array.from(document.querySelectorAll('.legend .entry'));
              const legendChange = document.querySelector(
                '.legend [data-entry="a state change"] circle');
              return {
                trials: q('polyline.trial').length,
                success: q('polyline.trial').map((p) => p.dataset.success),
                starts: q('polygon.start').length,
                changes: q('circle.change').length,
                obstacles: q('circle.obstacle').length,
                walls: q('line.wall').length,
                tickStep: ticks[1] - ticks[0],
                tickText: tickText,
                xLabels: xLabels,
                bar: bar.width,
                barMetres: Number(map.querySelector('.scale-bar').dataset.metres),
                barLabel: map.querySelector('.scale-bar text').textContent,
                legend: legend.map((e) => e.dataset.entry),
                sameChange: JSON.stringify(mark(legendChange)) ===
                            JSON.stringify(mark(map.querySelector('circle.change'))),
                rows: Array.from(document.querySelectorAll('tr.trial-row')).map(
                  (r) => Array.from(r.cells).map((c) => c.textContent)),
              };
            })()"""
        )
        shot = browser.screenshot(tmp_path / "report.png")
        requests = browser.requests()
    assert seen["trials"] == 2 and seen["success"] == ["true", "false"]
    assert seen["starts"] == 2 and seen["changes"] == 3  # every change with a place
    assert seen["obstacles"] == 2 and seen["walls"] == 2
    assert "x (m)" in seen["tickText"] and "y (m)" in seen["tickText"]
    step = seen["xLabels"][1] - seen["xLabels"][0]  # metres between two ticks
    assert len(seen["xLabels"]) >= 3 and step > 0
    px_per_m = seen["tickStep"] / step
    assert seen["bar"] == pytest.approx(seen["barMetres"] * px_per_m, rel=0.02)
    assert seen["barLabel"] == f"{seen['barMetres']:g} m"
    assert len(seen["legend"]) == 8 and seen["sameChange"]
    first, second = seen["rows"]
    assert first[2] == "yes" and "0.12" in first[4] and first[5] == "0" and "B1 guards" in first[8]
    assert second[2] == "no" and second[5] == "2" and "B1 distance" in second[8]
    assert requests == [page.as_uri()]  # the page itself, nothing fetched
    from matplotlib.image import imread

    img = (imread(shot)[..., :3] * 255).round()
    for colour in ((0x1F, 0x6F, 0xB4), (0xC0, 0x39, 0x2B), (0xF5, 0xB0, 0x41)):
        near = np.all(np.abs(img - np.array(colour)) < 40, axis=-1)
        assert near.sum() > 20, colour  # the success, failure and state-change marks are drawn
    assert json.dumps(evaluation)  # the data stayed plain JSON
