"""``report.html``: the learned FSM as a self-contained page, checked in a real browser.

The browser is Debian's ``chromium`` driven by playwright; the test installs nothing and skips,
saying why, when either is missing (CI installs both: see ``.ci/run``)."""

from __future__ import annotations

import json
import shutil
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pytest
from synthetic import make_trials

from sequencer.learn.pipeline import LearnConfig, learn
from sequencer.learn.report_html import (
    EVALUATION_DATA,
    REPORT_DATA,
    render,
    report_data,
    write_report_html,
)
from sequencer.learn.select import SelectionConfig

CHROMIUM = "/usr/bin/chromium"
FLAGS = [
    "--no-sandbox",
    "--headless",
    "--disable-gpu",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
]


@pytest.fixture(scope="module")
def learned():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        config = LearnConfig(selection=SelectionConfig(ci_threshold=0.3))
        return learn(make_trials(4, seed=21), config)


def evaluation(data: dict) -> dict:
    """Two trials on a square room, one reaching the target, with a state change each."""
    path = [[0.0, 0.0], [4.0, 0.0], [4.0, 4.0]]
    trial = lambda i, ok, end: {  # noqa: E731
        "index": i,
        "success": ok,
        "final_error": 0.2 if ok else 3.0,
        "ending": "finished" if ok else "stalled",
        "trajectory": [[0.0, 0.0], [2.0, 0.1], [4.0, 0.2], end],
        "changes": [{"time": 3.0, "state": data["states"][1]["name"], "previous":
                     data["states"][0]["name"], "trigger": "guards", "x": 4.0, "y": 0.2}],
    }  # fmt: skip
    return {
        "world": "room",
        "route": "r",
        "target": [4.0, 4.0],
        "radius": 1.5,
        "walls": [[-1, -1, 6, -1], [6, -1, 6, 6], [6, 6, -1, 6], [-1, 6, -1, -1]],
        "exemplar_path": path,
        "policies": [{"policy": "learned", "trials": [trial(0, True, [4.0, 3.9]),
                                                      trial(1, False, [4.0, 1.0])]}],
    }  # fmt: skip


def test_the_page_data_is_the_learned_chain(learned):
    data = report_data(learned)
    assert [s["name"] for s in data["states"]] == [n.name for n in learned.chain.nodes]
    assert len(data["transitions"]) == len(learned.chain.links)
    for t, link in zip(data["transitions"], learned.chain.links, strict=True):
        assert [g["feature"] for g in t["guards"]] == [g.feature for g in link.guards]
        for g, spec in zip(t["guards"], link.guards, strict=True):
            assert g["level"] == pytest.approx(spec.level, abs=1e-4)
            assert g["evidence"]["ci"] is not None and -1.0 <= g["evidence"]["rho"] <= 1.0
    for b in data["boundaries"]:
        assert len(b["motor_curve"]) == b["span"][1] - b["span"][0]
        assert all(len(s["curve"]) == len(b["motor_curve"]) for s in b["salient"])
    json.dumps(data)  # plain data, for report.json


def test_the_page_needs_nothing_from_a_network(learned, tmp_path):
    data = report_data(learned)
    page = render(data, evaluation(data))
    for fetch in ("<script", "<link", "<img", "@import", "url(http", "src="):
        assert fetch not in page
    assert page.count("http://www.w3.org/2000/svg") == page.count("<svg")  # namespaces only
    assert "https://" not in page


def test_evaluation_redraws_the_page_from_the_model_folder(learned, tmp_path):
    write_report_html(tmp_path, learned)
    assert (tmp_path / REPORT_DATA).exists()
    assert 'polyline class="trial"' not in (tmp_path / "report.html").read_text()
    data = json.loads((tmp_path / REPORT_DATA).read_text())
    (tmp_path / EVALUATION_DATA).write_text(json.dumps(evaluation(data)))
    page = write_report_html(tmp_path).read_text()
    assert page.count('class="trial"') == 2 and page.count('class="change"') == 2


def _browser():
    sync = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")
    if shutil.which(CHROMIUM) is None and not Path(CHROMIUM).exists():
        pytest.skip(f"no browser: {CHROMIUM} missing (apt-get install -y chromium)")
    return sync


def test_the_page_renders_in_chromium(learned, tmp_path):
    sync = _browser()
    data = report_data(learned)
    write_report_html(tmp_path, learned)
    (tmp_path / EVALUATION_DATA).write_text(json.dumps(evaluation(data)))
    page_file = write_report_html(tmp_path)
    requests: list[str] = []
    profile = tempfile.mkdtemp(prefix="chromium-")
    try:
        with sync.sync_playwright() as p:
            try:
                ctx = p.chromium.launch_persistent_context(
                    profile, executable_path=CHROMIUM, headless=True, args=FLAGS,
                    viewport={"width": 1400, "height": 900},
                )  # fmt: skip
            except Exception as exc:  # a browser that will not start here
                pytest.skip(f"chromium would not start: {exc}")
            page = ctx.new_page()
            page.on("request", lambda r: requests.append(r.url))
            page.goto(page_file.as_uri())
            states = page.locator("g.state")
            assert states.count() == len(data["states"])
            assert page.locator("g.edge").count() == len(data["transitions"])
            n_guards = sum(len(t["guards"]) for t in data["transitions"])
            assert page.locator("table.guards tr.guard").count() == n_guards
            assert page.locator("polyline.trial").count() == 2
            assert page.locator("g.state.accepting").count() == 1
            first = states.first.bounding_box()
            assert first is not None and first["width"] > 100  # laid out, not collapsed
            shot = page.screenshot(full_page=True)
            ctx.close()
    finally:
        shutil.rmtree(profile, ignore_errors=True)
    assert requests == [page_file.as_uri()]  # the page itself, and nothing fetched
    import cv2

    img = cv2.imdecode(np.frombuffer(shot, np.uint8), cv2.IMREAD_COLOR)
    assert img is not None and img.shape[1] >= 1400
    inked = (img.min(axis=2) < 200).mean()
    assert 0.01 < inked < 0.6, inked  # drawn on, not blank and not a solid block
    assert img.std() > 20
