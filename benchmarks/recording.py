"""Can the recorder keep up with Scooter's full sensor suite? Prints throughput as JSON.

Three cases (``--case``, all by default). **synthetic**: a synthetic stream at the real sizes
(181-beam laser, 17 sonars, odometry, 15-component DMU, compass, ground-truth pose, drive
commands and a 160x120 JPEG camera at 10 Hz) covering ``--seconds`` of stamps is written with
:class:`RecordingWriter` as fast as it goes, then read back with the independent ``mcap``
reader to count what arrived. Its baseline, measured in the same run, is dumping the same
messages' wire frames to a file: the price of the MCAP/JSON layout.

**simulator**: the teach graph (simulator, drive, scripted operator on fgh3 route 1,
recorder) with the camera and the range sensors at 10 Hz and odometry, DMU and pose at 20 Hz,
run inline in lockstep as fast as it goes; the baseline is the same graph without the recorder,
so the difference is what recording costs. **realtime**: the same graph as one process per agent
over ZeroMQ, the simulator pacing itself to the wall clock (no lockstep), so the recorder has to
keep up or lose messages; what the simulator published is counted from its clock (one tick a
physics step, heard through a tap) and compared with what reached the file.

    python benchmarks/recording.py --seconds 60
    python benchmarks/recording.py --case realtime --seconds 20
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
import time
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from mcap.reader import make_reader

from ima.graph import Graph, load_graph
from ima.inline import InlineRunner
from ima.launcher import Launcher
from ima.messages import (
    Compass,
    Dmu,
    Header,
    LaserScan,
    Message,
    Odometry,
    Pose2D,
    RangeArray,
    Twist,
    encode,
)
from ima.recording import RecordingWriter, encode_jpeg, read_recording
from ima.tap import Tap

RATES = {
    "/cmd": 10.0,
    "/laser": 10.0,
    "/sonar": 10.0,
    "/odom": 20.0,
    "/dmu": 20.0,
    "/compass": 10.0,
    "/pose": 20.0,
    "/camera": 10.0,
}


def _frame(k: int, rng: np.random.Generator) -> np.ndarray:
    """A corridor-like view that changes every frame: floor, walls, a door, sensor noise."""
    y, x = np.mgrid[0:120, 0:160]
    img = np.empty((120, 160, 3), np.float64)
    img[...] = (150 + 0.4 * y)[..., None] * np.array([1.0, 0.95, 0.85])
    img[y < 60] = (200, 200, 190)
    door = (x > (40 + k) % 160) & (x < (60 + k) % 160 + 1) & (y < 70)
    img[door] = (90, 60, 30)
    img += rng.normal(0, 4, img.shape)
    return np.clip(img, 0, 255).astype(np.uint8)


def synthetic_stream(seconds: float, seed: int) -> list[tuple[str, Message]]:
    rng = np.random.default_rng(seed)
    events = sorted(
        (k / rate, topic, k) for topic, rate in RATES.items() for k in range(round(seconds * rate))
    )
    out: list[tuple[str, Message]] = []
    for stamp, topic, k in events:
        h = Header(stamp=stamp, seq=k, source=topic.strip("/"))
        if topic == "/cmd":
            msg: Message = Twist(header=h, v=0.5, omega=0.1 * np.sin(stamp))
        elif topic == "/laser":
            msg = LaserScan(
                header=h,
                angle_min=-np.pi / 2,
                angle_max=np.pi / 2,
                angle_increment=np.pi / 180,
                range_max=8.0,
                ranges=rng.uniform(0.3, 8.0, 181).astype(np.float32),
            )
        elif topic == "/sonar":
            msg = RangeArray(
                header=h,
                range_max=5.0,
                ranges=rng.uniform(0.1, 5.0, 17),
                angles=np.linspace(-np.pi / 2, np.pi / 2, 17),
            )
        elif topic == "/odom":
            msg = Odometry(header=h, x=0.5 * stamp, y=0.01 * stamp, theta=0.1, v=0.5, omega=0.1)
        elif topic == "/dmu":
            msg = Dmu(header=h, values=rng.normal(0, 1, 15))
        elif topic == "/compass":
            msg = Compass(header=h, heading_deg=float(rng.uniform(0, 360)))
        elif topic == "/pose":
            msg = Pose2D(header=h, x=0.5 * stamp, y=0.0, theta=0.1)
        else:
            msg = encode_jpeg(_frame(k, rng), h, quality=85)
        out.append((topic, msg))
    return out


def synthetic_case(seconds: float, seed: int, folder: Path) -> dict[str, Any]:
    """The writer alone, fed a prepared stream as fast as it goes."""
    t = time.perf_counter()
    messages = synthetic_stream(seconds, seed)
    prepare_s = time.perf_counter() - t
    path = folder / "trial_000.mcap"

    t = time.perf_counter()
    with (folder / "baseline.wire").open("wb") as f:
        for _, msg in messages:
            for frame in encode(msg):
                f.write(frame)
    baseline_s = time.perf_counter() - t

    t = time.perf_counter()
    with RecordingWriter(path, {"world": "synthetic", "seed": seed}) as w:
        for topic, msg in messages:
            w.write(topic, msg)
    write_s = time.perf_counter() - t
    size = path.stat().st_size

    with path.open("rb") as f:
        arrived = Counter(c.topic for _, c, _ in make_reader(f).iter_messages())
    t = time.perf_counter()
    rec = read_recording(path)
    read_s = time.perf_counter() - t
    sent = Counter(topic for topic, _ in messages)
    dropped = sum(max(sent[k] - arrived[k], 0) for k in sent) / len(messages)
    return {
        "seconds_of_stamps": seconds,
        "messages": len(messages),
        "file_mb": round(size / 1e6, 3),
        "write_s": round(write_s, 4),
        "messages_per_s": round(len(messages) / write_s, 1),
        "mb_per_s": round(size / 1e6 / write_s, 2),
        "realtime_factor": round(seconds / write_s, 1),
        "dropped_fraction": dropped,
        "gaps": len(w.gaps),
        "complete": rec.complete,
        "read_s": round(read_s, 4),
        "baseline_wire_dump_s": round(baseline_s, 4),
        "write_vs_wire_dump": round(write_s / baseline_s, 1),
        "prepare_s_jpeg_and_arrays": round(prepare_s, 3),
    }


# --- the teach graph, driven by the simulator -------------------------------------------------

SIM_RATES = {
    "laser": 10.0,
    "sonar": 10.0,
    "odom": 20.0,
    "dmu": 20.0,
    "compass": 10.0,
    "camera": 10.0,
    "pose": 20.0,
}
SIM_TOPICS = {  # recorder topic -> simulator output
    "/laser": "laser",
    "/sonar": "sonar",
    "/odom": "odom",
    "/dmu": "dmu",
    "/compass": "compass",
    "/camera": "camera",
    "/pose": "pose",
}
PHYSICS_HZ = 30.0


def teach_graph(path: Path, seed: int, recorder: bool = True, realtime: bool = False) -> Graph:
    from commands.teach import SCRIPTED_GRAPH

    data = load_graph(SCRIPTED_GRAPH).to_dict()
    sim = data["agents"]["simulator"]["params"]
    sim.update(seed=seed, rates=SIM_RATES)
    data["agents"]["operator"]["params"].update(seed=seed, time_limit=1e6)
    data["agents"]["recorder"]["params"].update(path=str(path), seed=seed, operator="careful")
    if not recorder:
        del data["agents"]["recorder"]
    if realtime:
        data["lockstep"] = False
    return Graph.from_dict(data)


def _due(steps: int, rate: float) -> int:
    """Samples of a sensor at ``rate`` due by physics step ``steps`` (sims.simulation's rule)."""
    n = 0
    while max(1, math.ceil((n + 1) * PHYSICS_HZ / rate - 1e-9)) <= steps:
        n += 1
    return n


def _file_counts(path: Path) -> tuple[Counter[str], int]:
    with path.open("rb") as f:
        reader = make_reader(f)
        counts = Counter(c.topic for _, c, _ in reader.iter_messages())
    return counts, path.stat().st_size


def simulator_case(seconds: float, seed: int, folder: Path) -> dict[str, Any]:
    """Inline lockstep: the teach graph with and without the recorder, as fast as it goes."""
    published: Counter[str] = Counter()

    def run(recorder: bool) -> float:
        graph = teach_graph(folder / "sim_000.mcap", seed, recorder=recorder)
        t = time.perf_counter()
        with InlineRunner(graph) as runner:
            if recorder:
                for topic, output in SIM_TOPICS.items():
                    runner.subscribe(f"simulator/{output}", _counter(published, topic))
                runner.subscribe("drive/cmd", _counter(published, "/cmd"))
                runner.subscribe("operator/cmd", _counter(published, "/teleop"))
            runner.run(max_time=seconds)
        return time.perf_counter() - t

    without_s = min(run(False) for _ in range(2))
    with_s = run(True)
    counts, size = _file_counts(folder / "sim_000.mcap")
    sent = sum(published.values())
    recorded = sum(counts[k] for k in published)
    rec_s = max(with_s - without_s, 1e-9)
    return {
        "seconds_simulated": seconds,
        "messages": recorded,
        "camera_frames": counts["/camera"],
        "file_mb": round(size / 1e6, 3),
        "wall_s_with_recorder": round(with_s, 3),
        "wall_s_without_recorder": round(without_s, 3),
        "recorder_share_of_wall": round(rec_s / with_s, 3),
        "messages_per_s": round(recorded / rec_s, 1),
        "mb_per_s": round(size / 1e6 / rec_s, 2),
        "realtime_factor": round(seconds / with_s, 1),
        "dropped_fraction": (sent - recorded) / sent,
        "complete": read_recording(folder / "sim_000.mcap", topics=[]).complete,
    }


def _counter(counts: Counter[str], topic: str) -> Callable[[Message], None]:
    def tap(msg: Message) -> None:
        counts[topic] += 1

    return tap


def realtime_case(seconds: float, seed: int, folder: Path) -> dict[str, Any]:
    """One process per agent, the simulator at wall-clock pace: does the recorder keep up?"""
    path = folder / "rt_000.mcap"
    graph = teach_graph(path, seed, realtime=True)
    ticks: list[float] = []  # the simulator's clock: one message a physics step
    with (folder / "launcher.log").open("w") as log:
        launcher = Launcher(graph, log)
        tap = Tap(launcher.ends)
        tap.subscribe("simulator/clock", lambda m: ticks.append(m.header.stamp))
        with tap:
            t = time.perf_counter()
            result = launcher.run(timeout=seconds)
            wall = time.perf_counter() - t
            time.sleep(0.2)
    steps = len(ticks)
    sim_time = max(ticks, default=0.0)
    counts, size = _file_counts(path)
    rec = read_recording(path, topics=[])
    expected = {topic: _due(steps, SIM_RATES[_RATE_OF[topic]]) for topic in SIM_TOPICS}
    sent = sum(expected.values())
    recorded = sum(counts[t] for t in SIM_TOPICS)
    lost_in_gaps = sum(g.missing for g in rec.gaps)
    return {
        "seconds_wall": round(wall, 2),
        "seconds_simulated": round(sim_time, 2),
        "sim_pace": round(sim_time / seconds, 3),
        "published_by_simulator": sent,
        "recorded": recorded,
        "file_mb": round(size / 1e6, 3),
        "messages_per_s": round(sum(counts.values()) / sim_time, 1) if sim_time else 0.0,
        "mb_per_s": round(size / 1e6 / sim_time, 3) if sim_time else 0.0,
        "dropped_fraction": (sent - recorded) / sent if sent else None,
        "lost_in_gaps": lost_in_gaps,
        "unrecorded_at_stop": sent - recorded - lost_in_gaps,
        "complete": rec.complete,
        "exit": result.reason,
    }


_RATE_OF = {
    "/laser": "laser",
    "/sonar": "sonar",
    "/odom": "odom",
    "/dmu": "dmu",
    "/compass": "compass",
    "/camera": "camera",
    "/pose": "pose",
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0, help="seconds of stamps to record")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--case", choices=["synthetic", "simulator", "realtime", "all"], default="all")
    ap.add_argument("--out", type=Path, help="folder for the recordings (temporary if unset)")
    args = ap.parse_args()
    cases = ["synthetic", "simulator", "realtime"] if args.case == "all" else [args.case]
    run = {"synthetic": synthetic_case, "simulator": simulator_case, "realtime": realtime_case}
    out: dict[str, Any] = {}
    with tempfile.TemporaryDirectory() as tmp:
        folder = args.out or Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        for case in cases:
            out[case] = run[case](args.seconds, args.seed, folder)
    print(json.dumps(out if len(out) > 1 else out[cases[0]], indent=2))


if __name__ == "__main__":
    main()
