"""``report.html``: the learned FSM as a self-contained page, checked in a real browser.

The browser is Debian's ``chromium``, driven over its DevTools protocol with ``websockets``; the
test downloads no browser and skips, saying why, when chromium is missing (CI installs it: see
``.ci/run``)."""

from __future__ import annotations

import base64
import json
import shutil
import subprocess
import tempfile
import time
import urllib.request
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import websockets.sync.client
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


class Chromium:
    """Debian's chromium, headless, driven over the DevTools protocol on a loopback port.

    The page's own requests are recorded (``Network.requestWillBeSent``); the browser's
    background traffic is sent to a closed loopback proxy, so nothing leaves the machine."""

    def __init__(self, profile: Path) -> None:
        self.proc = subprocess.Popen(
            [CHROMIUM, *FLAGS, "--remote-debugging-address=127.0.0.1",
             "--remote-debugging-port=0", f"--user-data-dir={profile}",
             "--proxy-server=http://127.0.0.1:9",
            "--hide-scrollbars", "--window-size=1400,900", "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        port_file = profile / "DevToolsActivePort"
        deadline = time.monotonic() + 60.0
        while not port_file.exists() or not port_file.read_text().strip():
            if self.proc.poll() is not None or time.monotonic() > deadline:
                self.close()
                pytest.skip("chromium would not start here")
            time.sleep(0.1)
        port = int(port_file.read_text().split()[0])
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/json/list", timeout=30) as reply:
            page = next(t for t in json.load(reply) if t["type"] == "page")
        self.ws = websockets.sync.client.connect(page["webSocketDebuggerUrl"], max_size=None)
        self.next_id = 0
        self.events: list[dict[str, Any]] = []

    def call(self, method: str, **params: Any) -> dict[str, Any]:
        self.next_id += 1
        self.ws.send(json.dumps({"id": self.next_id, "method": method, "params": params}))
        while True:
            msg = json.loads(self.ws.recv(timeout=60))
            if msg.get("id") == self.next_id:
                assert "error" not in msg, msg
                return msg["result"]
            self.events.append(msg)

    def wait_for(self, event: str) -> None:
        while not any(e.get("method") == event for e in self.events):
            self.events.append(json.loads(self.ws.recv(timeout=60)))

    def evaluate(self, expression: str) -> Any:
        return self.call("Runtime.evaluate", expression=expression, returnByValue=True)["result"][
            "value"
        ]

    def close(self) -> None:
        if hasattr(self, "ws"):
            self.ws.close()
        self.proc.kill()
        self.proc.wait(30)


def _browser(profile: Path) -> Chromium:
    if shutil.which(CHROMIUM) is None and not Path(CHROMIUM).exists():
        pytest.skip(f"no browser: {CHROMIUM} missing (apt-get install -y chromium)")
    return Chromium(profile)


def test_the_page_renders_in_chromium(learned, tmp_path):
    data = report_data(learned)
    write_report_html(tmp_path, learned)
    (tmp_path / EVALUATION_DATA).write_text(json.dumps(evaluation(data)))
    page_file = write_report_html(tmp_path)
    profile = Path(tempfile.mkdtemp(prefix="chromium-"))
    browser = _browser(profile)
    try:
        browser.call("Network.enable")
        browser.call("Page.enable")
        browser.call("Emulation.setDeviceMetricsOverride", width=1400, height=900,
                     deviceScaleFactor=1, mobile=False)  # fmt: skip
        browser.events.clear()
        browser.call("Page.navigate", url=page_file.as_uri())
        browser.wait_for("Page.loadEventFired")
        count = lambda css: browser.evaluate(f"document.querySelectorAll('{css}').length")  # noqa: E731
        assert count("g.state") == len(data["states"])
        assert count("g.edge") == len(data["transitions"])
        n_guards = sum(len(t["guards"]) for t in data["transitions"])
        assert count("table.guards tr.guard") == n_guards
        assert count("polyline.trial") == 2
        assert count("g.state.accepting") == 1
        width = browser.evaluate("document.querySelector('g.state').getBoundingClientRect().width")
        assert width > 100  # laid out, not collapsed
        requests = [
            e["params"]["request"]["url"]
            for e in browser.events
            if e.get("method") == "Network.requestWillBeSent"
        ]
        shot = base64.b64decode(
            browser.call("Page.captureScreenshot", format="png", captureBeyondViewport=True)["data"]
        )
    finally:
        browser.close()
        shutil.rmtree(profile, ignore_errors=True)
    assert requests == [page_file.as_uri()]  # the page itself, and nothing fetched
    import cv2

    img = cv2.imdecode(np.frombuffer(shot, np.uint8), cv2.IMREAD_COLOR)
    assert img is not None and img.shape[1] >= 1400
    inked = (img.min(axis=2) < 200).mean()
    assert 0.01 < inked < 0.6, inked  # drawn on, not blank and not a solid block
    assert img.std() > 20
