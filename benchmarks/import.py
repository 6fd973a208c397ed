"""How fast do ROS 2 recordings come in, and do they teach the same route as the native ones?

Records ``--trials`` simulated teaching trials of a route (``ima teach``), writes each as a
rosbag2 in sqlite3 and in MCAP storage (the ``rosbags`` writer), imports every bag
(``ima import``'s importer), and learns from the imported trials and from the native
recordings of the same runs. Prints, per storage, messages per second and MB of bag per second
of import wall time, the recorded seconds imported per wall second, the learn time, and
whether both learnings give the same episodes and guards (feature, form, direction, and level
within ``--tolerance`` of its scale); last, one JSON line.

    python benchmarks/import.py [--trials 5] [--robot turtlebot3] [--repeat 3]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
import warnings
from pathlib import Path
from typing import Any

from commands.teach import TeachPlan, teach
from ima.recording.importer import import_recording
from ima.recording.rosbag2 import export_rosbag2
from ima.robot import load_robot
from sequencer.learn.dataset import load_trials
from sequencer.learn.pipeline import learn


def folder_mb(path: Path) -> float:
    return sum(p.stat().st_size for p in path.rglob("*") if p.is_file()) / 1e6


def fsm_of(result: Any) -> dict[str, Any]:
    chain = result.chain
    return {
        "episodes": [(n.label, n.behavior) for n in chain.nodes],
        "guards": [
            [(g.feature, g.form, g.direction, float(g.level)) for g in link.guards]
            for link in chain.links
        ],
    }


def same(a: dict[str, Any], b: dict[str, Any], tolerance: float) -> tuple[bool, str]:
    if a["episodes"] != b["episodes"]:
        return False, f"episodes {a['episodes']} against {b['episodes']}"
    for k, (ga, gb) in enumerate(zip(a["guards"], b["guards"], strict=True), start=1):
        if [g[:3] for g in ga] != [g[:3] for g in gb]:
            return False, f"B{k}: guards {[g[:3] for g in ga]} against {[g[:3] for g in gb]}"
        for x, y in zip(ga, gb, strict=True):
            if abs(x[3] - y[3]) > tolerance * max(abs(x[3]), abs(y[3]), 1e-9):
                return False, f"B{k}: {x[0]} level {x[3]:.6g} against {y[3]:.6g}"
    return True, "same episodes and guards"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=5)
    ap.add_argument("--robot", default="turtlebot3")
    ap.add_argument("--world", default="fgh3")
    ap.add_argument("--route", default="route1")
    ap.add_argument("--repeat", type=int, default=3, help="imports per bag; the median is kept")
    ap.add_argument("--tolerance", type=float, default=1e-6)
    args = ap.parse_args(argv)
    robot = load_robot(args.robot)
    with tempfile.TemporaryDirectory() as tmp, warnings.catch_warnings():
        warnings.simplefilter("ignore")
        root = Path(tmp)
        native = root / "native"
        plan = TeachPlan(world=args.world, route=args.route, robot=args.robot,
                         trials=args.trials, out=native)  # fmt: skip
        teach(plan, stream=sys.stderr)
        trials = sorted(native.glob("trial_*.mcap"))
        figures: dict[str, dict[str, float]] = {}
        imported_dirs: dict[str, Path] = {}
        for storage in ("sqlite3", "mcap"):
            bags = [export_rosbag2(t, root / storage / t.stem, storage=storage) for t in trials]
            out = root / f"imported_{storage}"
            imported_dirs[storage] = out
            walls, msgs, secs = [], 0, 0.0
            mb = sum(folder_mb(b) for b in bags)
            for _ in range(max(1, args.repeat)):
                wall = 0.0
                msgs, secs = 0, 0.0
                for i, bag in enumerate(bags):
                    t0 = time.perf_counter()
                    r = import_recording(bag, robot, out / f"trial_{i:03d}.mcap")
                    wall += time.perf_counter() - t0
                    msgs += r.messages
                    secs += r.seconds
                walls.append(wall)
            wall = statistics.median(walls)
            figures[storage] = {
                "msgs_per_s": msgs / wall,
                "mb_per_s": mb / wall,
                "realtime_factor": secs / wall,
                "messages": msgs,
                "seconds": wall,
            }
            print(
                f"rosbag2 {storage:<8} {msgs} messages, {mb:.1f} MB in {wall:.2f} s: "
                f"{msgs / wall:,.0f} msg/s, {mb / wall:.1f} MB/s, {secs / wall:.0f}x real time"
            )
        t0 = time.perf_counter()
        reference = learn(load_trials(native))
        native_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        from_bags = learn(load_trials(imported_dirs["mcap"]))
        imported_s = time.perf_counter() - t0
        ok, why = same(fsm_of(reference), fsm_of(from_bags), args.tolerance)
        print(f"learn: native {native_s:.1f} s, imported {imported_s:.1f} s; {why}")
    summary = {
        "robot": args.robot,
        "trials": args.trials,
        "rosbag2_sqlite3_msgs_per_s": round(figures["sqlite3"]["msgs_per_s"]),
        "rosbag2_mcap_msgs_per_s": round(figures["mcap"]["msgs_per_s"]),
        "rosbag2_sqlite3_mb_per_s": round(figures["sqlite3"]["mb_per_s"], 2),
        "rosbag2_mcap_mb_per_s": round(figures["mcap"]["mb_per_s"], 2),
        "realtime_factor": round(
            min(figures["sqlite3"]["realtime_factor"], figures["mcap"]["realtime_factor"]), 1
        ),
        "learn_native_s": round(native_s, 2),
        "learn_imported_s": round(imported_s, 2),
        "same_fsm": ok,
    }
    print(json.dumps(summary))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
