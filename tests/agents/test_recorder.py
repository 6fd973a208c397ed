"""The recorder agent: every topic into MCAP, read back independently; gaps; killed recordings."""

from __future__ import annotations

import base64
import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import cv2
import numpy as np
import pytest
from mcap.reader import make_reader

from agents.sequence.recorder import RecorderAgent
from ima.agent import Agent, AgentKind
from ima.errors import ImaError
from ima.graph import Graph
from ima.inline import InlineRunner
from ima.launcher import Launcher
from ima.messages import (
    Clock,
    Compass,
    Contact,
    Dmu,
    Header,
    Image,
    LaserScan,
    Message,
    Odometry,
    Pose2D,
    RangeArray,
    Twist,
)
from ima.recording import read_recording

HERE = Path(__file__).resolve().parent
TOPICS = ("cmd", "laser", "sonar", "odom", "dmu", "compass", "camera", "pose", "contact")


class SensorSource(Agent):
    """A stand-in for the simulated Scooter: the clock and every topic at its own rate."""

    kind = AgentKind.RESOURCE
    outputs: ClassVar[dict[str, type[Message]]] = {
        "clock": Clock,
        "cmd": Twist,
        "laser": LaserScan,
        "sonar": RangeArray,
        "odom": Odometry,
        "dmu": Dmu,
        "compass": Compass,
        "camera": Image,
        "pose": Pose2D,
        "contact": Contact,
    }

    @dataclass
    class Params:
        rate: float = 30.0
        steps: int = 90  # 0: run until stopped from outside
        seed: int = 0
        doubled_laser: bool = False  # two scans per step: a 'latest' input must drop one

    def setup(self) -> None:
        self.rng = np.random.default_rng(self.params.seed)
        self.k = 0
        self.sent: Counter[str] = Counter()
        self.laser_ranges: list[np.ndarray] = []
        self.frames: list[np.ndarray] = []

    def send(self, output: str, msg: Message) -> None:
        self.publish(output, msg)
        self.sent[output] += 1

    def tick(self) -> None:
        self.k += 1
        t = self.k / self.params.rate
        self.publish("clock", Clock(time=t))
        rng = self.rng
        if self.k % 3 == 0:  # 10 Hz
            self.send("cmd", Twist(v=0.3, omega=0.1 * np.sin(t)))
            self.send("pose", Pose2D(header=Header(frame_id="world"), x=0.3 * t, y=0.1, theta=0.2))
            frame = np.zeros((48, 64, 3), np.uint8)
            frame[:, : 1 + self.k % 64] = (200, 120, 40)
            self.frames.append(frame)
            self.send("camera", Image(encoding="rgb8", data=frame))
        if self.k % 10 == 0:  # 3 Hz
            for _ in range(2 if self.params.doubled_laser else 1):
                ranges = rng.uniform(0.3, 8.0, 181).astype(np.float32)
                self.laser_ranges.append(ranges)
                self.send(
                    "laser",
                    LaserScan(
                        angle_min=-np.pi / 2,
                        angle_max=np.pi / 2,
                        angle_increment=np.pi / 180,
                        range_max=8.0,
                        ranges=ranges,
                    ),
                )
            self.send(
                "sonar",
                RangeArray(
                    range_max=5.0,
                    ranges=rng.uniform(0.1, 5.0, 17),
                    angles=np.linspace(-np.pi / 2, np.pi / 2, 17),
                ),
            )
            self.send("odom", Odometry(x=0.3 * t, y=0.0, theta=0.01 * t, v=0.3, omega=0.01))
            self.send("dmu", Dmu(values=rng.normal(0.0, 1.0, 15)))
            self.send("compass", Compass(heading_deg=float(rng.uniform(0.0, 360.0))))
        if self.k == 45:
            self.send("contact", Contact(active=True, x=1.0, y=0.5, other="wall:3"))
        if self.params.steps and self.k >= self.params.steps:
            self.stop_graph(f"{self.k} steps")


def teach_graph(
    path: Path, steps: int = 90, doubled: bool = False, latest_laser: bool = False
) -> dict:
    laser: object = "source/laser"
    if latest_laser:
        laser = {"from": "source/laser", "policy": "latest"}
    return {
        "graph": "record",
        "clock": "sim",
        "clock_owner": "source",
        "lockstep": True,
        "agents": {
            "source": {
                "kind": "test_recorder:SensorSource",
                "rate": 30,
                "params": {"steps": steps, "doubled_laser": doubled},
            },
            "recorder": {
                "kind": "recorder",
                "params": {
                    "path": str(path),
                    "world": "fgh3",
                    "route": "route1",
                    "lighting": "day",
                    "seed": 7,
                    "operator": "careful",
                    "trial": 2,
                    "sample_period": 1 / 3,
                    "metadata": {"start": [8.0, 25.0, 3.14159]},
                },
                "inputs": {t: laser if t == "laser" else f"source/{t}" for t in TOPICS},
            },
        },
    }


def run_inline(path: Path, **kw: object) -> SensorSource:
    with InlineRunner(Graph.from_dict(teach_graph(path, **kw))) as runner:  # type: ignore[arg-type]
        runner.run(max_time=60)
        source = runner.agents["source"]
    assert isinstance(source, SensorSource)
    return source


def test_every_topic_and_the_metadata_read_back_with_the_mcap_reader(tmp_path: Path) -> None:
    path = tmp_path / "trial_002.mcap"
    source = run_inline(path)
    counts: Counter[str] = Counter()
    laser: list[list[float]] = []
    jpegs: list[bytes] = []
    schemas: dict[str, str] = {}
    with path.open("rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages():
            counts[channel.topic] += 1
            schemas[channel.topic] = schema.name
            obj = json.loads(message.data)
            if channel.topic == "/laser":
                laser.append(obj["ranges"])
            if channel.topic == "/camera":
                assert obj["format"] == "jpeg"
                jpegs.append(base64.b64decode(obj["data"]))
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    tf = {t: counts.pop(t) for t in ("/tf", "/tf_static")}
    assert counts == {f"/{t}": source.sent[t] for t in TOPICS}
    assert tf["/tf_static"] == 1 and tf["/tf"] >= source.sent["odom"]
    assert counts["/camera"] == 30 and counts["/laser"] == 9 and counts["/contact"] == 1
    assert schemas["/laser"] == "foxglove.LaserScan"
    assert schemas["/camera"] == "foxglove.CompressedImage"
    assert schemas["/pose"] == "foxglove.PoseInFrame"
    np.testing.assert_allclose(np.array(laser), np.array(source.laser_ranges), rtol=1e-6)
    for jpeg, frame in zip(jpegs, source.frames, strict=True):
        bgr = cv2.imdecode(np.frombuffer(jpeg, np.uint8), cv2.IMREAD_COLOR)
        rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
        assert np.abs(rgb.astype(int) - frame).mean() < 4.0
    trial = metadata["ima.trial"]
    assert trial["world"] == "fgh3" and trial["route"] == "route1" and trial["lighting"] == "day"
    assert trial["operator"] == "careful"
    assert json.loads(trial["seed"]) == 7 and json.loads(trial["trial"]) == 2
    assert json.loads(trial["sample_period"]) == pytest.approx(1 / 3)
    assert json.loads(trial["start"]) == [8.0, 25.0, 3.14159]
    end = metadata["ima.trial.end"]
    assert json.loads(end["gaps"]) == 0 and json.loads(end["complete"]) is True

    rec = read_recording(path)
    assert rec.complete and rec.gaps == []
    assert rec.metadata["trial"] == 2


def test_a_message_lost_on_the_way_is_a_recorded_gap(tmp_path: Path) -> None:
    path = tmp_path / "trial_000.mcap"
    source = run_inline(path, doubled=True, latest_laser=True)
    rec = read_recording(path)
    assert rec.complete
    scans = len(rec.messages["/laser"])
    assert source.sent["laser"] == 18 and scans == 9  # 'latest' kept the newer of each pair
    laser_gaps = [g for g in rec.gaps if g.topic == "/laser"]
    assert len(laser_gaps) == 8 and all(g.missing == 1 for g in laser_gaps)
    assert rec.end is not None and rec.end["lost"] == 8
    assert not [g for g in rec.gaps if g.topic != "/laser"]


def test_a_camera_frame_that_is_not_rgb8_is_refused(tmp_path: Path) -> None:
    class Port:
        def now(self) -> float:
            return 0.0

    params = RecorderAgent.Params(path=str(tmp_path / "trial_000.mcap"))
    rec = RecorderAgent("recorder", params, Port())  # type: ignore[arg-type]
    rec.setup()
    with pytest.raises(ImaError, match="rgb8"):
        rec.on_input("camera", Image(encoding="mono8", data=np.zeros((4, 4, 3), np.uint8)))
    with pytest.raises(ImaError, match="not an Image"):
        rec.on_input("camera", Twist())
    rec.teardown()
    assert read_recording(tmp_path / "trial_000.mcap").complete


KILL_SCRIPT = textwrap.dedent(
    """
    import sys
    from pathlib import Path
    sys.path.insert(0, {here!r})
    from test_recorder import teach_graph
    from ima.graph import Graph
    from ima.inline import InlineRunner
    graph = Graph.from_dict(teach_graph(Path({path!r}), steps=0))
    InlineRunner(graph).run()
    """
)


def wait_for_size(path: Path, size: int, proc: subprocess.Popen | None, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if path.exists() and path.stat().st_size > size:
            return
        if proc is not None and proc.poll() is not None:
            pytest.fail(f"recording process ended early: {proc.stderr.read()}")  # type: ignore
        time.sleep(0.05)
    pytest.fail(f"{path} did not grow past {size} bytes in {timeout} s")


@pytest.mark.slow
def test_a_recorder_killed_mid_trial_leaves_a_readable_incomplete_file(tmp_path: Path) -> None:
    path = tmp_path / "trial_000.mcap"
    script = KILL_SCRIPT.format(here=str(HERE), path=str(path))
    proc = subprocess.Popen([sys.executable, "-c", script], stderr=subprocess.PIPE, text=True)
    try:
        wait_for_size(path, 400_000, proc, timeout=30)
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
    rec = read_recording(path)
    assert not rec.complete and rec.end is None
    assert rec.damage is not None
    assert len(rec.messages["/laser"]) > 10 and len(rec.messages["/camera"]) > 30
    stamps = rec.stamps("/laser")
    assert np.all(np.diff(stamps) > 0)
    assert rec.metadata["world"] == "fgh3"


@pytest.mark.slow
@pytest.mark.e2e
def test_a_recorder_process_killed_in_a_process_graph_leaves_an_incomplete_file(
    tmp_path: Path,
) -> None:
    path = tmp_path / "trial_000.mcap"
    data = teach_graph(path, steps=0)
    data["lockstep"] = False  # the source paces itself to the wall clock, 30 steps a second
    graph = Graph.from_dict(data)
    out = open(os.devnull, "w")  # noqa: SIM115
    launcher = Launcher(graph, output=out)
    results = []
    thread = threading.Thread(target=lambda: results.append(launcher.run(timeout=40)))
    thread.start()
    try:
        wait_for_size(path, 60_000, None, timeout=30)
        proc = launcher.workers["recorder"].proc
        assert proc is not None
        os.kill(proc.pid, signal.SIGKILL)
        thread.join(20)
    finally:
        launcher.signalled = launcher.signalled or "test end"
        thread.join(10)
        out.close()
    assert results and results[0].exit_code == 1 and "recorder" in results[0].reason
    rec = read_recording(path)
    assert not rec.complete and rec.end is None
    assert len(rec.messages["/camera"]) > 5
    assert rec.metadata["operator"] == "careful"
